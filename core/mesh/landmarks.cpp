#include "mesh/landmarks.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lanteri {

const std::vector<std::string>& landmark_names() {
  static const std::vector<std::string> names = {
      "inner_eye_corner_l", "inner_eye_corner_r", "outer_eye_corner_l", "outer_eye_corner_r",
      "brow_mid_l",         "brow_mid_r",         "nose_bridge",        "nose_tip",
      "nose_wing_l",        "nose_wing_r",        "mouth_corner_l",     "mouth_corner_r",
      "chin_tip",           "ear_base_l",         "ear_base_r"};
  return names;
}

Vec3 landmark_position(const MatrixX3d& V, const MatrixX3i& F, const Landmark& l) {
  if (l.vertex >= 0) {
    if (l.vertex >= V.rows())
      throw InputError("landmark '" + l.name + "' names vertex " + std::to_string(l.vertex) +
                       " but the mesh has " + std::to_string(V.rows()));
    return V.row(l.vertex);
  }
  if (l.face < 0 || l.face >= F.rows())
    throw InputError("landmark '" + l.name + "' names no valid vertex or face");
  Vec3 p = Vec3::Zero();
  for (int k = 0; k < 3; ++k) p += l.barycentric[k] * V.row(F(l.face, k)).transpose();
  return p;
}

// Closest point on triangle (a, b, c) to p, as barycentric coordinates (Ericson, RTCD 5.1.5).
Vec3 closest_barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return {1, 0, 0};
  const double v = vb / denom, w = vc / denom;
  return {1 - v - w, v, w};
}

Landmark landmark_from_point(const MatrixX3d& V, const MatrixX3i& F, const std::string& name,
                             const Vec3& p) {
  if (!p.allFinite()) throw InputError("landmark '" + name + "' has a NaN or infinite coordinate");
  Landmark best;
  best.name = name;
  double best_d = std::numeric_limits<double>::infinity();
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Vec3 bc = closest_barycentric(p, a, b, c);
    const double d = (bc[0] * a + bc[1] * b + bc[2] * c - p).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best.face = int(f);
      best.barycentric = bc;
    }
  }
  return best;
}

}  // namespace lanteri
