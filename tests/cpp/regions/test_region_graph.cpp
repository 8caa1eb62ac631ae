// regions/region_graph.h: patches, borders, adjacency and corners from a face labelling.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "regions/region_graph.h"
#include "test_meshes.h"

namespace lanteri {
namespace {

using test::NamedMesh;

NamedMesh concatenate(const NamedMesh& a, const NamedMesh& b) {
  NamedMesh m{a.name + "+" + b.name, MatrixX3d(a.V.rows() + b.V.rows(), 3),
              MatrixX3i(a.F.rows() + b.F.rows(), 3)};
  m.V << a.V, b.V;
  m.F << a.F, (b.F.array() + int(a.V.rows())).matrix();
  return m;
}

using EdgeKey = std::pair<int, int>;
EdgeKey key(int a, int b) { return {std::min(a, b), std::max(a, b)}; }

// Every border edge (labels differ, or an open / non-manifold edge next to a region) appears in
// exactly one polyline, each polyline runs along its region's face orientation with the right
// sides, and polyline and adjacency lengths add up.
void expect_borders_partition_border_edges(const NamedMesh& m, const RegionGraph& g) {
  const SurfaceTopology topo(m.F, int(m.V.rows()));
  std::map<EdgeKey, int> border_edges;  // edge -> times covered
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    const int b = topo.edge_face_offsets[e], n = topo.edge_face_count(int(e));
    bool border;
    if (n == 2) {
      border = g.labels[size_t(topo.edge_faces[size_t(b)])] !=
               g.labels[size_t(topo.edge_faces[size_t(b) + 1])];
    } else {
      border = false;
      for (int i = 0; i < n; ++i) border |= g.labels[size_t(topo.edge_faces[size_t(b + i)])] >= 0;
    }
    if (border) border_edges[key(topo.edges[e][0], topo.edges[e][1])] = 0;
  }
  // Directed edges of each region's faces.
  std::map<std::pair<int, int>, std::vector<int>> directed;  // (from, to) -> labels of its faces
  for (int f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      directed[{m.F(f, k), m.F(f, (k + 1) % 3)}].push_back(g.labels[size_t(f)]);

  std::map<EdgeKey, double> pair_length;
  for (const auto& p : g.borders) {
    ASSERT_GE(p.vertices.size(), 2u);
    ASSERT_GE(p.region, 0);
    EXPECT_TRUE(p.other > p.region || p.other == kOutside || p.other == kOpenBoundary)
        << p.region << "/" << p.other;
    EXPECT_EQ(p.closed, p.vertices.front() == p.vertices.back());
    double length = 0;
    for (size_t i = 0; i + 1 < p.vertices.size(); ++i) {
      const int u = p.vertices[i], w = p.vertices[i + 1];
      auto it = border_edges.find(key(u, w));
      ASSERT_NE(it, border_edges.end()) << "polyline edge " << u << "-" << w << " is no border";
      ++it->second;
      length += (m.V.row(u) - m.V.row(w)).norm();
      // `region` has a face traversing u -> w; on a two-region border `other` has w -> u.
      const auto& fwd = directed[{u, w}];
      EXPECT_NE(std::find(fwd.begin(), fwd.end(), p.region), fwd.end())
          << "polyline " << p.region << "/" << p.other << " runs against its region at " << u;
      if (p.other >= 0 || p.other == kOutside) {
        const auto& back = directed[{w, u}];
        EXPECT_NE(std::find(back.begin(), back.end(), p.other), back.end());
      }
    }
    EXPECT_NEAR(p.length, length, 1e-9 * (1 + length));
    if (p.other >= 0) pair_length[{p.region, p.other}] += p.length;
  }
  for (const auto& [e, count] : border_edges)
    EXPECT_EQ(count, 1) << "border edge " << e.first << "-" << e.second << " covered " << count;
  ASSERT_EQ(g.adjacency.size(), pair_length.size());
  for (const auto& a : g.adjacency) {
    EXPECT_LT(a.i, a.j);
    EXPECT_NEAR(a.length, (pair_length[{a.i, a.j}]), 1e-9 * (1 + a.length));
  }
  // Corners: vertices where at least three sides (regions, outside, open boundary) meet.
  std::set<int> corners(g.corners.begin(), g.corners.end());
  EXPECT_EQ(corners.size(), g.corners.size()) << "corners repeat";
  for (int v : g.corners) {
    std::set<int> sides;
    for (int i = topo.vertex_face_offsets[size_t(v)]; i < topo.vertex_face_offsets[size_t(v) + 1];
         ++i)
      sides.insert(g.labels[size_t(topo.vertex_faces[size_t(i)])]);
    bool on_boundary = false;
    for (size_t e = 0; e < topo.edges.size(); ++e)
      if ((topo.edges[e][0] == v || topo.edges[e][1] == v) && topo.edge_face_count(int(e)) != 2)
        on_boundary = true;
    EXPECT_GE(int(sides.size()) + (on_boundary ? 1 : 0), 3) << "corner " << v;
  }
}

TEST(RegionGraph, QuadrantGridAdjacencyCornersAndBorders) {
  for (auto [n, h] : {std::pair<int, double>{2, 1.0}, {4, 1.0}, {6, 0.25}, {8, 3.0}}) {
    SCOPED_TRACE("grid n=" + std::to_string(n) + " h=" + std::to_string(h));
    const NamedMesh m = test::grid(n, h);
    const SurfaceTopology topo(m.F, int(m.V.rows()));
    const RegionGraph g = build_region_graph(m.V, m.F, topo, test::quadrant_labels(n));
    EXPECT_TRUE(g.warnings.empty());
    ASSERT_EQ(g.region_count, 4);
    const double half = 0.5 * n * h;
    for (int r = 0; r < 4; ++r) {
      EXPECT_EQ(g.region_faces[size_t(r)], 2 * (n / 2) * (n / 2));
      EXPECT_NEAR(g.region_area[size_t(r)], half * half, 1e-12 * half * half);
    }
    // Quadrants touch across the two mid lines only; 0-3 and 1-2 meet at a single vertex.
    ASSERT_EQ(g.adjacency.size(), 4u);
    const std::set<EdgeKey> pairs_expected{{0, 1}, {0, 2}, {1, 3}, {2, 3}};
    std::set<EdgeKey> pairs;
    for (const auto& a : g.adjacency) {
      pairs.insert({a.i, a.j});
      EXPECT_NEAR(a.length, half, 1e-12 * half) << a.i << "-" << a.j;
    }
    EXPECT_EQ(pairs, pairs_expected);
    // Corners: the centre (4 regions) and the 4 mid-side boundary points (2 regions + boundary).
    // The grid's own corners hold one region and the boundary: not corners.
    const int c = n / 2;
    std::set<int> expected{test::grid_vertex(n, c, c), test::grid_vertex(n, c, 0),
                           test::grid_vertex(n, c, n), test::grid_vertex(n, 0, c),
                           test::grid_vertex(n, n, c)};
    EXPECT_EQ(std::set<int>(g.corners.begin(), g.corners.end()), expected);
    // 4 region/region polylines (centre to side) and 4 region/boundary polylines, all open,
    // each from corner to corner.
    int inner = 0, boundary = 0;
    for (const auto& p : g.borders) {
      EXPECT_FALSE(p.closed);
      EXPECT_TRUE(expected.count(p.vertices.front()) && expected.count(p.vertices.back()))
          << "polyline " << p.region << "/" << p.other << " does not end at corners";
      if (p.other >= 0) {
        ++inner;
        EXPECT_EQ(int(p.vertices.size()), c + 1);
        EXPECT_NEAR(p.length, half, 1e-12 * half);
      } else {
        EXPECT_EQ(p.other, kOpenBoundary);
        ++boundary;
        EXPECT_NEAR(p.length, 2 * half, 1e-12 * half);
      }
    }
    EXPECT_EQ(inner, 4);
    EXPECT_EQ(boundary, 4);
    expect_borders_partition_border_edges(m, g);
  }
}

TEST(RegionGraph, BordersPartitionBorderEdgesOnVsaLabels) {
  for (const auto& m : test::segmentation_corpus(false)) {
    SCOPED_TRACE(m.name);
    const SurfaceTopology topo(m.F, int(m.V.rows()));
    const std::vector<int> labels = test::vsa_labels(m, 24);
    const RegionGraph g = build_region_graph(m.V, m.F, topo, labels);
    EXPECT_EQ(g.region_count, 24);
    EXPECT_EQ(g.labels, labels) << "VSA regions are connected: nothing to split";
    expect_borders_partition_border_edges(m, g);
  }
}

TEST(RegionGraph, OutsideFacesBorderTheRegion) {
  const int n = 6;
  const NamedMesh m = test::grid(n);
  std::vector<int> labels = test::quadrant_labels(n);
  for (int& l : labels) l = (l == 0 || l == 2) ? -1 : 0;  // left half outside
  const SurfaceTopology topo(m.F, int(m.V.rows()));
  const RegionGraph g = build_region_graph(m.V, m.F, topo, labels);
  EXPECT_EQ(g.region_count, 1);
  EXPECT_TRUE(g.adjacency.empty());
  double outside_length = 0;
  for (const auto& p : g.borders)
    if (p.other == kOutside) outside_length += p.length;
  EXPECT_NEAR(outside_length, double(n), 1e-12);
  expect_borders_partition_border_edges(m, g);
}

TEST(RegionGraph, LabelInTwoPatchesIsSplitWithWarning) {
  for (int n : {6, 9}) {
    SCOPED_TRACE(n);
    const NamedMesh m = test::grid(n);
    // Columns: first and last third label 0, middle third label 1.
    std::vector<int> labels;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int l = (i >= n / 3 && i < 2 * n / 3) ? 1 : 0;
        labels.insert(labels.end(), {l, l});
      }
    const SurfaceTopology topo(m.F, int(m.V.rows()));
    const RegionGraph g = build_region_graph(m.V, m.F, topo, labels);
    ASSERT_EQ(g.region_count, 3);
    ASSERT_EQ(g.warnings.size(), 1u);
    EXPECT_NE(g.warnings[0].find("region 0 was in 2 separate patches"), std::string::npos)
        << g.warnings[0];
    for (int r = 0; r < 3; ++r) {
      EXPECT_EQ(test::count_patches(topo, g.labels, r), 1) << r;
      EXPECT_EQ(g.region_faces[size_t(r)], 2 * n * (n / 3));
    }
    // Faces labelled 1 keep their label; faces labelled 0 become 0 or 2.
    for (size_t f = 0; f < labels.size(); ++f) {
      if (labels[f] == 1) {
        EXPECT_EQ(g.labels[f], 1);
      } else {
        EXPECT_TRUE(g.labels[f] == 0 || g.labels[f] == 2);
      }
    }
    EXPECT_EQ(g.adjacency.size(), 2u);
    expect_borders_partition_border_edges(m, g);
  }
}

TEST(RegionGraph, BadLabelsThrowInputError) {
  for (const auto& m : test::small_corpus()) {
    SCOPED_TRACE(m.name);
    const SurfaceTopology topo(m.F, int(m.V.rows()));
    const size_t nF = size_t(m.F.rows());
    EXPECT_THROW(build_region_graph(m.V, m.F, topo, std::vector<int>(nF - 1, 0)), InputError);
    EXPECT_THROW(build_region_graph(m.V, m.F, topo, std::vector<int>(nF + 1, 0)), InputError);
    std::vector<int> labels(nF, 0);
    labels[nF / 2] = -2;
    try {
      build_region_graph(m.V, m.F, topo, labels);
      ADD_FAILURE() << "label -2 accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("-2"), std::string::npos) << e.what();
    }
    EXPECT_THROW(build_region_graph(m.V, m.F, topo, std::vector<int>(nF, -1)), InputError);
    EXPECT_NO_THROW(build_region_graph(m.V, m.F, topo, std::vector<int>(nF, 0)));
  }
}

TEST(RegionGraph, RegionCoveringClosedComponentWarns) {
  for (const auto& closed : {test::tetrahedron(), test::cube()}) {
    SCOPED_TRACE(closed.name);
    const NamedMesh m = concatenate(closed, test::grid(3));
    std::vector<int> labels(size_t(m.F.rows()), 1);
    std::fill(labels.begin(), labels.begin() + closed.F.rows(), 0);
    const SurfaceTopology topo(m.F, int(m.V.rows()));
    const RegionGraph g = build_region_graph(m.V, m.F, topo, labels);
    ASSERT_EQ(g.warnings.size(), 1u);
    EXPECT_NE(g.warnings[0].find("region 0 has no border"), std::string::npos) << g.warnings[0];
    for (const auto& p : g.borders) EXPECT_NE(p.region, 0);
    EXPECT_TRUE(g.corners.empty());
  }
}

}  // namespace
}  // namespace lanteri
