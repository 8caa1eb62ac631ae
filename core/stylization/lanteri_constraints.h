// Lanteri constraints (paper Eq. 11a-c, Appendix A): caliper measurements that keep a sitter
// recognizable, evaluated through T(p), the blend of region transforms at each landmark.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "mesh/landmarks.h"
#include "mesh/mesh.h"
#include "stylization/coarse_energy.h"
#include "stylization/region_transform.h"

namespace lanteri {

enum class LanteriKind { Absolute, RelativePosition, RelativeDistance };

// One of the nine measurements of Appendix A.
struct LanteriMeasure {
  LanteriKind kind;
  std::string a, b;  // b empty for Absolute
  std::string label() const;
};

// The Appendix A measurements whose landmarks are all present (at most nine).
std::vector<LanteriMeasure> lanteri_measures(const std::map<std::string, Landmark>& landmarks);

// How the solve sees one landmark: its rest position and the regions blended at it.
struct LandmarkBlend {
  Vec3 point = Vec3::Zero();
  std::vector<int> regions;     // region ids
  std::vector<double> weights;  // skinning weights (sum to 1 over regions and outside)
  // Per region: the transfer's anchor-correction weights at the point (one per anchor its
  // correction follows, AnchorCorrection::anchors order).
  std::vector<std::vector<double>> kappa;
  // The mesh vertices the point sits on and their weights (its vertex, or its face's corners
  // with its barycentric coordinates): where it reads per-vertex fields such as the share of
  // the anchor correction the transfer applies.
  std::vector<std::pair<int, double>> support;
};

// T(p) p for a landmark inside a residual: sum_r w_r (R(n0_r, n_r) (T^p_r p - c0_r) + c_r), where
// n_r, c_r come from the anchors and n0_r, c0_r are the rest planes (outside: identity).
struct LandmarkTransform {
  LandmarkBlend blend;
  std::vector<RegionShape> shapes;  // one per blend region, indexed into the residual's blocks
  // Per blend region, the anchors its correction follows (its fit's scan order), as blocks (-1
  // where the correction does not weigh that anchor at the point); needed with fits.
  std::vector<std::vector<int>> corrected;
  const std::vector<Vec3>* rest_normal = nullptr;
  const std::vector<Vec3>* rest_centroid = nullptr;
  // Planarization T^p(mu_r) toward each region's full-resolution plane (Eq. 5); optional.
  const std::vector<double>* planarize = nullptr;
  const MatrixX3d* plane_normal = nullptr;
  const MatrixX3d* plane_centroid = nullptr;
  // The regions' fitted anchor motions (AnchorFit, indexed by region): T(p) p follows the anchors
  // as the transfer does (fitted T_r plus the anchor correction at p, blend.kappa). Null: the
  // paper's T^r_r from (n_r, c_r) alone.
  const std::vector<AnchorFit>* fits = nullptr;
  // Bumped by the solver whenever the fits or the planarization change; the point motions are
  // cached until then (they depend on nothing else). Null: recomputed at every evaluation.
  const int* fits_version = nullptr;
  // The share of the anchor correction the transfer applies at the point (null: all of it).
  const double* correction_share = nullptr;
  double eps2 = 0;

  // Region i's PointMotion at this landmark (needs fits).
  const PointMotion& motion(size_t i) const {
    if (!fits_version || *fits_version != cached_version_ || motions_.size() != shapes.size()) {
      motions_.clear();
      for (size_t k = 0; k < shapes.size(); ++k) {
        const int r = blend.regions[k];
        std::vector<double> kappa = k < blend.kappa.size() ? blend.kappa[k] : std::vector<double>{};
        const double share = correction_share ? *correction_share : 1.0;
        for (double& x : kappa) x *= share;
        motions_.push_back(point_motion((*fits)[size_t(r)], planarized(r), kappa));
      }
      cached_version_ = fits_version ? *fits_version : -1;
    }
    return motions_[i];
  }
  mutable int cached_version_ = -1;
  mutable std::vector<PointMotion> motions_;

  // The landmark after region r's planarization: p - mu_r n_r (n_r . (p - c_r)).
  Vec3 planarized(int r) const {
    if (!planarize || (*planarize)[size_t(r)] == 0.0) return blend.point;
    const Vec3 n = plane_normal->row(r);
    const Vec3 c = plane_centroid->row(r);
    return blend.point - (*planarize)[size_t(r)] * n * n.dot(blend.point - c);
  }

  template <typename T>
  void apply(T const* const* x, T out[3]) const {
    double rest_weight = 1.0;
    for (double w : blend.weights) rest_weight -= w;
    for (int k = 0; k < 3; ++k) out[k] = T(rest_weight * blend.point[k]);  // outside: identity
    for (size_t i = 0; i < shapes.size(); ++i) {
      const int r = blend.regions[i];
      T n[3], c[3], area, R[9];
      region_normal(shapes[i], x, eps2, n);
      region_centroid_area(shapes[i], x, eps2, c, &area);
      const Vec3& n0d = (*rest_normal)[size_t(r)];
      const Vec3& c0 = (*rest_centroid)[size_t(r)];
      const T n0[3] = {T(n0d[0]), T(n0d[1]), T(n0d[2])};
      const Vec3 p = planarized(r);
      if (fits) {
        const PointMotion& m = motion(i);
        T s_sum[3] = {T(0), T(0), T(0)}, k_sum[3] = {T(0), T(0), T(0)}, q[3];
        for (size_t a = 0; a < m.beta.size(); ++a)
          for (int k = 0; k < 3; ++k) {
            s_sum[k] += T(m.beta[a]) * x[shapes[i].anchors[a]][k];
          }
        for (size_t a = 0; a < m.kappa.size(); ++a)
          if (corrected[i][a] >= 0)
            for (int k = 0; k < 3; ++k) k_sum[k] += T(m.kappa[a]) * x[corrected[i][a]][k];
        fitted_point(n0d, m, n, c, s_sum, k_sum, q);
        for (int k = 0; k < 3; ++k) out[k] += T(blend.weights[i]) * q[k];
        continue;
      }
      rotation_between(n0, n, R);
      const T d[3] = {T(p[0] - c0[0]), T(p[1] - c0[1]), T(p[2] - c0[2])};
      for (int k = 0; k < 3; ++k)
        out[k] += T(blend.weights[i]) *
                  (R[3 * k] * d[0] + R[3 * k + 1] * d[1] + R[3 * k + 2] * d[2] + c[k]);
    }
  }
};

// Eq. 11a: lambda_v / (2 |e_mean|^2) |T(p) p - p|^2.
struct LanteriAbsoluteResidual {
  LandmarkTransform p;
  double mean_edge;
  const double* weight;  // lambda_v * Lanteri weight (0 when the constraints are off)
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T q[3];
    p.apply(x, q);
    const T s = T(std::sqrt(std::max(0.0, *weight)) / mean_edge);
    for (int k = 0; k < 3; ++k) r[k] = s * (q[k] - T(p.blend.point[k]));
    return true;
  }
};

// Eq. 11b: lambda_v / 2 |(T(p1) p1 - T(p2) p2) - (p1 - p2)|^2 / |p1 - p2|^2.
struct LanteriRelativePositionResidual {
  LandmarkTransform p1, p2;
  const double* weight;
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T q1[3], q2[3];
    p1.apply(x, q1);
    p2.apply(x, q2);
    const Vec3 d0 = p1.blend.point - p2.blend.point;
    const T s = T(std::sqrt(std::max(0.0, *weight)) / d0.norm());
    for (int k = 0; k < 3; ++k) r[k] = s * ((q1[k] - q2[k]) - T(d0[k]));
    return true;
  }
};

// Eq. 11c: lambda_v / 2 (|T(p1) p1 - T(p2) p2| - |p1 - p2|)^2 / |p1 - p2|^2.
struct LanteriDistanceResidual {
  LandmarkTransform p1, p2;
  const double* weight;
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T q1[3], q2[3];
    p1.apply(x, q1);
    p2.apply(x, q2);
    const double d0 = (p1.blend.point - p2.blend.point).norm();
    using std::sqrt;
    const T d = sqrt((q1[0] - q2[0]) * (q1[0] - q2[0]) + (q1[1] - q2[1]) * (q1[1] - q2[1]) +
                     (q1[2] - q2[2]) * (q1[2] - q2[2]) + T(1e-24 * d0 * d0));
    r[0] = T(std::sqrt(std::max(0.0, *weight))) * (d - T(d0)) / T(d0);
    return true;
  }
};

}  // namespace lanteri
