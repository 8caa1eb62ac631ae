// abstraction/abstraction.h: anchors, coarse border edges, region planes and coarse triangles.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <map>
#include <set>

#include "abstraction/abstraction.h"
#include "test_meshes.h"

namespace lanteri {
namespace {

using test::NamedMesh;

struct Case {
  NamedMesh mesh;
  std::vector<int> labels;
};

std::vector<Case> corpus(bool with_shared) {
  std::vector<Case> out;
  out.push_back({test::grid(8, 0.5), test::quadrant_labels(8)});
  for (auto& m : test::segmentation_corpus(with_shared)) {
    auto labels = test::vsa_labels(m, 24);
    out.push_back({std::move(m), std::move(labels)});
  }
  return out;
}

Abstraction abstraction_of(const Case& c) {
  const SurfaceTopology topo(c.mesh.F, int(c.mesh.V.rows()));
  return build_abstraction(c.mesh.V, c.mesh.F, topo, c.labels);
}

// Whether region r's anchor loop, projected onto its plane, crosses itself or puts two anchors
// on one point: the case the constrained triangulation cannot tile.
bool loop_folds_in_plane(const Abstraction& a, int r) {
  const Vec3 n = a.plane_normal.row(r);
  const Vec3 e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  auto project = [&](int anchor) {
    const Vec3 p = a.anchor_position.row(anchor);
    return Eigen::Vector2d(p.dot(e1), p.dot(e2));
  };
  auto orient = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& s) {
    const double d = (q - p).x() * (s - p).y() - (q - p).y() * (s - p).x();
    return (d > 0) - (d < 0);
  };
  const auto& anchors = a.region_anchors[size_t(r)];
  for (size_t i = 0; i < anchors.size(); ++i)
    for (size_t j = i + 1; j < anchors.size(); ++j)
      if ((project(anchors[i]) - project(anchors[j])).norm() <= 1e-12) return true;
  const auto& edges = a.region_loop_edges[size_t(r)];
  for (size_t i = 0; i < edges.size(); ++i)
    for (size_t j = i + 1; j < edges.size(); ++j) {
      const auto& e = edges[i];
      const auto& f = edges[j];
      if (e[0] == f[0] || e[0] == f[1] || e[1] == f[0] || e[1] == f[1]) continue;
      const auto p = project(e[0]), q = project(e[1]), u = project(f[0]), v = project(f[1]);
      if (orient(p, q, u) * orient(p, q, v) <= 0 && orient(u, v, p) * orient(u, v, q) <= 0)
        return true;
    }
  return false;
}

void expect_abstraction_invariants(const Case& c, const Abstraction& a) {
  const RegionGraph& g = a.graph;
  const int K = g.region_count;
  const int A = int(a.anchor_vertex.size());
  ASSERT_GE(A, 3);
  ASSERT_FALSE(a.edges.empty());
  ASSERT_FALSE(a.triangles.empty());
  ASSERT_EQ(a.anchor_position.rows(), A);
  ASSERT_EQ(a.anchor_fixed.size(), size_t(A));
  std::map<int, int> anchor_of;
  for (int i = 0; i < A; ++i) {
    EXPECT_TRUE(anchor_of.emplace(a.anchor_vertex[size_t(i)], i).second) << "vertex anchored twice";
    EXPECT_EQ(a.anchor_position.row(i), c.mesh.V.row(a.anchor_vertex[size_t(i)]));
  }
  // Every corner is an anchor.
  for (int v : g.corners) EXPECT_TRUE(anchor_of.count(v)) << "corner " << v << " has no anchor";

  // Every coarse edge joins consecutive anchors of one border polyline, in its direction.
  ASSERT_EQ(a.border_anchor_index.size(), g.borders.size());
  std::vector<int> edges_per_border(g.borders.size(), 0);
  for (const auto& e : a.edges) {
    ASSERT_GE(e.border, 0);
    ASSERT_LT(e.border, int(g.borders.size()));
    const BorderPolyline& b = g.borders[size_t(e.border)];
    EXPECT_EQ(e.region, b.region);
    EXPECT_EQ(e.other, b.other);
    const auto& idx = a.border_anchor_index[size_t(e.border)];
    const int s = edges_per_border[size_t(e.border)]++;
    ASSERT_LT(size_t(s) + 1, idx.size());
    EXPECT_EQ(a.anchor_vertex[size_t(e.a)], b.vertices[size_t(idx[size_t(s)])]);
    EXPECT_EQ(a.anchor_vertex[size_t(e.b)], b.vertices[size_t(idx[size_t(s) + 1])]);
    EXPECT_NE(e.a, e.b);
    // Both ends are on the border.
    for (int anchor : {e.a, e.b})
      EXPECT_NE(std::find(b.vertices.begin(), b.vertices.end(), a.anchor_vertex[size_t(anchor)]),
                b.vertices.end());
  }
  for (size_t bi = 0; bi < g.borders.size(); ++bi) {
    const auto& idx = a.border_anchor_index[bi];
    ASSERT_GE(idx.size(), 2u);
    EXPECT_EQ(idx.front(), 0);
    EXPECT_EQ(idx.back(), int(g.borders[bi].vertices.size()) - 1);
    EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
    EXPECT_EQ(edges_per_border[bi], int(idx.size()) - 1) << "border " << bi;
  }

  // Fixed anchors: exactly those on a border with the open boundary or outside.
  std::vector<char> fixed(size_t(A), 0);
  for (const auto& e : a.edges)
    if (e.other < 0) fixed[size_t(e.a)] = fixed[size_t(e.b)] = 1;
  EXPECT_EQ(a.anchor_fixed, fixed);

  // Regions: >= 3 anchors, a closed directed loop, a unit plane normal.
  ASSERT_EQ(a.plane_normal.rows(), K);
  ASSERT_EQ(a.region_anchors.size(), size_t(K));
  for (int r = 0; r < K; ++r) {
    SCOPED_TRACE("region " + std::to_string(r));
    EXPECT_NEAR(a.plane_normal.row(r).norm(), 1.0, 1e-12);
    EXPECT_GE(a.region_anchors[size_t(r)].size(), 3u);
    std::map<int, int> balance;
    for (const auto& e : a.region_loop_edges[size_t(r)]) {
      ++balance[e[0]];
      --balance[e[1]];
    }
    for (const auto& [anchor, b] : balance) EXPECT_EQ(b, 0) << "loop open at anchor " << anchor;
  }

  // Coarse triangles project onto their region's plane without flips, and tile the loop.
  ASSERT_EQ(a.triangles.size(), a.triangle_region.size());
  std::vector<double> triangle_area(size_t(K), 0.0);
  for (size_t t = 0; t < a.triangles.size(); ++t) {
    const int r = a.triangle_region[t];
    const Vec3 p = a.anchor_position.row(a.triangles[t][0]);
    const Vec3 q = a.anchor_position.row(a.triangles[t][1]);
    const Vec3 s = a.anchor_position.row(a.triangles[t][2]);
    const Vec3 n = a.plane_normal.row(r);
    const double projected = 0.5 * (q - p).cross(s - p).dot(n);
    EXPECT_GT(projected, 0.0) << "coarse triangle " << t << " of region " << r << " is flipped";
    triangle_area[size_t(r)] += projected;
  }
  int folded = 0;
  for (int r = 0; r < K; ++r) {
    Vec3 loop = Vec3::Zero();
    for (const auto& e : a.region_loop_edges[size_t(r)])
      loop += 0.5 * Vec3(a.anchor_position.row(e[0])).cross(Vec3(a.anchor_position.row(e[1])));
    const double loop_area = loop.dot(a.plane_normal.row(r));
    EXPECT_GT(loop_area, 0.0) << "region " << r << " loop runs against its normal";
    EXPECT_GT(std::count(a.triangle_region.begin(), a.triangle_region.end(), r), 0)
        << "region " << r << " has no coarse triangle";
    // Where the anchor loop is a simple polygon in the region's plane, the triangles tile it.
    // Where it folds over itself the triangulation cannot, and the abstraction must say so.
    if (loop_folds_in_plane(a, r)) {
      ++folded;
      continue;
    }
    EXPECT_NEAR(triangle_area[size_t(r)], loop_area, 1e-6 * std::abs(loop_area))
        << "triangles of region " << r << " do not tile its (simple) anchor loop";
  }
  EXPECT_EQ(a.fold_warning.find("borders that cross in") != std::string::npos, folded > 0)
      << folded << " regions fold in their plane: " << a.fold_warning;
  EXPECT_EQ(int(a.folded_regions.size()), folded);
  for (const auto& w : a.warnings)  // the folds change only the coarse triangles
    EXPECT_EQ(w.find("borders that cross in"), std::string::npos) << w;
  ::testing::Test::RecordProperty("folded_regions", folded);
}

TEST(Abstraction, InvariantsOnBuiltinAndGrid) {
  for (const auto& c : corpus(false)) {
    SCOPED_TRACE(c.mesh.name);
    expect_abstraction_invariants(c, abstraction_of(c));
  }
}

TEST(Abstraction, InvariantsOnSharedModels) {
  LANTERI_REQUIRE_SHARED();
  for (const auto& c : corpus(true)) {
    if (c.mesh.name.rfind("builtin", 0) == 0 || c.mesh.name.rfind("grid", 0) == 0) continue;
    SCOPED_TRACE(c.mesh.name);
    expect_abstraction_invariants(c, abstraction_of(c));
  }
}

TEST(Abstraction, QuadrantGridAnchorsAreTheCornersAndAreFixedOnTheBoundary) {
  const int n = 8;
  const Case c{test::grid(n, 0.5), test::quadrant_labels(n)};
  const Abstraction a = abstraction_of(c);
  // Straight borders: no chord splits are needed beyond what makes every region a polygon.
  std::set<int> anchors(a.anchor_vertex.begin(), a.anchor_vertex.end());
  for (int v : a.graph.corners) EXPECT_TRUE(anchors.count(v));
  const int centre = test::grid_vertex(n, n / 2, n / 2);
  for (int i = 0; i < int(a.anchor_vertex.size()); ++i)
    EXPECT_EQ(bool(a.anchor_fixed[size_t(i)]), a.anchor_vertex[size_t(i)] != centre)
        << "only the centre corner is off the open boundary";
  for (int r = 0; r < 4; ++r) {
    EXPECT_NEAR(a.plane_normal(r, 2), 1.0, 1e-12);
    // Quadrant centroids at (n h / 4) and (3 n h / 4).
    const double lo = 0.25 * n * 0.5, hi = 0.75 * n * 0.5;
    EXPECT_NEAR(a.plane_centroid(r, 0), (r & 1) ? hi : lo, 1e-12);
    EXPECT_NEAR(a.plane_centroid(r, 1), (r & 2) ? hi : lo, 1e-12);
  }
}

TEST(Abstraction, TighterChordToleranceAddsAnchors) {
  const NamedMesh m{"builtin_head(4)", test::head(4).V, test::head(4).F};
  const Case c{m, test::vsa_labels(m, 24)};
  const SurfaceTopology topo(m.F, int(m.V.rows()));
  size_t previous = 0;
  for (double tol : {0.4, 0.1, 0.02}) {
    AbstractionOptions o;
    o.chord_tolerance = tol;
    const Abstraction a = build_abstraction(m.V, m.F, topo, c.labels, o);
    EXPECT_GT(a.anchor_vertex.size(), previous) << "tolerance " << tol;
    previous = a.anchor_vertex.size();
    expect_abstraction_invariants(c, a);
  }
}

TEST(Abstraction, BadLabelsThrow) {
  const NamedMesh m = test::grid(4);
  const SurfaceTopology topo(m.F, int(m.V.rows()));
  EXPECT_THROW(build_abstraction(m.V, m.F, topo, std::vector<int>(3, 0)), InputError);
  EXPECT_THROW(build_abstraction(m.V, m.F, topo, std::vector<int>(size_t(m.F.rows()), -5)),
               InputError);
}

}  // namespace
}  // namespace lanteri
