#include "stylization/coarse_jacobians.h"

#include <ceres/jet.h>

#include <cmath>

namespace lanteri {
namespace {

using M3 = Eigen::Matrix3d;
using V3 = Eigen::Vector3d;

M3 skew(const V3& v) {
  M3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

V3 at(double const* const* x, int i) { return V3(x[i][0], x[i][1], x[i][2]); }

// Writes a residuals-by-3 row-major block.
template <typename Rows>
void store(double* J, const Rows& block) {
  for (int r = 0; r < block.rows(); ++r)
    for (int k = 0; k < 3; ++k) J[3 * r + k] = block(r, k);
}

}  // namespace

void RegionGeometry::evaluate(const RegionShape& s, double const* const* x, int blocks, double eps2,
                              bool jacobians) {
  // Normal, Eq. 2: n = S / |S|, S = sum over border edges of a x b.
  V3 S = V3::Zero();
  for (const auto& e : s.loop) S += at(x, e[0]).cross(at(x, e[1]));
  const double ls = std::sqrt(S.squaredNorm() + eps2);
  n = S / ls;
  // Area and centroid of the coarse triangles.
  V3 M = V3::Zero();
  area = 0;
  for (const auto& t : s.triangles) {
    const V3 p = at(x, t[0]), q = at(x, t[1]), r = at(x, t[2]);
    const V3 w = (q - p).cross(r - p);
    const double a = 0.5 * std::sqrt(w.squaredNorm() + eps2);
    M += a * (p + q + r) / 3.0;
    area += a;
  }
  if (s.triangles.empty()) {
    c = V3::Zero();
    for (int i : s.anchors) c += at(x, i);
    c /= double(s.anchors.size());
    area = 1.0;
  } else {
    c = M / area;
  }
  if (!jacobians) return;
  dn.assign(size_t(blocks), M3::Zero());
  dc.assign(size_t(blocks), M3::Zero());
  dA.assign(size_t(blocks), Eigen::RowVector3d::Zero());
  const M3 dn_dS = (M3::Identity() - S * S.transpose() / (ls * ls)) / ls;
  for (const auto& e : s.loop) {
    const V3 a = at(x, e[0]), b = at(x, e[1]);
    dn[size_t(e[0])] -= dn_dS * skew(b);  // d(a x b)/da = -[b]x
    dn[size_t(e[1])] += dn_dS * skew(a);  // d(a x b)/db =  [a]x
  }
  if (s.triangles.empty()) {
    for (int i : s.anchors) dc[size_t(i)] += M3::Identity() / double(s.anchors.size());
    return;
  }
  for (const auto& t : s.triangles) {
    const V3 p = at(x, t[0]), q = at(x, t[1]), r = at(x, t[2]);
    const V3 w = (q - p).cross(r - p);
    const double a = 0.5 * std::sqrt(w.squaredNorm() + eps2);
    const Eigen::RowVector3d g = 0.25 * w.transpose() / a;  // dA_t/dw
    const Eigen::RowVector3d dp = g * skew(r - q), dq = -g * skew(r - p), dr = g * skew(q - p);
    const V3 centre_offset = (p + q + r) / 3.0 - c;
    const int ids[3] = {t[0], t[1], t[2]};
    const Eigen::RowVector3d d[3] = {dp, dq, dr};
    for (int k = 0; k < 3; ++k) {
      dA[size_t(ids[k])] += d[k];
      dc[size_t(ids[k])] += (centre_offset * d[k] + a / 3.0 * M3::Identity()) / area;
    }
  }
}

bool DihedralExaggerationCost::Evaluate(double const* const* x, double* r, double** J) const {
  RegionGeometry gi, gj;
  gi.evaluate(f_.region_i, x, blocks(), f_.eps2, J != nullptr);
  gj.evaluate(f_.region_j, x, blocks(), f_.eps2, J != nullptr);
  const double w = std::max(0.0, *f_.weight);
  const double s = std::sqrt(w), t = std::sqrt(2.0 * w * (f_.stabilizer ? *f_.stabilizer : 0.0));
  const V3 v = s * (gi.n + gj.n);
  r[0] = v[0], r[1] = v[1], r[2] = v[2];
  r[3] = t * (gi.n.dot(gj.n) - (f_.rest_cosine ? *f_.rest_cosine : 0.0));
  if (J)
    for (int b = 0; b < blocks(); ++b)
      if (J[b]) {
        store(J[b], M3(s * (gi.dn[size_t(b)] + gj.dn[size_t(b)])));
        const Eigen::RowVector3d d =
            t * (gj.n.transpose() * gi.dn[size_t(b)] + gi.n.transpose() * gj.dn[size_t(b)]);
        for (int k = 0; k < 3; ++k) J[b][9 + k] = d[k];
      }
  return true;
}

bool PlanarityCost::Evaluate(double const* const* x, double* r, double** J) const {
  RegionGeometry g;
  g.evaluate(f_.region, x, blocks(), f_.eps2, J != nullptr);
  const double w = 2.0 * std::max(0.0, *f_.weight);
  const int m = int(f_.region.anchors.size());
  std::vector<double> s(static_cast<size_t>(m));
  for (int i = 0; i < m; ++i) {
    s[size_t(i)] = std::sqrt(w * f_.anchor_weight(size_t(i)));
    r[i] = s[size_t(i)] * g.n.dot(g.c - at(x, f_.region.anchors[size_t(i)]));
  }
  if (!J) return true;
  for (int b = 0; b < blocks(); ++b) {
    if (!J[b]) continue;
    const Eigen::RowVector3d common = g.n.transpose() * g.dc[size_t(b)];
    for (int i = 0; i < m; ++i) {
      const int a = f_.region.anchors[size_t(i)];
      Eigen::RowVector3d row = (g.c - at(x, a)).transpose() * g.dn[size_t(b)] + common;
      if (a == b) row -= g.n.transpose();
      for (int k = 0; k < 3; ++k) J[b][3 * i + k] = s[size_t(i)] * row[k];
    }
  }
  return true;
}

bool AreaRatioCost::Evaluate(double const* const* x, double* r, double** J) const {
  RegionGeometry g;
  g.evaluate(f_.region, x, blocks(), f_.eps2, J != nullptr);
  const double s = std::sqrt(2.0 * std::max(0.0, *f_.weight));
  r[0] = s * (1.0 - g.area / f_.rest_area);
  if (J)
    for (int b = 0; b < blocks(); ++b)
      if (J[b])
        for (int k = 0; k < 3; ++k) J[b][k] = -s / f_.rest_area * g.dA[size_t(b)][k];
  return true;
}

bool NormalCost::Evaluate(double const* const* x, double* r, double** J) const {
  RegionGeometry g;
  g.evaluate(f_.region, x, blocks(), f_.eps2, J != nullptr);
  const double s = std::sqrt(std::max(0.0, *f_.weight));
  for (int k = 0; k < 3; ++k) r[k] = s * (g.n[k] - f_.rest[k]);
  V3 d = V3::Zero();  // the turn stabilizer: sqrt(t) (1/2 |n - m|^2)
  double t = 0;
  if (f_.turn_rest && f_.turn_weight) {
    d = g.n - V3(f_.turn_rest[0], f_.turn_rest[1], f_.turn_rest[2]);
    t = std::sqrt(std::max(0.0, *f_.turn_weight));
  }
  r[3] = 0.5 * t * d.squaredNorm();
  if (J)
    for (int b = 0; b < blocks(); ++b)
      if (J[b]) {
        store(J[b], M3(s * g.dn[size_t(b)]));
        const Eigen::RowVector3d row = t * d.transpose() * g.dn[size_t(b)];
        for (int k = 0; k < 3; ++k) J[b][9 + k] = row[k];
      }
  return true;
}

}  // namespace lanteri

namespace lanteri {
namespace {

// w (R(n0, n) d + c) for one region, differentiable in (n, c).
struct BlendedRegionPoint {
  Eigen::Vector3d n0, d;
  double w;
  template <typename T>
  void operator()(const T* n, const T* c, T* out) const {
    const T a[3] = {T(n0[0]), T(n0[1]), T(n0[2])};
    T R[9];
    rotation_between(a, n, R);
    for (int k = 0; k < 3; ++k)
      out[k] = T(w) * (R[3 * k] * T(d[0]) + R[3 * k + 1] * T(d[1]) + R[3 * k + 2] * T(d[2]) + c[k]);
  }
};

}  // namespace

LanteriCost::LanteriCost(LanteriKind kind, LandmarkTransform a, LandmarkTransform b,
                         double mean_edge, const double* weight, int blocks)
    : RegionCost(blocks, kind == LanteriKind::RelativeDistance ? 1 : 3),
      kind_(kind),
      a_(std::move(a)),
      b_(std::move(b)),
      mean_edge_(mean_edge),
      weight_(weight) {}

void LanteriCost::transform(const LandmarkTransform& t, double const* const* x, V3& q,
                            std::vector<M3>* dq) const {
  double rest_weight = 1.0;
  for (double w : t.blend.weights) rest_weight -= w;
  q = rest_weight * t.blend.point;
  if (dq) dq->assign(size_t(blocks()), M3::Zero());
  using Jet = ceres::Jet<double, 6>;
  for (size_t i = 0; i < t.shapes.size(); ++i) {
    const int r = t.blend.regions[i];
    RegionGeometry g;
    g.evaluate(t.shapes[i], x, blocks(), t.eps2, dq != nullptr);
    if (t.fits) {
      fitted_transform(t, i, g, x, q, dq);
      continue;
    }
    const BlendedRegionPoint f{(*t.rest_normal)[size_t(r)],
                               t.planarized(r) - (*t.rest_centroid)[size_t(r)], t.blend.weights[i]};
    Jet n[3], c[3], out[3];
    for (int k = 0; k < 3; ++k) {
      n[k] = Jet(g.n[k], k);
      c[k] = Jet(g.c[k], 3 + k);
    }
    f(n, c, out);
    Eigen::Matrix<double, 3, 6> d;
    for (int k = 0; k < 3; ++k) {
      q[k] += out[k].a;
      d.row(k) = out[k].v.transpose();
    }
    if (!dq) continue;
    for (int b = 0; b < blocks(); ++b)
      (*dq)[size_t(b)] += d.leftCols<3>() * g.dn[size_t(b)] + d.rightCols<3>() * g.dc[size_t(b)];
  }
}

void LanteriCost::fitted_transform(const LandmarkTransform& t, size_t i, const RegionGeometry& g,
                                   double const* const* x, V3& q, std::vector<M3>* dq) const {
  // q += w T_r(p) with T_r(p) = f(n_r, c_r, s) + sum_a kappa_a a' (PointMotion), s = sum_a
  // beta_a a': f through autodiff in its 9 inputs, n_r and c_r analytically, the rest linear.
  const int r = t.blend.regions[i];
  const double w = t.blend.weights[i];
  const RegionShape& shape = t.shapes[i];
  const PointMotion& m = t.motion(i);
  const std::vector<int>& corrected = t.corrected[i];
  V3 s = V3::Zero(), k_sum = V3::Zero();
  for (size_t a = 0; a < m.beta.size(); ++a) s += m.beta[a] * at(x, shape.anchors[a]);
  for (size_t a = 0; a < m.kappa.size(); ++a)
    if (corrected[a] >= 0) k_sum += m.kappa[a] * at(x, corrected[a]);
  using Jet = ceres::Jet<double, 9>;
  Jet n[3], c[3], sj[3], kj[3], out[3];
  for (int k = 0; k < 3; ++k) {
    n[k] = Jet(g.n[k], k);
    c[k] = Jet(g.c[k], 3 + k);
    sj[k] = Jet(s[k], 6 + k);
    kj[k] = Jet(k_sum[k]);
  }
  fitted_point((*t.rest_normal)[size_t(r)], m, n, c, sj, kj, out);
  Eigen::Matrix<double, 3, 9> d;
  for (int k = 0; k < 3; ++k) {
    q[k] += w * out[k].a;
    d.row(k) = w * out[k].v.transpose();
  }
  if (!dq) return;
  for (int b = 0; b < blocks(); ++b)
    (*dq)[size_t(b)] += d.leftCols<3>() * g.dn[size_t(b)] + d.middleCols<3>(3) * g.dc[size_t(b)];
  for (size_t a = 0; a < m.beta.size(); ++a)
    (*dq)[size_t(shape.anchors[a])] += m.beta[a] * d.rightCols<3>();
  for (size_t a = 0; a < m.kappa.size(); ++a)
    if (corrected[a] >= 0) (*dq)[size_t(corrected[a])] += w * m.kappa[a] * M3::Identity();
}

bool LanteriCost::Evaluate(double const* const* x, double* r, double** J) const {
  const double s = std::sqrt(std::max(0.0, *weight_));
  std::vector<M3> da, db;
  V3 qa, qb;
  transform(a_, x, qa, J ? &da : nullptr);
  if (kind_ == LanteriKind::Absolute) {
    const double k = s / mean_edge_;
    const V3 v = k * (qa - a_.blend.point);
    r[0] = v[0], r[1] = v[1], r[2] = v[2];
    if (J)
      for (int b = 0; b < blocks(); ++b)
        if (J[b]) store(J[b], M3(k * da[size_t(b)]));
    return true;
  }
  transform(b_, x, qb, J ? &db : nullptr);
  const V3 d0 = a_.blend.point - b_.blend.point;
  const double len0 = d0.norm();
  if (kind_ == LanteriKind::RelativePosition) {
    const double k = s / len0;
    const V3 v = k * ((qa - qb) - d0);
    r[0] = v[0], r[1] = v[1], r[2] = v[2];
    if (J)
      for (int b = 0; b < blocks(); ++b)
        if (J[b]) store(J[b], M3(k * (da[size_t(b)] - db[size_t(b)])));
    return true;
  }
  const V3 d = qa - qb;
  const double len = std::sqrt(d.squaredNorm() + 1e-24 * len0 * len0);
  r[0] = s * (len - len0) / len0;
  if (J) {
    const Eigen::RowVector3d u = s / len0 * d.transpose() / len;
    for (int b = 0; b < blocks(); ++b)
      if (J[b]) {
        const Eigen::RowVector3d row = u * (da[size_t(b)] - db[size_t(b)]);
        for (int k = 0; k < 3; ++k) J[b][k] = row[k];
      }
  }
  return true;
}

bool TriangleFoldCost::Evaluate(double const* const* x, double* r, double** J) const {
  using V3 = Eigen::Vector3d;
  const Eigen::Map<const V3> a(x[0]), b(x[1]), c(x[2]), rest(f_.rest_cross);
  const V3 u = b - a, v = c - a;
  const double ratio = u.cross(v).dot(rest) / f_.rest_norm2;
  const double s = std::sqrt(2.0 * f_.weight);
  const bool open = !(ratio < f_.kappa);
  r[0] = open ? 0.0 : s * (f_.kappa - ratio);
  if (!J) return true;
  // ratio = rest . (u x v) / |rest|^2: d/du = v x rest, d/dv = rest x u.
  const double k = open ? 0.0 : -s / f_.rest_norm2;
  const V3 db = k * v.cross(rest), dc = k * rest.cross(u);
  const V3 da = -(db + dc);
  const V3* d[3] = {&da, &db, &dc};
  for (int i = 0; i < 3; ++i)
    if (J[i]) Eigen::Map<V3>{J[i]} = *d[i];
  return true;
}

bool EdgeTurnCost::Evaluate(double const* const* x, double* r, double** J) const {
  using V3 = Eigen::Vector3d;
  const Eigen::Map<const V3> a(x[0]), b(x[1]), rest(f_.rest);
  const V3 d = a - b - rest;
  const double l = f_.rest_length;
  const double len = std::sqrt(d.squaredNorm() + 1e-24 * l * l);
  const double s = std::sqrt(2.0 * f_.weight);
  const bool open = !(len / l > f_.tau);
  r[0] = open ? 0.0 : s * (len / l - f_.tau);
  if (!J) return true;
  const V3 da = open ? V3::Zero() : V3(s / (l * len) * d);
  if (J[0]) Eigen::Map<V3>{J[0]} = da;
  if (J[1]) Eigen::Map<V3>{J[1]} = -da;
  return true;
}

}  // namespace lanteri
