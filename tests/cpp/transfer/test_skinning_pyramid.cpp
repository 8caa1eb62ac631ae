// transfer/skinning_pyramid.h: level 0 face shares, diffused levels, interpolation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "test_meshes.h"
#include "transfer/skinning_pyramid.h"

namespace lanteri {
namespace {

// Level weights are stored as 16-bit fractions.
constexpr double kQuantum = 1.0 / 65535.0;

using test::NamedMesh;

struct Case {
  NamedMesh mesh;
  std::vector<int> labels;
  int K;
};

std::vector<Case> corpus() {
  std::vector<Case> out;
  out.push_back({test::grid(12, 0.5), test::quadrant_labels(12), 4});
  // Left half outside (-1): its weight goes to slot K.
  std::vector<int> half = test::quadrant_labels(12);
  for (int& l : half) l = (l == 1 || l == 3) ? l / 2 : -1;
  out.push_back({test::grid(12), half, 2});
  const NamedMesh head{"builtin_head(4)", test::head(4).V, test::head(4).F};
  out.push_back({head, test::vsa_labels(head, 24), 24});
  return out;
}

std::map<int, float> weights_at(const SparseWeights& w, int v) {
  std::map<int, float> m;
  for (uint32_t i = w.offsets[size_t(v)]; i < w.offsets[size_t(v) + 1]; ++i) {
    EXPECT_FALSE(m.count(w.region[i])) << "region " << w.region[i] << " twice at vertex " << v;
    m[w.region[i]] += w.weight_of(i);
  }
  return m;
}

TEST(SkinningPyramid, LevelZeroIsEachRegionsShareOfAVertexsFaces) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const SurfaceTopology topo(c.mesh.F, int(c.mesh.V.rows()));
    const SkinningPyramid p(c.mesh.V, c.mesh.F, topo, c.labels, c.K);
    EXPECT_EQ(p.region_count(), c.K);
    for (int v = 0; v < int(c.mesh.V.rows()); ++v) {
      std::map<int, float> expected;
      const int b = topo.vertex_face_offsets[size_t(v)],
                e = topo.vertex_face_offsets[size_t(v) + 1];
      for (int i = b; i < e; ++i) {
        const int l = c.labels[size_t(topo.vertex_faces[size_t(i)])];
        expected[l < 0 ? c.K : l] += 1.0f / float(e - b);
      }
      const auto got = weights_at(p.level(0), v);
      ASSERT_EQ(got.size(), expected.size()) << "vertex " << v;
      for (const auto& [r, w] : expected) EXPECT_NEAR(got.at(r), w, kQuantum) << "vertex " << v;
    }
  }
  // By hand on the quadrant grid: the centre vertex touches 6 faces, the grid's diagonal
  // splits them 2 (region 0) / 1 (region 1) / 1 (region 2) / 2 (region 3).
  const int n = 12;
  const NamedMesh m = test::grid(n, 0.5);
  const SurfaceTopology topo(m.F, int(m.V.rows()));
  const SkinningPyramid p(m.V, m.F, topo, test::quadrant_labels(n), 4);
  const auto centre = weights_at(p.level(0), test::grid_vertex(n, n / 2, n / 2));
  ASSERT_EQ(centre.size(), 4u);
  EXPECT_NEAR(centre.at(0), 2.0f / 6, kQuantum);
  EXPECT_NEAR(centre.at(1), 1.0f / 6, kQuantum);
  EXPECT_NEAR(centre.at(2), 1.0f / 6, kQuantum);
  EXPECT_NEAR(centre.at(3), 2.0f / 6, kQuantum);
  // A mid-line vertex between regions 0 and 1 (not on the other mid-line): 3 faces each.
  const auto mid = weights_at(p.level(0), test::grid_vertex(n, n / 2, 2));
  ASSERT_EQ(mid.size(), 2u);
  EXPECT_NEAR(mid.at(0), 0.5f, kQuantum);
  EXPECT_NEAR(mid.at(1), 0.5f, kQuantum);
  // Inside a quadrant: one region, weight 1.
  const auto inside = weights_at(p.level(0), test::grid_vertex(n, 1, 1));
  ASSERT_EQ(inside.size(), 1u);
  EXPECT_EQ(inside.at(0), 1.0f);
}

TEST(SkinningPyramid, EveryLevelIsAPartitionOfUnityAndSupportGrows) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const SurfaceTopology topo(c.mesh.F, int(c.mesh.V.rows()));
    const SkinningPyramid p(c.mesh.V, c.mesh.F, topo, c.labels, c.K);
    const int nV = int(c.mesh.V.rows());
    ASSERT_EQ(p.levels(), PyramidOptions{}.levels);
    int previous_support = -1;
    for (int l = 0; l < p.levels(); ++l) {
      SCOPED_TRACE("level " + std::to_string(l));
      ASSERT_EQ(p.level(l).offsets.size(), size_t(nV) + 1);
      // A level stores nothing for a vertex it leaves as level 0 has it, and only for those.
      if (l > 0)
        for (int v = 0; v < nV; ++v)
          if (p.level(l).offsets[size_t(v)] == p.level(l).offsets[size_t(v) + 1]) {
            const auto zero = weights_at(p.level(0), v);
            ASSERT_EQ(zero.size(), 1u) << "vertex " << v;
            EXPECT_EQ(zero.begin()->second, 1.0f) << "vertex " << v;
          }
      int support = 0;
      for (int v = 0; v < nV; ++v) {
        const SparseWeights& w = p.stored_level(l, v);
        double sum = 0;
        for (uint32_t i = w.offsets[size_t(v)]; i < w.offsets[size_t(v) + 1]; ++i) {
          EXPECT_GE(w.weight_of(i), 0.0f);
          EXPECT_LE(w.weight_of(i), 1.0f + 1e-6f);
          EXPECT_LE(int(w.region[i]), c.K);
          sum += w.weight_of(i);
        }
        // Each stored weight is rounded by at most half a quantum.
        const double entries = w.offsets[size_t(v) + 1] - w.offsets[size_t(v)];
        EXPECT_NEAR(sum, 1.0, (0.5 * entries + 0.1) * kQuantum) << "vertex " << v;
        support += w.offsets[size_t(v) + 1] - w.offsets[size_t(v)] > 1;
      }
      if (previous_support >= 0) {
        if (previous_support < nV) {
          EXPECT_GT(support, previous_support) << "smoothing must spread the weights";
        } else {
          EXPECT_EQ(support, nV);
        }
      }
      previous_support = support;
    }
    EXPECT_GT(p.bytes(), 0u);
  }
}

TEST(SkinningPyramid, IterationsDoublePerLevel) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const SurfaceTopology topo(c.mesh.F, int(c.mesh.V.rows()));
    for (int max_iterations : {4096, 40}) {
      PyramidOptions o;
      o.max_iterations = max_iterations;
      const SkinningPyramid p(c.mesh.V, c.mesh.F, topo, c.labels, c.K, o);
      const auto& it = p.iterations();
      ASSERT_EQ(int(it.size()), p.levels());
      EXPECT_EQ(it[0], 0);
      EXPECT_GE(it[1], 1);
      for (size_t l = 2; l < it.size(); ++l)
        EXPECT_EQ(it[l], std::min(max_iterations, 2 * it[l - 1])) << "level " << l;
    }
  }
}

// The weights do not depend on the units: the diffusion runs in units of the mean edge, so a
// scaled mesh gives the same weights up to float rounding and the solver's tolerance.
TEST(SkinningPyramid, ScaleInvariant) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const SurfaceTopology topo(c.mesh.F, int(c.mesh.V.rows()));
    const SkinningPyramid base(c.mesh.V, c.mesh.F, topo, c.labels, c.K);
    for (double s : {1e-3, 1e3}) {
      const MatrixX3d V = c.mesh.V * s;
      const SkinningPyramid scaled(V, c.mesh.F, topo, c.labels, c.K);
      EXPECT_EQ(scaled.iterations(), base.iterations()) << "scale " << s;
      for (int l = 0; l < base.levels(); ++l)
        for (int v = 0; v < int(V.rows()); ++v) {
          const auto a = weights_at(base.stored_level(l, v), v),
                     b = weights_at(scaled.stored_level(l, v), v);
          for (int r = 0; r <= c.K; ++r) {
            const float wa = a.count(r) ? a.at(r) : 0.0f, wb = b.count(r) ? b.at(r) : 0.0f;
            ASSERT_NEAR(wa, wb, 2e-3) << "scale " << s << " level " << l << " vertex " << v;
          }
        }
    }
  }
}

// A blend is as wide in space on small triangles as on large ones. Two copies of one unit
// square, side by side: a coarse grid and a grid of three times the density, each cut in two
// at y = 1/2. Where the coarse grid's vertices coincide with the fine one's, the weights agree
// at every level whose blend spans more than a coarse cell. Jacobi sweeps spread one ring each,
// so the fine copy's blend came out three times narrower (weights 0.35-0.42 apart; now
// 0.006-0.012).
TEST(SkinningPyramid, BlendWidthIsMetricNotInRings) {
  const int n = 12;
  const NamedMesh coarse = test::grid(n, 1.0 / n), fine = test::grid(3 * n, 1.0 / (3 * n));
  MatrixX3d V(coarse.V.rows() + fine.V.rows(), 3);
  V << coarse.V, fine.V.rowwise() + Eigen::RowVector3d(2, 0, 0);
  MatrixX3i F(coarse.F.rows() + fine.F.rows(), 3);
  F << coarse.F, fine.F.array() + int(coarse.V.rows());
  std::vector<int> labels;
  for (int f = 0; f < int(F.rows()); ++f) {
    const double y = (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))).y() / 3.0;
    labels.push_back(y < 0.5 ? 0 : 1);
  }
  const SurfaceTopology topo(F, int(V.rows()));
  const SkinningPyramid p(V, F, topo, labels, 2);
  // The blend's standard deviation in mean edges is sqrt(n_l / 2); the mean edge is the fine
  // grid's (it has nine times the edges), a third of a coarse cell.
  int checked = 0;
  for (int l = 1; l < p.levels(); ++l) {
    if (std::sqrt(p.iterations()[size_t(l)] / 2.0) < 3.0 * 1.1) continue;
    SCOPED_TRACE("level " + std::to_string(l));
    double worst = 0;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const int c = test::grid_vertex(n, i, j),
                  f = int(coarse.V.rows()) + test::grid_vertex(3 * n, 3 * i, 3 * j);
        const auto wc = weights_at(p.stored_level(l, c), c),
                   wf = weights_at(p.stored_level(l, f), f);
        const double a = wc.count(1) ? wc.at(1) : 0.0, b = wf.count(1) ? wf.at(1) : 0.0;
        worst = std::max(worst, std::abs(a - b));
      }
    EXPECT_LT(worst, 0.03);
    ++checked;
  }
  EXPECT_GE(checked, 2) << "the pyramid should have wide levels on this mesh";
}

// Top kSlots of a level's weights at v less the next largest, renormalized (what interpolate must
// give at s = level; a plain cut would jump where a fifth region overtakes the fourth).
std::map<int, float> top_slots(const SparseWeights& w, int v, bool* tie) {
  std::vector<std::pair<float, int>> list;
  for (uint32_t i = w.offsets[size_t(v)]; i < w.offsets[size_t(v) + 1]; ++i)
    list.push_back({w.weight_of(i), w.region[i]});
  std::sort(list.begin(), list.end(), std::greater<>());
  const size_t S = BlendWeights::kSlots;
  *tie = list.size() > S && std::abs(list[S - 1].first - list[S].first) < 1e-7f;
  const float next = list.size() > S ? list[S].first : 0.0f;
  list.resize(std::min(list.size(), S));
  float sum = 0;
  for (const auto& [x, r] : list) sum += x - next;
  std::map<int, float> out;
  for (const auto& [x, r] : list)
    if (x > next) out[r] = (x - next) / sum;
  return out;
}

std::map<int, float> slots_at(const BlendWeights& b, int v) {
  std::map<int, float> out;
  for (int s = 0; s < BlendWeights::kSlots; ++s) {
    const size_t at = size_t(v) * BlendWeights::kSlots + size_t(s);
    if (b.weight[at] > 0) out[b.region[at]] += b.weight_of(at);
  }
  return out;
}

TEST(SkinningPyramid, InterpolateAtALevelIsThatLevelsTopSlots) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const SurfaceTopology topo(c.mesh.F, int(c.mesh.V.rows()));
    const SkinningPyramid p(c.mesh.V, c.mesh.F, topo, c.labels, c.K);
    const int nV = int(c.mesh.V.rows());
    int truncated = 0;
    for (int l = 0; l < p.levels(); ++l) {
      SCOPED_TRACE("level " + std::to_string(l));
      BlendWeights b;
      p.interpolate(std::vector<float>(size_t(nV), p.level_widths()[size_t(l)]), b);
      ASSERT_EQ(b.weight.size(), size_t(nV) * BlendWeights::kSlots);
      for (int v = 0; v < nV; ++v) {
        bool tie = false;
        const SparseWeights& w = p.stored_level(l, v);
        const auto expected = top_slots(w, v, &tie);
        truncated +=
            w.offsets[size_t(v) + 1] - w.offsets[size_t(v)] > uint32_t(BlendWeights::kSlots);
        if (tie) continue;
        const auto got = slots_at(b, v);
        ASSERT_EQ(got.size(), expected.size()) << "vertex " << v;
        // Quantized: half a step each, and the largest slot takes up the rounding.
        for (const auto& [r, w] : expected)
          EXPECT_NEAR(got.at(r), w, 2.5 * kQuantum) << "vertex " << v;
      }
    }
    RecordProperty("vertices_with_more_than_4_regions", truncated);
  }
}

TEST(SkinningPyramid, InterpolateBetweenLevelsAndOnASubset) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const SurfaceTopology topo(c.mesh.F, int(c.mesh.V.rows()));
    const SkinningPyramid p(c.mesh.V, c.mesh.F, topo, c.labels, c.K);
    const int nV = int(c.mesh.V.rows());
    // A field that varies over the mesh, including values off the range (clamped).
    std::vector<float> s(static_cast<size_t>(nV));
    for (int v = 0; v < nV; ++v)
      s[size_t(v)] = -0.5f + float(v % 17) * (p.max_smoothing() + 1.0f) / 16.0f;
    BlendWeights full;
    p.interpolate(s, full);
    // Quantized, each vertex's slots sum to exactly one.
    for (int v = 0; v < nV; ++v) {
      int sum = 0;
      for (int k = 0; k < BlendWeights::kSlots; ++k)
        sum += full.weight[size_t(v) * BlendWeights::kSlots + size_t(k)];
      EXPECT_EQ(sum, int(SparseWeights::kScale)) << "vertex " << v;
    }
    // Refreshing a subset in place gives the same slots as the full pass.
    BlendWeights part;
    p.interpolate(std::vector<float>(size_t(nV), 0.0f), part);
    std::vector<int> subset;
    for (int v = 0; v < nV; v += 3) subset.push_back(v);
    p.interpolate(s, subset, part);
    for (int v : subset)
      for (int k = 0; k < BlendWeights::kSlots; ++k) {
        const size_t at = size_t(v) * BlendWeights::kSlots + size_t(k);
        EXPECT_EQ(part.weight[at], full.weight[at]);
        if (full.weight[at] > 0) {
          EXPECT_EQ(part.region[at], full.region[at]);
        }
      }
  }
}

}  // namespace
}  // namespace lanteri
