// Spatial queries over a mesh: nearest points (a KD-tree, nanoflann) and closest surface points
// (an AABB tree of triangles, CGAL). Both are built once and answer queries from many threads.
#pragma once

#include <memory>

#include "mesh/mesh.h"

namespace lanteri {

// Nearest of a fixed set of points P (#P by 3).
class PointIndex {
 public:
  explicit PointIndex(const MatrixX3d& P);
  ~PointIndex();
  // Index of the point nearest q; `distance2` receives its squared distance.
  int nearest(const Vec3& q, double* distance2 = nullptr) const;
  // The k nearest points (fewer if #P < k), nearest first.
  int nearest_k(const Vec3& q, int k, int* indices, double* distances2) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A point on the surface: the face it lies in and its barycentric coordinates there.
struct SurfacePoint {
  int face = -1;
  Vec3 barycentric = Vec3::Zero();
  Vec3 point = Vec3::Zero();
  double distance = 0.0;  // from the query
};

// Closest point on the triangles of V, F. Degenerate triangles are skipped.
class SurfaceIndex {
 public:
  SurfaceIndex(const MatrixX3d& V, const MatrixX3i& F);
  ~SurfaceIndex();
  SurfacePoint closest(const Vec3& q) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lanteri
