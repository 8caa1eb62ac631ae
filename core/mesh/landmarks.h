// Landmarks: named points on the surface (eye corners, nose tip, chin ...), used by the Lanteri
// constraints (stylization) and found by the face template fit (regions).
#pragma once

#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace lanteri {

// Landmark names Lanteri knows. `_l` is the subject's own left (+X when the face looks along -Y
// with Z up).
const std::vector<std::string>& landmark_names();

// A named surface point: a vertex, or a face with barycentric coordinates.
struct Landmark {
  std::string name;
  int vertex = -1;
  int face = -1;
  Vec3 barycentric = Vec3::Zero();
};

// Position of a landmark on the mesh V, F.
Vec3 landmark_position(const MatrixX3d& V, const MatrixX3i& F, const Landmark& l);

// Snaps a point to the closest point on the mesh surface (face + barycentric).
Landmark landmark_from_point(const MatrixX3d& V, const MatrixX3i& F, const std::string& name,
                             const Vec3& p);

// Closest point on triangle (a, b, c) to p, as barycentric coordinates.
Vec3 closest_barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace lanteri
