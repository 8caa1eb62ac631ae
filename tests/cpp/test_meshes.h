// The test corpus: small hand-made meshes whose counts are known exactly, the project's own
// builtin head, and (when ../shared is present) public test meshes.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "mesh/builtin.h"
#include "mesh/mesh.h"
#include "regions/vsa.h"

namespace lanteri::test {

struct NamedMesh {
  std::string name;
  MatrixX3d V;
  MatrixX3i F;
};

inline MatrixX3d positions(const std::vector<Vec3>& p) {
  MatrixX3d V(Eigen::Index(p.size()), 3);
  for (size_t i = 0; i < p.size(); ++i) V.row(Eigen::Index(i)) = p[i];
  return V;
}
inline MatrixX3i faces(const std::vector<std::array<int, 3>>& f) {
  MatrixX3i F(Eigen::Index(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) F.row(Eigen::Index(i)) << f[i][0], f[i][1], f[i][2];
  return F;
}

// Closed, outward-oriented: V 4, E 6, F 4.
inline NamedMesh tetrahedron() {
  return {"tetrahedron", positions({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)}),
          faces({{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}})};
}

// Unit cube, closed, outward-oriented: V 8, E 18, F 12.
inline NamedMesh cube() {
  std::vector<Vec3> p;
  for (int i = 0; i < 8; ++i) p.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  return {"cube", positions(p),
          faces({{0, 2, 1},
                 {1, 2, 3},  // z = 0, normal -z
                 {4, 5, 6},
                 {5, 7, 6},  // z = 1, normal +z
                 {0, 1, 4},
                 {1, 5, 4},  // y = 0, normal -y
                 {2, 6, 3},
                 {3, 6, 7},  // y = 1, normal +y
                 {0, 4, 2},
                 {2, 4, 6},  // x = 0, normal -x
                 {1, 3, 5},
                 {3, 7, 5}})};  // x = 1, normal +x
}

// Flat n x n grid of unit-h cells in z = 0, two triangles per cell, normals +z, open boundary.
// Vertex (i, j) is i + (n + 1) j; cell (i, j) holds faces 2 (i + n j) and 2 (i + n j) + 1.
inline NamedMesh grid(int n, double h = 1.0) {
  std::vector<Vec3> p;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) p.emplace_back(i * h, j * h, 0.0);
  std::vector<std::array<int, 3>> f;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = i + (n + 1) * j, b = a + 1, c = a + n + 2, d = a + n + 1;
      f.push_back({a, b, c});
      f.push_back({a, c, d});
    }
  return {"grid" + std::to_string(n), positions(p), faces(f)};
}
inline int grid_vertex(int n, int i, int j) { return i + (n + 1) * j; }

// Labels by quadrant of a grid(n), n even: 0 = (low x, low y), 1 = high x, 2 = high y, 3 = both.
inline std::vector<int> quadrant_labels(int n) {
  std::vector<int> labels;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int l = (i >= n / 2 ? 1 : 0) + (j >= n / 2 ? 2 : 0);
      labels.push_back(l);
      labels.push_back(l);
    }
  return labels;
}

// Two triangles with no vertex in common: 2 components.
inline NamedMesh two_triangles() {
  return {"two_triangles",
          positions({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(3, 0, 0), Vec3(4, 0, 0),
                     Vec3(3, 1, 0)}),
          faces({{0, 1, 2}, {3, 4, 5}})};
}

// Two triangles that share only vertex 0: one non-manifold vertex.
inline NamedMesh bowtie() {
  return {
      "bowtie",
      positions({Vec3(0, 0, 0), Vec3(1, 1, 0), Vec3(1, -1, 0), Vec3(-1, 1, 0), Vec3(-1, -1, 0)}),
      faces({{0, 2, 1}, {0, 3, 4}})};
}

// Three triangles on the edge (0, 1): one non-manifold edge.
inline NamedMesh three_on_edge() {
  return {
      "three_on_edge",
      positions({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 1, 0), Vec3(0.5, -1, 0), Vec3(0.5, 0, 1)}),
      faces({{0, 1, 2}, {1, 0, 3}, {0, 1, 4}})};
}

// The small manifold corpus every structural test loops over.
inline std::vector<NamedMesh> small_corpus() {
  return {tetrahedron(), cube(), grid(4), grid(7, 0.3)};
}

// Builtin heads, built once per test process.
inline const BuiltinHead& head(int subdivisions) {
  static std::map<int, BuiltinHead> cache;
  auto it = cache.find(subdivisions);
  if (it == cache.end()) it = cache.emplace(subdivisions, builtin_head(subdivisions)).first;
  return it->second;
}

inline std::string shared_dir() { return LANTERI_SHARED_DIR; }
inline bool shared_available() {
  std::ifstream probe(shared_dir() + "/data/models/fandisk.obj");
  return bool(probe);
}
// Loads a mesh from ../shared/data/models (call after checking shared_available()).
inline NamedMesh shared_model(const std::string& file) {
  TriangleMesh m = load_mesh(shared_dir() + "/data/models/" + file);
  return {file, m.V, m.F};
}
#define LANTERI_REQUIRE_SHARED()                                                   \
  do {                                                                             \
    if (!::lanteri::test::shared_available())                                      \
      GTEST_SKIP() << "../shared not found: " << ::lanteri::test::shared_dir()     \
                   << " (public test meshes live beside the checkout, not in it)"; \
  } while (0)

// The mesh corpus for segmentation-level tests: the builtin head, plus shared bunny and fandisk.
inline std::vector<NamedMesh> segmentation_corpus(bool with_shared) {
  std::vector<NamedMesh> out;
  out.push_back({"builtin_head(4)", head(4).V, head(4).F});
  if (with_shared && shared_available()) {
    out.push_back(shared_model("stanford-bunny.obj"));
    out.push_back(shared_model("fandisk.obj"));
  }
  return out;
}

// VSA labels, the way the pipeline makes them.
inline std::vector<int> vsa_labels(const NamedMesh& m, int K = 24, unsigned seed = 0) {
  SurfaceTopology topo(m.F, int(m.V.rows()));
  VsaOptions o;
  o.regions = K;
  o.seed = seed;
  return segment_vsa(m.V, m.F, topo, o).labels;
}

// Our own check of "each label is one patch": BFS over faces across manifold edges.
inline int count_patches(const SurfaceTopology& topo, const std::vector<int>& labels, int label) {
  std::vector<char> seen(labels.size(), 0);
  int patches = 0;
  for (size_t s = 0; s < labels.size(); ++s) {
    if (labels[s] != label || seen[s]) continue;
    ++patches;
    std::vector<int> queue{int(s)};
    seen[s] = 1;
    for (size_t q = 0; q < queue.size(); ++q)
      for (int k = 0; k < 3; ++k) {
        const int g = topo.face_across(queue[q], k);
        if (g >= 0 && !seen[size_t(g)] && labels[size_t(g)] == label) {
          seen[size_t(g)] = 1;
          queue.push_back(g);
        }
      }
  }
  return patches;
}

inline bool all_finite(const MatrixX3d& M) { return M.allFinite(); }

}  // namespace lanteri::test
