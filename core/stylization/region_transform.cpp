#include "stylization/region_transform.h"

#include <Eigen/Geometry>

namespace lanteri {

Affine region_transform(const Eigen::Vector3d& n0, const Eigen::Vector3d& c0,
                        const Eigen::Vector3d& n1, const Eigen::Vector3d& c1, double mu,
                        const Eigen::Vector3d& plane_n, const Eigen::Vector3d& plane_c) {
  double R[9];
  rotation_between(n0.data(), n1.data(), R);
  const Eigen::Matrix3d rot = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R);
  // T^p(mu) x = x - mu n (n . (x - c)),  T^r x = R (x - c0) + c1.
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - mu * plane_n * plane_n.transpose();
  const Eigen::Vector3d p = mu * plane_n.dot(plane_c) * plane_n;
  Affine t;
  t.A = rot * P;
  t.b = rot * (p - c0) + c1;
  return t;
}

}  // namespace lanteri

namespace lanteri {

AnchorFit anchor_fit(const std::vector<Eigen::Vector3d>& rest,
                     const std::vector<Eigen::Vector3d>& scan, const std::vector<double>& weight,
                     const Eigen::Vector3d& n0, const Eigen::Vector3d& c0) {
  AnchorFit f;
  f.n0 = n0;
  f.c0 = c0;
  const Eigen::Vector3d u = n0.unitOrthogonal();
  f.E.col(0) = u;
  f.E.col(1) = n0.cross(u);
  double total = 0;
  for (double w : weight) total += std::max(0.0, w);
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  double spread = 0;
  for (size_t a = 0; a < weight.size(); ++a) {
    // Weightless anchors (no border length of their own) count as one each.
    const double w = total > 0 ? std::max(0.0, weight[a]) : 1.0;
    Eigen::Vector3d z;
    z << f.E.transpose() * (rest[a] - c0), 1.0;
    f.z.push_back(z);
    f.weight.push_back(w);
    G += w * z * z.transpose();
    spread += w * z.head<2>().squaredNorm();
  }
  // A ridge of 1 % of the anchors' spread: enough to fix M where the anchors cannot (three
  // anchors, collinear anchors), too little to keep it from following them elsewhere.
  f.ridge = 0.01 * std::max(spread, 1e-300) / 2.0;
  G(0, 0) += f.ridge;
  G(1, 1) += f.ridge;
  if (G(2, 2) <= 0) G(2, 2) = 1.0;  // no anchors: the translation stays zero
  f.Ginv = G.inverse();

  f.scan = scan;
  for (size_t a = 0; a < rest.size(); ++a) f.offset.push_back(scan[a] - rest[a]);
  return f;
}

namespace {

// The fitted affine map (no planarization), as A, b.
Affine fitted_affine(const AnchorFit& fit, const std::vector<Eigen::Vector3d>& current,
                     const Eigen::Vector3d& n1, const Eigen::Vector3d& c1) {
  double Rd[9];
  rotation_between(fit.n0.data(), n1.data(), Rd);
  const Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Rd);
  // [M t] = (sum_a l_a Q_a z_a^T + ridge [I 0]) Ginv, Q_a = E^T R^T (a' - c1).
  Eigen::Matrix<double, 2, 3> W = Eigen::Matrix<double, 2, 3>::Zero();
  W.leftCols<2>() = fit.ridge * Eigen::Matrix2d::Identity();
  for (size_t a = 0; a < fit.z.size(); ++a)
    W += fit.weight[a] * (fit.E.transpose() * (R.transpose() * (current[a] - c1))) *
         fit.z[a].transpose();
  W = W * fit.Ginv;
  Affine out;
  out.A = R * (fit.E * W.leftCols<2>() * fit.E.transpose() + fit.n0 * fit.n0.transpose());
  out.b = c1 + R * (fit.E * W.col(2)) - out.A * fit.c0;
  return out;
}

// The point's coefficients under the affine part alone (PointMotion without the correction).
void affine_coefficients(const AnchorFit& fit, const Eigen::Vector3d& p, PointMotion& m) {
  Eigen::Vector3d zp;
  zp << fit.E.transpose() * (p - fit.c0), 1.0;
  const Eigen::Vector3d g = fit.Ginv * zp;
  m.beta.resize(fit.z.size());
  for (size_t a = 0; a < fit.z.size(); ++a) m.beta[a] = fit.weight[a] * fit.z[a].dot(g);
  m.gamma = fit.E * (fit.ridge * g.head<2>());
  m.height = fit.n0.dot(p - fit.c0);
  m.centre = 1.0;
}

}  // namespace

Affine fitted_region_transform(const AnchorFit& fit, const std::vector<Eigen::Vector3d>& current,
                               const Eigen::Vector3d& n1, const Eigen::Vector3d& c1, double mu,
                               const Eigen::Vector3d& plane_n, const Eigen::Vector3d& plane_c) {
  const Affine T0 = fitted_affine(fit, current, n1, c1);
  // After T^p(mu): x -> x - mu n (n . (x - c)).
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - mu * plane_n * plane_n.transpose();
  const Eigen::Vector3d p = mu * plane_n.dot(plane_c) * plane_n;
  Affine out;
  out.A = T0.A * P;
  out.b = T0.A * p + T0.b;
  return out;
}

MatrixX3d anchor_residuals(const AnchorFit& fit, const std::vector<Eigen::Vector3d>& current,
                           const Eigen::Vector3d& n1, const Eigen::Vector3d& c1) {
  const Affine T0 = fitted_affine(fit, current, n1, c1);
  MatrixX3d r(Eigen::Index(fit.scan.size()), 3);
  for (size_t a = 0; a < fit.scan.size(); ++a)
    r.row(Eigen::Index(a)) = fit.offset[a] + current[a] - T0(fit.scan[a]);
  return r;
}

PointMotion point_motion(const AnchorFit& fit, const Eigen::Vector3d& p_planar,
                         const std::vector<double>& kappa) {
  PointMotion m;
  affine_coefficients(fit, p_planar, m);
  m.kappa.assign(fit.scan.size(), 0.0);
  if (kappa.size() != fit.scan.size()) return m;
  // + sum_a kappa_a r_a, r_a = offset_a + a' - T0(x_a): T0(x_a) is linear in the same
  // coefficients, so it folds into them.
  PointMotion at;
  for (size_t a = 0; a < fit.scan.size(); ++a) {
    const double k = kappa[a];
    if (k == 0.0) continue;
    affine_coefficients(fit, fit.scan[a], at);
    for (size_t b = 0; b < m.beta.size(); ++b) m.beta[b] -= k * at.beta[b];
    m.gamma -= k * at.gamma;
    m.height -= k * at.height;
    m.centre -= k;
    m.kappa[a] = k;
    m.constant += k * fit.offset[a];
  }
  return m;
}

}  // namespace lanteri
