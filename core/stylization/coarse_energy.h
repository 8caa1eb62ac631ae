// The coarse energy of paper Section 4.2, one Ceres residual functor per term.
//
// Ceres minimizes 1/2 sum |r|^2, so each functor's residual is scaled to make 1/2 |r|^2 equal the
// paper's term. Weights are read through pointers into the solver's weight table, so a slider
// change re-weights the problem without rebuilding it.
#pragma once

#include <array>
#include <cmath>
#include <vector>

namespace lanteri {

// A region of the abstracted mesh as seen by one residual: its oriented border loop and its
// display triangles, with anchors given as positions in that residual's parameter-block list.
struct RegionShape {
  std::vector<std::array<int, 2>> loop;       // directed coarse border edges
  std::vector<std::array<int, 3>> triangles;  // coarse triangles
  std::vector<int> anchors;                   // every anchor the region touches
};

// n_r from the border edges alone (Eq. 2): the normalized sum of v_e1 x v_e2.
template <typename T>
void region_normal(const RegionShape& s, T const* const* x, double eps2, T n[3]) {
  n[0] = n[1] = n[2] = T(0);
  for (const auto& e : s.loop) {
    const T* a = x[e[0]];
    const T* b = x[e[1]];
    n[0] += a[1] * b[2] - a[2] * b[1];
    n[1] += a[2] * b[0] - a[0] * b[2];
    n[2] += a[0] * b[1] - a[1] * b[0];
  }
  using std::sqrt;
  const T len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] + T(eps2));
  for (int k = 0; k < 3; ++k) n[k] /= len;
}

// Area and area-weighted centroid of the region's coarse triangles (c_r, A(R_r)).
template <typename T>
void region_centroid_area(const RegionShape& s, T const* const* x, double eps2, T c[3], T* area) {
  c[0] = c[1] = c[2] = T(0);
  *area = T(0);
  using std::sqrt;
  for (const auto& t : s.triangles) {
    const T* p = x[t[0]];
    const T* q = x[t[1]];
    const T* r = x[t[2]];
    const T u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
    const T v[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const T w[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0]};
    const T a = T(0.5) * sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + T(eps2));
    for (int k = 0; k < 3; ++k) c[k] += a * (p[k] + q[k] + r[k]) / T(3);
    *area += a;
  }
  if (s.triangles.empty()) {  // no display triangles: fall back to the anchors' mean
    for (int i : s.anchors)
      for (int k = 0; k < 3; ++k) c[k] += x[i][k];
    for (int k = 0; k < 3; ++k) c[k] /= T(double(s.anchors.size()));
    *area = T(1);
    return;
  }
  for (int k = 0; k < 3; ++k) c[k] /= *area;
}

// E_style, first term: lambda_d w_ij s_ij n_i . n_j  ==  lambda_d w_ij s_ij (1/2 |n_i + n_j|^2 -
// 1). Dropping the constant, 1/2 |r|^2 with r = sqrt(lambda_d w_ij s_ij) (n_i + n_j).
// The paper's term has no minimum short of n_i = -n_j: on a fine abstraction a strong weight runs
// away (planes open by 17 degrees at lambda_d = 2.3 where a coarser one opens by 4). A
// stabilizer, lambda_d w_ij s_ij beta (n_i . n_j - c0)^2 with c0 the rest cosine, leaves the
// slope at rest as it is and bounds the opening: the pair's cosine cannot drop by more than
// 1 / (2 beta) however strong the weight. A fourth residual sqrt(2 w beta) (n_i . n_j - c0).
// beta is the pair's own (CoarseSolver::rest_cosines): nearly coplanar planes get a tighter bound.
struct DihedralExaggerationResidual {
  RegionShape region_i, region_j;
  const double* weight;  // lambda_d * w_ij * s_ij
  double eps2;
  const double* rest_cosine = nullptr;  // c0 (null: 0)
  const double* stabilizer = nullptr;   // beta (null: no stabilizer)
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T ni[3], nj[3];
    region_normal(region_i, x, eps2, ni);
    region_normal(region_j, x, eps2, nj);
    const T s = T(std::sqrt(std::max(0.0, *weight)));
    for (int k = 0; k < 3; ++k) r[k] = s * (ni[k] + nj[k]);
    const double c0 = rest_cosine ? *rest_cosine : 0.0;
    const double beta = stabilizer ? *stabilizer : 0.0;
    r[3] = T(std::sqrt(2.0 * std::max(0.0, *weight) * beta)) *
           (ni[0] * nj[0] + ni[1] * nj[1] + ni[2] * nj[2] - T(c0));
    return true;
  }
};

// E_style, second term: lambda_f f_r sum_{v in R_r} (n_r . (c_r - v))^2 over the region's anchors
// (the solver passes lambda_f / |e_mean|^2 so the term does not depend on the units).
// Each anchor's distance may carry a quadrature weight q_i (its share of the border length):
// residual i is sqrt(2 w q_i) n . (c - v_i); no weights means q_i = 1.
struct PlanarityResidual {
  RegionShape region;
  const double* weight;  // lambda_f * per-region factor
  double eps2;
  std::vector<double> quadrature = {};  // q_i per anchor, or empty
  double anchor_weight(size_t i) const { return quadrature.empty() ? 1.0 : quadrature[i]; }
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T n[3], c[3], area;
    region_normal(region, x, eps2, n);
    region_centroid_area(region, x, eps2, c, &area);
    for (size_t i = 0; i < region.anchors.size(); ++i) {
      const T s = T(std::sqrt(2.0 * std::max(0.0, *weight) * anchor_weight(i)));
      const T* v = x[region.anchors[i]];
      r[i] = s * (n[0] * (c[0] - v[0]) + n[1] * (c[1] - v[1]) + n[2] * (c[2] - v[2]));
    }
    return true;
  }
};

// E_area: lambda_a (1 - A(R_r) / A0(R_r))^2.
struct AreaRatioResidual {
  RegionShape region;
  double rest_area;
  const double* weight;  // lambda_a
  double eps2;
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T c[3], area;
    region_centroid_area(region, x, eps2, c, &area);
    r[0] = T(std::sqrt(2.0 * std::max(0.0, *weight))) * (T(1) - area / T(rest_area));
    return true;
  }
};

// E_edge: lambda_e (1 - |e| / |e0|)^2 for a coarse border edge.
struct EdgeLengthResidual {
  double rest_length;
  const double* weight;  // lambda_e
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    using std::sqrt;
    const T d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    const T len =
        sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + T(1e-24 * rest_length * rest_length));
    r[0] = T(std::sqrt(2.0 * std::max(0.0, *weight))) * (T(1) - len / T(rest_length));
    return true;
  }
};

// The coarse mesh's fold guards (coarse_solve.h, kFoldGuardWeight): hinges that are zero until the
// solution folds the coarse mesh, then grow fast. Where anchors crowd (an ear's rim, a nostril),
// the dihedral term could spin a speck of a region or turn a short border edge right over, and
// the dense mesh, which follows the anchors, folded there with it.
// A coarse triangle whose area, signed against its rest orientation, falls under kappa of its
// rest area: w (kappa - a / a0)^2.
struct TriangleFoldResidual {
  double rest_cross[3];  // (b - a) x (c - a) at rest
  double rest_norm2;     // its squared norm
  double kappa, weight;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    const T u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const T v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const T ratio =
        ((u[1] * v[2] - u[2] * v[1]) * rest_cross[0] + (u[2] * v[0] - u[0] * v[2]) * rest_cross[1] +
         (u[0] * v[1] - u[1] * v[0]) * rest_cross[2]) /
        T(rest_norm2);
    r[0] = ratio < T(kappa) ? T(std::sqrt(2.0 * weight)) * (T(kappa) - ratio) : T(0);
    return true;
  }
};

// A short coarse edge whose ends move apart by more than tau of its length (turning it by about
// 30 degrees at tau = 0.5, or shortening or stretching it by half): w (|e - e0| / |e0| - tau)^2.
struct EdgeTurnResidual {
  double rest[3];  // e0 = a - b at rest
  double rest_length;
  double tau, weight;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    using std::sqrt;
    const T d[3] = {a[0] - b[0] - rest[0], a[1] - b[1] - rest[1], a[2] - b[2] - rest[2]};
    const T moved =
        sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + T(1e-24 * rest_length * rest_length)) /
        T(rest_length);
    r[0] = moved > T(tau) ? T(std::sqrt(2.0 * weight)) * (moved - T(tau)) : T(0);
    return true;
  }
};

// E_vertex: lambda_v q / (2 L^2) |v - v0|^2, with L the length scale (the paper's |e_mean|) and q
// the anchor's quadrature weight (1 in the paper's form).
struct VertexResidual {
  double rest[3];
  double mean_edge;      // L
  const double* weight;  // lambda_v
  double quadrature = 1.0;
  template <typename T>
  bool operator()(const T* v, T* r) const {
    const T s = T(std::sqrt(std::max(0.0, *weight) * quadrature) / mean_edge);
    for (int k = 0; k < 3; ++k) r[k] = s * (v[k] - T(rest[k]));
    return true;
  }
};

// E_normal: lambda_n / 2 |n_r - n0_r|^2.
// With it, as a fourth residual, the dihedral term's turn stabilizer: t / 2 (1 - n_r . m_r)^2 with
// m_r the region's rest normal and t proportional to the dihedral weights of the region's pairs
// (CoarseSolver::apply_weights). Each pair's stabilizer bounds that pair alone; a region whose
// every neighbour pulls it the same way (a ridge of planes turning together) added their pulls
// and tipped into a second minimum, big regions turning 50 degrees and the dense mesh folding,
// at lambda_d 2.9 on a 30k head that a 4 % change of the pair bound tipped either way. Quartic
// in the angle, it is nothing at the few degrees a plane turns by design and grows fast past it.
// The residual is sqrt(t) (1/2 |n_r - m_r|^2).
struct NormalResidual {
  RegionShape region;
  double rest[3];
  const double* weight;  // lambda_n
  double eps2;
  const double* turn_rest = nullptr;    // m_r (3; null: no turn stabilizer)
  const double* turn_weight = nullptr;  // t
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T n[3];
    region_normal(region, x, eps2, n);
    const T s = T(std::sqrt(std::max(0.0, *weight)));
    for (int k = 0; k < 3; ++k) r[k] = s * (n[k] - T(rest[k]));
    r[3] = T(0);
    if (turn_rest && turn_weight) {
      for (int k = 0; k < 3; ++k) r[3] += (n[k] - T(turn_rest[k])) * (n[k] - T(turn_rest[k]));
      r[3] *= T(0.5 * std::sqrt(std::max(0.0, *turn_weight)));
    }
    return true;
  }
};

}  // namespace lanteri
