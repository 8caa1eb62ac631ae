// stylization/coarse_solve.h: the Levenberg-Marquardt solve over the anchors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "abstraction/abstraction.h"
#include "stylization/coarse_solve.h"
#include "test_meshes.h"

namespace lanteri {
namespace {

using test::NamedMesh;

// builtin_head(5) (~10k vertices) with 24 VSA regions, set up once per process.
struct HeadSetup {
  NamedMesh mesh{"builtin_head(5)", test::head(5).V, test::head(5).F};
  std::unique_ptr<Abstraction> abstraction;
  HeadSetup() {
    const SurfaceTopology topo(mesh.F, int(mesh.V.rows()));
    abstraction = std::make_unique<Abstraction>(
        build_abstraction(mesh.V, mesh.F, topo, test::vsa_labels(mesh, 24)));
  }
};
const HeadSetup& head_setup() {
  static HeadSetup setup;
  return setup;
}

double mean_adjacent_angle(const Abstraction& a, const std::vector<Vec3>& normals) {
  double sum = 0;
  for (const auto& p : a.graph.adjacency)
    sum += std::acos(std::clamp(normals[size_t(p.i)].dot(normals[size_t(p.j)]), -1.0, 1.0));
  return sum / double(a.graph.adjacency.size());
}

void expect_fixed_anchors_unmoved(const Abstraction& a, const CoarseSolver& s) {
  const MatrixX3d in = s.input_anchors(), now = s.current_anchors(), rest = s.rest_anchors();
  int fixed = 0;
  for (int i = 0; i < s.anchor_count(); ++i)
    if (a.anchor_fixed[size_t(i)]) {
      ++fixed;
      EXPECT_EQ(now.row(i), in.row(i)) << "fixed anchor " << i << " moved";
      EXPECT_EQ(rest.row(i), in.row(i)) << "fixed anchor " << i << " moved at rest";
    }
  EXPECT_GT(fixed, 0) << "the head is open at the neck: some anchors must be fixed";
  EXPECT_EQ(s.solved_anchor_count(), s.anchor_count() - fixed);
}

void expect_finite_terms(const SolveReport& r) {
  for (const char* term : {"dihedral", "planarity", "area", "edge", "vertex", "normal"})
    EXPECT_TRUE(r.terms.count(term)) << "no term " << term;
  for (const auto& [name, value] : r.terms) EXPECT_TRUE(std::isfinite(value)) << name;
  EXPECT_TRUE(std::isfinite(r.total));
  EXPECT_TRUE(std::isfinite(r.seconds));
}

TEST(CoarseSolve, InputAnchorsAndRestPlanes) {
  const Abstraction& a = *head_setup().abstraction;
  CoarseSolver s(a, {});
  EXPECT_EQ(s.anchor_count(), int(a.anchor_vertex.size()));
  EXPECT_TRUE(s.input_anchors() == a.anchor_position);
  EXPECT_GT(s.mean_edge_length(), 0.0);
  for (int r = 0; r < a.graph.region_count; ++r) {
    EXPECT_NEAR(s.rest_normals()[size_t(r)].norm(), 1.0, 1e-9);
    // The coarse plane of a region points the way its full-resolution plane does.
    EXPECT_GT(s.rest_normals()[size_t(r)].dot(a.plane_normal.row(r)), 0.5) << "region " << r;
  }
}

TEST(CoarseSolve, ZeroExaggerationSkipsTheSolveAndReturnsRest) {
  const Abstraction& a = *head_setup().abstraction;
  CoarseSolver s(a, {});
  CoarseWeights w;
  w.exaggeration = 0.0;
  s.set_weights(w);
  const SolveReport r = s.solve();
  EXPECT_TRUE(r.skipped);
  EXPECT_TRUE(s.current_anchors() == s.rest_anchors());
  expect_finite_terms(r);
  expect_fixed_anchors_unmoved(a, s);
  // The current planes are the rest planes.
  const auto n = s.current_normals();
  for (size_t i = 0; i < n.size(); ++i) EXPECT_LE((n[i] - s.rest_normals()[i]).norm(), 1e-12);
  // Zeroing every border's scale also gives the rest state.
  w.exaggeration = 1.0;
  s.set_weights(w);
  for (int p = 0; p < int(a.graph.adjacency.size()); ++p) s.set_border_scale(p, 0.0);
  EXPECT_TRUE(s.solve().skipped);
  EXPECT_TRUE(s.current_anchors() == s.rest_anchors());
}

TEST(CoarseSolve, ExaggerationSharpensDihedralAnglesMonotonically) {
  const Abstraction& a = *head_setup().abstraction;
  CoarseSolver s(a, {});
  CoarseWeights w;
  w.exaggeration = 0.0;
  s.set_weights(w);
  s.solve();
  double previous = mean_adjacent_angle(a, s.current_normals());
  const double rest = previous;
  double previous_dihedral = 0;
  for (double lambda : {0.5, 1.0, 1.6, 2.3}) {
    SCOPED_TRACE("exaggeration " + std::to_string(lambda));
    w.exaggeration = lambda;
    s.set_weights(w);
    const SolveReport r = s.solve();
    EXPECT_FALSE(r.skipped);
    EXPECT_GT(r.iterations, 0);
    expect_finite_terms(r);
    expect_fixed_anchors_unmoved(a, s);
    EXPECT_TRUE(s.current_anchors().allFinite());
    const double angle = mean_adjacent_angle(a, s.current_normals());
    EXPECT_GT(angle, previous) << "mean dihedral angle must grow with exaggeration";
    previous = angle;
    // The dihedral term (sum w s n_i . n_j times the calibrated gain) per unit of gain falls as
    // the angles open.
    const double per_lambda = r.terms.at("dihedral") / dihedral_gain(lambda);
    if (lambda > 0.5) {
      EXPECT_LT(per_lambda, previous_dihedral);
    }
    previous_dihedral = per_lambda;
  }
  EXPECT_GT(previous, rest);
}

// A softer vertex term (Stiffness) must let the same exaggeration open the angles more.
TEST(CoarseSolve, SofterVertexTermLetsExaggerationShow) {
  const Abstraction& a = *head_setup().abstraction;
  auto sharpening = [&](double vertex_weight) {
    CoarseSolver s(a, {});
    CoarseWeights w;
    w.vertex = vertex_weight;
    w.exaggeration = 0.0;
    s.set_weights(w);
    s.solve();
    const double rest = mean_adjacent_angle(a, s.current_normals());
    w.exaggeration = 2.3;
    s.set_weights(w);
    expect_finite_terms(s.solve());
    expect_fixed_anchors_unmoved(a, s);
    return mean_adjacent_angle(a, s.current_normals()) - rest;
  };
  // The dihedral stabilizer bounds how far any pair can open, so a tenth of the stiffness no
  // longer gives ten times the opening; it must still give clearly more.
  const double stiff = sharpening(60.0), soft = sharpening(6.0);
  EXPECT_GT(stiff, 0.0);
  EXPECT_GT(soft, 1.5 * stiff);
  EXPECT_GT(soft, 0.05) << "radians of mean dihedral angle";
}

// The turn stabilizer, pushed to the slider's end with a tenth of the stiffness: no region turns
// as far as the runaway minimum did (40-56 degrees; 74 on this head without it).
TEST(CoarseSolve, TurnStabilizerBoundsRegionTurns) {
  const Abstraction& a = *head_setup().abstraction;
  CoarseSolver s(a, {});
  CoarseWeights w;
  w.vertex = 6.0;
  w.exaggeration = 2.9;
  s.set_weights(w);
  const SolveReport r = s.solve();
  EXPECT_GT(r.terms.at("stabilizer"), 0.0);
  const auto& rest = s.rest_normals();
  const auto now = s.current_normals();
  double worst_turn = 0;
  for (size_t k = 0; k < rest.size(); ++k)
    worst_turn = std::max(worst_turn, std::acos(std::clamp(rest[k].dot(now[k]), -1.0, 1.0)));
  EXPECT_LT(worst_turn * 180.0 / M_PI, 40.0);
}

TEST(CoarseSolve, BadBorderAndRegionIndicesThrow) {
  const Abstraction& a = *head_setup().abstraction;
  CoarseSolver s(a, {});
  EXPECT_THROW(s.set_border_scale(-1, 1.0), InputError);
  EXPECT_THROW(s.set_border_scale(int(a.graph.adjacency.size()), 1.0), InputError);
  EXPECT_THROW(s.set_region_planarity(a.graph.region_count, 1.0), InputError);
  EXPECT_NO_THROW(s.set_region_planarity(0, 2.0));
}

}  // namespace
}  // namespace lanteri
