// transfer/smoothing_field.h: the harmonic smoothing field between border values.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "test_meshes.h"
#include "transfer/smoothing_field.h"

namespace lanteri {
namespace {

using test::NamedMesh;

struct Case {
  NamedMesh mesh;
  std::vector<int> labels;
};

std::vector<Case> corpus() {
  std::vector<Case> out;
  out.push_back({test::grid(12, 0.5), test::quadrant_labels(12)});
  std::vector<int> half = test::quadrant_labels(12);
  for (int& l : half) l = (l == 1 || l == 3) ? l / 2 : -1;  // left half outside
  out.push_back({test::grid(12), half});
  const NamedMesh head{"builtin_head(4)", test::head(4).V, test::head(4).F};
  out.push_back({head, test::vsa_labels(head, 24)});
  return out;
}

struct FieldSetup {
  SurfaceTopology topo;
  RegionGraph graph;
  SmoothingField field;
  explicit FieldSetup(const Case& c)
      : topo(c.mesh.F, int(c.mesh.V.rows())),
        graph(build_region_graph(c.mesh.V, c.mesh.F, topo, c.labels)),
        field(c.mesh.V, c.mesh.F, topo, graph) {}
};

// Domains (regions; K = outside) whose faces touch each vertex.
std::vector<std::set<int>> vertex_domains(const Case& c, const RegionGraph& g) {
  std::vector<std::set<int>> out(size_t(c.mesh.V.rows()));
  for (int f = 0; f < c.mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int l = g.labels[size_t(f)];
      out[size_t(c.mesh.F(f, k))].insert(l < 0 ? g.region_count : l);
    }
  return out;
}

TEST(SmoothingField, BordersAreRegionPairsAndRegionOutside) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const FieldSetup s(c);
    const auto& borders = s.field.borders();
    ASSERT_FALSE(borders.empty());
    std::set<std::pair<int, int>> expected;
    for (const auto& p : s.graph.borders)
      if (p.other != kOpenBoundary) expected.insert({p.region, p.other});
    std::set<std::pair<int, int>> got;
    for (size_t b = 0; b < borders.size(); ++b) {
      got.insert({borders[b].region, borders[b].other});
      EXPECT_EQ(s.field.border_index(borders[b].region, borders[b].other), int(b));
      EXPECT_EQ(s.field.border_index(borders[b].other, borders[b].region), int(b));
    }
    EXPECT_EQ(got, expected);
    EXPECT_EQ(s.field.border_index(-7, 12345), -1);
  }
}

TEST(SmoothingField, ConstantBordersGiveAConstantField) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const FieldSetup s(c);
    for (double value : {0.0, 1.0, 3.7, 6.0}) {
      std::vector<float> field(size_t(c.mesh.V.rows()), -100.0f);
      s.field.set_all(std::vector<double>(s.field.borders().size(), value), field);
      for (size_t v = 0; v < field.size(); ++v)
        ASSERT_NEAR(field[v], value, 1e-5) << "vertex " << v << " value " << value;
    }
  }
}

TEST(SmoothingField, FieldStaysWithinTheBorderValues) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const FieldSetup s(c);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(0.0, 6.0);
    for (int trial = 0; trial < 3; ++trial) {
      std::vector<double> values(s.field.borders().size());
      for (auto& x : values) x = u(rng);
      const double lo = *std::min_element(values.begin(), values.end());
      const double hi = *std::max_element(values.begin(), values.end());
      std::vector<float> field(size_t(c.mesh.V.rows()), -100.0f);
      s.field.set_all(values, field);
      for (size_t v = 0; v < field.size(); ++v) {
        EXPECT_GE(field[v], lo - 1e-5) << "vertex " << v;
        EXPECT_LE(field[v], hi + 1e-5) << "vertex " << v;
      }
    }
  }
}

TEST(SmoothingField, ChangingOneBorderReevaluatesOnlyItsTwoDomains) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    const FieldSetup s(c);
    const auto domains_of_vertex = vertex_domains(c, s.graph);
    const int K = s.graph.region_count;
    const size_t B = s.field.borders().size();
    std::vector<double> values(B, 1.0);
    std::vector<float> field(size_t(c.mesh.V.rows()), 0.0f);
    s.field.set_all(values, field);
    for (size_t b = 0; b < B; b += std::max<size_t>(1, B / 12)) {
      SCOPED_TRACE("border " + std::to_string(b));
      const auto& border = s.field.borders()[b];
      const std::set<int> domains{border.region, border.other == kOutside ? K : border.other};
      const std::vector<float> before = field;
      values[b] = 4.5;
      int touched = -1;
      const std::vector<int> rewritten = s.field.update_border(int(b), values, field, &touched);
      EXPECT_EQ(touched, int(domains.size()));
      const std::set<int> listed(rewritten.begin(), rewritten.end());
      int changed = 0;
      for (size_t v = 0; v < field.size(); ++v) {
        if (field[v] == before[v]) continue;
        ++changed;
        EXPECT_TRUE(listed.count(int(v))) << "vertex " << v << " changed but was not reported";
      }
      EXPECT_GT(changed, 0);
      for (int v : rewritten) {
        bool in_domain = false;
        for (int d : domains_of_vertex[size_t(v)]) in_domain |= domains.count(d) > 0;
        EXPECT_TRUE(in_domain) << "vertex " << v << " is in neither domain of the border";
      }
      // The incremental update equals a full recomputation.
      std::vector<float> full(field.size(), 0.0f);
      s.field.set_all(values, full);
      for (size_t v = 0; v < field.size(); ++v) ASSERT_NEAR(field[v], full[v], 1e-5) << v;
      values[b] = 1.0;
      s.field.update_border(int(b), values, field, nullptr);
    }
    EXPECT_GT(s.field.bytes(), 0u);
  }
}

}  // namespace
}  // namespace lanteri
