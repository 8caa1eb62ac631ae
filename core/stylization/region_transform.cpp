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
