// Region transforms, paper Eq. 3-5: T_r = T^r_r T^p_r(mu), the rigid motion implied by a region
// plane's change (n_r, c_r) -> (n_r', c_r') after the planarization that scales distances to the
// plane (n_r, c_r) by (1 - mu).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "mesh/mesh.h"

namespace lanteri {

// R such that R n = m for unit n, m (Rodrigues in the form I + [k]x + [k]x^2 / (1 + c) with
// k = n x m, c = n . m: smooth, exactly I when n == m, no division by |k|). When n ~ -m the
// half-turn about an axis perpendicular to n is used. Templated so Ceres can differentiate it.
template <typename T>
void rotation_between(const T n[3], const T m[3], T R[9]) {
  const T k[3] = {n[1] * m[2] - n[2] * m[1], n[2] * m[0] - n[0] * m[2], n[0] * m[1] - n[1] * m[0]};
  const T c = n[0] * m[0] + n[1] * m[1] + n[2] * m[2];
  using std::abs;
  if (c > T(-1.0 + 1e-9)) {
    const T s = T(1.0) / (T(1.0) + c);
    const T K[9] = {T(0), -k[2], k[1], k[2], T(0), -k[0], -k[1], k[0], T(0)};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        T kk = T(0);
        for (int l = 0; l < 3; ++l) kk += K[3 * i + l] * K[3 * l + j];
        R[3 * i + j] = (i == j ? T(1) : T(0)) + K[3 * i + j] + kk * s;
      }
    return;
  }
  // Antiparallel: rotate by pi about a unit axis a perpendicular to n: R = 2 a a^T - I.
  T a[3];
  if (abs(n[0]) < T(0.9)) {
    a[0] = T(0), a[1] = n[2], a[2] = -n[1];  // n x e_x
  } else {
    a[0] = -n[2], a[1] = T(0), a[2] = n[0];  // n x e_y
  }
  using std::sqrt;
  const T len = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  for (auto& x : a) x /= len;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[3 * i + j] = T(2) * a[i] * a[j] - (i == j ? T(1) : T(0));
}

// An affine map x -> A x + b.
struct Affine {
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const { return A * x + b; }
};

// T_r for a region: rotate the rest plane normal n0 onto n1 about the rest centroid c0, carry c0
// to c1, after planarizing by mu toward the plane (plane_n, plane_c) of the full-resolution region.
Affine region_transform(const Eigen::Vector3d& n0, const Eigen::Vector3d& c0,
                        const Eigen::Vector3d& n1, const Eigen::Vector3d& c1, double mu,
                        const Eigen::Vector3d& plane_n, const Eigen::Vector3d& plane_c);

// The motion of a region, fitted to its anchors. The paper's T^r_r (Eq. 4) carries only the
// change of n_r and c_r; measured on ICT heads, the dense mesh then gets about half of its
// anchors' coarse motion. Two parts carry the rest:
//  - the fitted affine map, which adds the anchors' in-plane stretch and shift:
//      T(x) = c1 + R(n0, n1) (E (M E^T (x - c0) + t) + n0 n0^T (x - c0)),
//      [M t] = argmin sum_a l_a |M u_a + t - E^T R^T (a' - c1)|^2 + ridge |M - I|^2,
//    with u_a = E^T (a - c0) (rest anchors a, current a', l_a their share of the region's border
//    length, E an orthonormal basis of the rest plane); the ridge fixes M where three or
//    collinear anchors cannot;
//  - the residuals r_a = x_a + a' - a - T0(x_a) (x_a the scan's anchor, T0 the map at mu = 0),
//    which the transfer interpolates over the region (transfer/anchor_correction.h): about 60 %
//    of an anchor's motion is a change of height over its plane that no affine map carries.
// Both vanish at rest (a' = a): the scan comes back exactly.
struct AnchorFit {
  Eigen::Vector3d n0 = Eigen::Vector3d::UnitZ(), c0 = Eigen::Vector3d::Zero();  // rest plane
  Eigen::Matrix<double, 3, 2> E = Eigen::Matrix<double, 3, 2>::Identity();      // in-plane basis
  Eigen::Matrix3d Ginv = Eigen::Matrix3d::Identity();  // (sum l_a z_a z_a^T + ridge I2)^-1
  std::vector<Eigen::Vector3d> z;                      // [u_a; 1] per rest anchor
  std::vector<double> weight;                          // l_a per anchor
  double ridge = 0.0;
  // Per anchor of the correction (the fitted ones first, then those of other regions' borders
  // that the region's correction also follows, transfer/anchor_correction.h):
  std::vector<Eigen::Vector3d> scan;    // x_a, the scan's anchors
  std::vector<Eigen::Vector3d> offset;  // x_a - a (scan minus rest)
};

// The fit's frame from the rest anchors and the scan's, their weights and the rest plane. The
// first weight.size() anchors of rest and scan are the region's own, which the map is fitted to;
// the others only get residuals.
AnchorFit anchor_fit(const std::vector<Eigen::Vector3d>& rest,
                     const std::vector<Eigen::Vector3d>& scan, const std::vector<double>& weight,
                     const Eigen::Vector3d& n0, const Eigen::Vector3d& c0);

// T_r = T_fit T^p_r(mu) from the current anchors (`current`, in the fit's scan order) and plane
// (n1, c1), planarized by mu toward the full-resolution plane (plane_n, plane_c).
Affine fitted_region_transform(const AnchorFit& fit, const std::vector<Eigen::Vector3d>& current,
                               const Eigen::Vector3d& n1, const Eigen::Vector3d& c1, double mu,
                               const Eigen::Vector3d& plane_n, const Eigen::Vector3d& plane_c);

// The residuals r_a (one row per anchor of the fit's scan) that T_fit at mu = 0 leaves.
MatrixX3d anchor_residuals(const AnchorFit& fit, const std::vector<Eigen::Vector3d>& current,
                           const Eigen::Vector3d& n1, const Eigen::Vector3d& c1);

// A point's motion under a region, T_r(p_planar) + sum_a kappa_a r_a, as coefficients linear in
// the current anchors a' and plane (n1, c1):
//   q = centre c1 + s - n1 (n1 . s) + R(n0, n1) gamma + height n1 + sum_a kappa_a a' + constant,
//   s = sum_a beta_a a' - (sum_a beta_a) c1,
// so the Lanteri residuals can differentiate T(p) p with the transfer's own map.
struct PointMotion {
  std::vector<double> beta;   // one per fitted anchor
  std::vector<double> kappa;  // one per anchor of the fit's scan
  Eigen::Vector3d gamma = Eigen::Vector3d::Zero(), constant = Eigen::Vector3d::Zero();
  double height = 0.0, centre = 1.0;
};
// kappa: the correction's weights at the point (one per anchor of the fit's scan; empty = none).
PointMotion point_motion(const AnchorFit& fit, const Eigen::Vector3d& p_planar,
                         const std::vector<double>& kappa);

// q from a PointMotion, with s_sum = sum_a beta_a a' and k_sum = sum_a kappa_a a'; templated for
// Ceres.
template <typename T>
void fitted_point(const Eigen::Vector3d& n0, const PointMotion& m, const T n1[3], const T c1[3],
                  const T s_sum[3], const T k_sum[3], T out[3]) {
  double beta_sum = 0;
  for (double b : m.beta) beta_sum += b;
  T s[3];
  for (int k = 0; k < 3; ++k) s[k] = s_sum[k] - T(beta_sum) * c1[k];
  const T ns = n1[0] * s[0] + n1[1] * s[1] + n1[2] * s[2];
  const T a[3] = {T(n0[0]), T(n0[1]), T(n0[2])};
  T R[9];
  rotation_between(a, n1, R);
  const Eigen::Vector3d& g = m.gamma;
  for (int k = 0; k < 3; ++k)
    out[k] = T(m.centre) * c1[k] + s[k] - n1[k] * ns +
             (R[3 * k] * T(g[0]) + R[3 * k + 1] * T(g[1]) + R[3 * k + 2] * T(g[2])) +
             T(m.height) * n1[k] + k_sum[k] + T(m.constant[k]);
}

}  // namespace lanteri
