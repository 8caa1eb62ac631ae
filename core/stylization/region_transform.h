// Region transforms, paper Eq. 3-5: T_r = T^r_r T^p_r(mu), the rigid motion implied by a region
// plane's change (n_r, c_r) -> (n_r', c_r') after the planarization that scales distances to the
// plane (n_r, c_r) by (1 - mu).
#pragma once

#include <Eigen/Core>
#include <cmath>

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

}  // namespace lanteri
