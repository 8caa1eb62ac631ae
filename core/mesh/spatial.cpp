#include "mesh/spatial.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <cstdint>
#include <nanoflann.hpp>
#include <vector>

#include "mesh/landmarks.h"

namespace lanteri {

// nanoflann's view of a row-major #P by 3 matrix.
struct PointCloudAdaptor {
  const MatrixX3d& P;
  size_t kdtree_get_point_count() const { return size_t(P.rows()); }
  double kdtree_get_pt(size_t i, size_t d) const { return P(Eigen::Index(i), Eigen::Index(d)); }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloudAdaptor>,
                                        PointCloudAdaptor, 3, uint32_t>;

struct PointIndex::Impl {
  MatrixX3d P;
  PointCloudAdaptor adaptor{P};
  KdTree tree;
  explicit Impl(const MatrixX3d& points)
      : P(points), tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    tree.buildIndex();
  }
};

PointIndex::PointIndex(const MatrixX3d& P) : impl_(std::make_unique<Impl>(P)) {
  if (P.rows() == 0) throw InputError("cannot search an empty set of points");
}
PointIndex::~PointIndex() = default;

int PointIndex::nearest(const Vec3& q, double* distance2) const {
  uint32_t i = 0;
  double d2 = 0;
  impl_->tree.knnSearch(q.data(), 1, &i, &d2);
  if (distance2) *distance2 = d2;
  return int(i);
}

int PointIndex::nearest_k(const Vec3& q, int k, int* indices, double* distances2) const {
  std::vector<uint32_t> idx(static_cast<size_t>(k));
  const int n = int(impl_->tree.knnSearch(q.data(), size_t(k), idx.data(), distances2));
  for (int i = 0; i < n; ++i) indices[i] = int(idx[size_t(i)]);
  return n;
}

using Kernel = CGAL::Simple_cartesian<double>;
using Triangle = Kernel::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

struct SurfaceIndex::Impl {
  MatrixX3d V;
  MatrixX3i F;
  std::vector<Triangle> triangles;
  std::vector<int> face_of;  // triangle -> face of F
  AabbTree tree;
  Impl(const MatrixX3d& V_, const MatrixX3i& F_) : V(V_), F(F_) {
    auto point = [&](int v) { return Kernel::Point_3(V(v, 0), V(v, 1), V(v, 2)); };
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      Triangle t(point(F(f, 0)), point(F(f, 1)), point(F(f, 2)));
      if (t.is_degenerate()) continue;
      triangles.push_back(t);
      face_of.push_back(int(f));
    }
    if (triangles.empty()) throw InputError("the mesh has no triangle with a non-zero area");
    tree.insert(triangles.begin(), triangles.end());
    tree.accelerate_distance_queries();
  }
};

SurfaceIndex::SurfaceIndex(const MatrixX3d& V, const MatrixX3i& F)
    : impl_(std::make_unique<Impl>(V, F)) {}
SurfaceIndex::~SurfaceIndex() = default;

SurfacePoint SurfaceIndex::closest(const Vec3& q) const {
  const auto hit = impl_->tree.closest_point_and_primitive(Kernel::Point_3(q[0], q[1], q[2]));
  SurfacePoint s;
  s.face = impl_->face_of[size_t(hit.second - impl_->triangles.begin())];
  const MatrixX3d& V = impl_->V;
  const MatrixX3i& F = impl_->F;
  const Vec3 a = V.row(F(s.face, 0)), b = V.row(F(s.face, 1)), c = V.row(F(s.face, 2));
  s.barycentric = closest_barycentric(q, a, b, c);
  s.point = s.barycentric[0] * a + s.barycentric[1] * b + s.barycentric[2] * c;
  s.distance = (s.point - q).norm();
  return s;
}

}  // namespace lanteri
