// stylizer.h: the interactive loop end to end (set up once, update many times).
#include <gtest/gtest.h>

#include <cmath>

#include "stylizer.h"
#include "test_meshes.h"

namespace lanteri {
namespace {

using test::NamedMesh;

struct Case {
  NamedMesh mesh;
  std::vector<int> labels;
  std::map<std::string, Landmark> landmarks;
};

std::map<std::string, Landmark> head_landmarks(const BuiltinHead& h) {
  std::map<std::string, Landmark> out;
  for (const auto& [name, v] : h.landmarks) {
    Landmark l;
    l.name = name;
    l.vertex = v;
    out[name] = l;
  }
  return out;
}

std::vector<Case> corpus() {
  std::vector<Case> out;
  const NamedMesh head{"builtin_head(4)", test::head(4).V, test::head(4).F};
  const auto labels = test::vsa_labels(head, 24);
  out.push_back({head, labels, {}});
  out.push_back({NamedMesh{"builtin_head(4)+landmarks", head.V, head.F}, labels,
                 head_landmarks(test::head(4))});
  // Some faces left outside (-1).
  std::vector<int> partial = labels;
  for (int& l : partial) l = l == 0 ? -1 : l;
  out.push_back({NamedMesh{"builtin_head(4) region 0 outside", head.V, head.F}, partial, {}});
  return out;
}

StyleParams params(double exaggeration, double planarize, double smoothing = 1.0) {
  StyleParams p;
  p.coarse.exaggeration = exaggeration;
  p.planarize = planarize;
  p.smoothing = smoothing;
  return p;
}

double max_deviation(const MatrixX3f& out, const MatrixX3d& V) {
  return (out.cast<double>() - V).rowwise().norm().maxCoeff();
}

// RMS distance of each face's vertices to that face's region plane (outside faces skipped).
double rms_to_planes(const Abstraction& a, const MatrixX3i& F, const MatrixX3d& P) {
  double sum = 0;
  int n = 0;
  for (int f = 0; f < F.rows(); ++f) {
    const int r = a.graph.labels[size_t(f)];
    if (r < 0) continue;
    const Vec3 normal = a.plane_normal.row(r), c = a.plane_centroid.row(r);
    for (int k = 0; k < 3; ++k) {
      const double d = normal.dot(P.row(F(f, k)).transpose() - c);
      sum += d * d;
      ++n;
    }
  }
  return std::sqrt(sum / n);
}

TEST(Stylizer, ZeroExaggerationAndPlanarizationIsTheIdentity) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    Stylizer s(c.mesh.V, c.mesh.F, c.labels, c.landmarks);
    s.set_params(params(0.0, 0.0));
    const MatrixX3f& out = s.update();
    ASSERT_EQ(out.rows(), c.mesh.V.rows());
    EXPECT_TRUE(s.last_solve().skipped);
    EXPECT_LE(max_deviation(out, c.mesh.V), 1e-6 * bounding_box_diagonal(c.mesh.V));
    for (const auto& t : s.transforms()) {
      EXPECT_LE((t.A - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_LE(t.b.norm(), 1e-9 * bounding_box_diagonal(c.mesh.V));
    }
    // Any smoothing: still the identity.
    s.set_params(params(0.0, 0.0, 3.0));
    EXPECT_LE(max_deviation(s.update(), c.mesh.V), 1e-6 * bounding_box_diagonal(c.mesh.V));
  }
}

TEST(Stylizer, PlanarizeFlattensRegionsMonotonically) {
  const std::vector<Case> corpus_cases = corpus();
  for (const auto& c : corpus_cases) {
    SCOPED_TRACE(c.mesh.name);
    Stylizer s(c.mesh.V, c.mesh.F, c.labels, c.landmarks);
    std::vector<double> rms;
    for (double mu : {0.0, 0.5, 1.0}) {
      s.set_params(params(0.0, mu));
      rms.push_back(rms_to_planes(s.abstraction(), c.mesh.F, s.update().cast<double>()));
    }
    EXPECT_LT(rms[1], rms[0]);
    EXPECT_LT(rms[2], rms[1]);
    // Interior vertices land on their plane; only the blended band at the borders stays off,
    // and with landmarks the Lanteri distances they hold (the nose and chin resist most).
    const double flattened = c.landmarks.empty() ? 0.5 : 0.6;
    EXPECT_LT(rms[2], flattened * rms[0]) << rms[0] << " -> " << rms[2];
    RecordProperty(
        "rms_" + std::to_string(&c - &corpus_cases[0]),
        std::to_string(rms[0]) + " " + std::to_string(rms[1]) + " " + std::to_string(rms[2]));
    // Per-region mu overrides the global value: mu_r = 0 everywhere is the identity again.
    for (int r = 0; r < s.abstraction().graph.region_count; ++r) s.set_region(r, 0.0);
    EXPECT_LE(max_deviation(s.update(), c.mesh.V), 1e-6 * bounding_box_diagonal(c.mesh.V));
  }
}

TEST(Stylizer, TransferOnlyChangesDoNotResolve) {
  const Case c = corpus()[1];
  // Without landmarks: with them, planarization is part of the Lanteri constraints' T(p) and
  // does re-solve (LanteriConstraintsSeePlanarization below).
  Stylizer s(c.mesh.V, c.mesh.F, c.labels, {});
  s.set_params(params(1.6, 0.0));
  const MatrixX3f first = s.update();
  EXPECT_TRUE(s.last_update_solved());
  EXPECT_FALSE(s.last_solve().skipped);

  s.set_params(params(1.6, 0.5));
  const MatrixX3f planarized = s.update();
  EXPECT_FALSE(s.last_update_solved()) << "planarize is applied after the solve";
  EXPECT_GT(max_deviation(planarized, first.cast<double>()), 0.0);

  s.set_params(params(1.6, 0.5, 3.0));
  const MatrixX3f smoothed = s.update();
  EXPECT_FALSE(s.last_update_solved()) << "smoothing only changes the skinning weights";
  EXPECT_GT(max_deviation(smoothed, planarized.cast<double>()), 0.0);
  EXPECT_EQ(s.last_smoothing_domains(), s.abstraction().graph.region_count + 1);

  // One border's smoothing: only the two regions beside it are re-evaluated.
  const auto& pair = s.abstraction().graph.adjacency.front();
  s.set_border(pair.i, pair.j, std::nan(""), 3.0);
  s.update();
  EXPECT_FALSE(s.last_update_solved());
  EXPECT_EQ(s.last_smoothing_domains(), 2);

  // Nothing changed: no work.
  const MatrixX3f again = s.update();
  EXPECT_FALSE(s.last_update_solved());
  EXPECT_EQ(s.last_smoothing_domains(), 0);

  // Exaggeration does re-solve, and so does a border's exaggeration scale.
  s.set_params(params(2.0, 0.5, 3.0));
  s.update();
  EXPECT_TRUE(s.last_update_solved());
  s.set_border(pair.i, pair.j, 2.0, std::nan(""));
  s.update();
  EXPECT_TRUE(s.last_update_solved());
}

TEST(Stylizer, OutputIsFiniteAndMovesWithExaggeration) {
  for (const auto& c : corpus()) {
    SCOPED_TRACE(c.mesh.name);
    Stylizer s(c.mesh.V, c.mesh.F, c.labels, c.landmarks);
    const double diag = bounding_box_diagonal(c.mesh.V);
    // What the exaggeration adds to the planarization alone: the max displacement from the
    // input need not grow (a plane's rotation can take back part of its planarization).
    s.set_params(params(0.0, 0.3, 2.0));
    const MatrixX3d planarized = s.update().cast<double>();
    double previous = 0;
    for (double lambda : {0.5, 1.6, 2.3}) {
      s.set_params(params(lambda, 0.3, 2.0));
      const MatrixX3f& out = s.update();
      ASSERT_TRUE(out.allFinite()) << "exaggeration " << lambda;
      for (const auto& [name, value] : s.last_solve().terms)
        EXPECT_TRUE(std::isfinite(value)) << name;
      // Stays a stylization of the input: nothing flies off.
      const double dev = max_deviation(out, c.mesh.V);
      EXPECT_LT(dev, 0.2 * diag) << "exaggeration " << lambda;
      RecordProperty("max_displacement_over_diag_" + std::to_string(lambda).substr(0, 3),
                     std::to_string(dev / diag));
      const double added = max_deviation(out, planarized);
      EXPECT_GT(added, previous * 1.2) << "exaggeration " << lambda;
      previous = added;
    }
    if (!c.landmarks.empty()) {
      EXPECT_FALSE(s.measures().empty());
      const auto changes = s.measure_changes(s.update().cast<double>());
      ASSERT_EQ(changes.size(), s.measures().size());
      for (double x : changes) EXPECT_TRUE(std::isfinite(x));
    }
  }
}

TEST(Stylizer, ExaggerationIsCalibratedAcrossChordTolerances) {
  // The builtin head's 24 VSA regions anchored at chord tolerance 0.05 (about 4x the anchors of
  // the default 0.2): uncalibrated, lambda_d = 1 opens its coarse planes ~30 % more; the Stylizer
  // scales the dihedral weights so that it opens them as much as at the default.
  const Case c = corpus()[0];
  AbstractionOptions fine;
  fine.chord_tolerance = 0.05;
  Stylizer reference(c.mesh.V, c.mesh.F, c.labels);
  Stylizer calibrated(c.mesh.V, c.mesh.F, c.labels, {}, fine);
  EXPECT_EQ(reference.solver().exaggeration_scale(), 1.0);
  ASSERT_GT(calibrated.abstraction().anchor_vertex.size(),
            3 * reference.abstraction().anchor_vertex.size());
  const Abstraction fine_abstraction = calibrated.abstraction();
  const double uncalibrated = CoarseSolver(fine_abstraction, {}).unit_opening();
  double opened[2];
  Stylizer* stylizers[2] = {&reference, &calibrated};
  for (int k = 0; k < 2; ++k) {
    stylizers[k]->set_params(params(1.0, 0.0));
    stylizers[k]->update();
    opened[k] = stylizers[k]->solver().mean_opening();
  }
  EXPECT_GT(uncalibrated, 1.2 * opened[0]);
  // Measuring leaves a solver as it was: a solve after it ends where one before it did.
  CoarseSolver solver(fine_abstraction, {});
  solver.solve(true);
  const std::vector<double> before = solver.state();
  EXPECT_NEAR(solver.unit_opening(), uncalibrated, 1e-9);
  EXPECT_EQ(solver.exaggeration_scale(), 1.0);
  solver.solve(true);
  for (size_t k = 0; k < before.size(); ++k)
    ASSERT_NEAR(solver.state()[k], before[k], 1e-6 * bounding_box_diagonal(c.mesh.V)) << k;
  EXPECT_LT(calibrated.solver().exaggeration_scale(), 0.85);
  EXPECT_NEAR(opened[1], opened[0], 0.15 * opened[0]) << "uncalibrated: " << uncalibrated;
}

TEST(Stylizer, ScaleInvariant) {
  const Case c = corpus()[0];
  const StyleParams p = params(1.6, 0.5, 2.0);
  const MatrixX3d base = stylize(c.mesh.V, c.mesh.F, c.labels, p);
  ASSERT_TRUE(base.allFinite());
  const double diag = bounding_box_diagonal(c.mesh.V);
  const double moved = (base - c.mesh.V).rowwise().norm().maxCoeff();
  ASSERT_GT(moved, 1e-4 * diag)
      << "the stylization must do something for this test to mean anything";
  for (double s : {1e-3, 1e3}) {
    const MatrixX3d out = stylize(c.mesh.V * s, c.mesh.F, c.labels, p) / s;
    const double error = (out - base).rowwise().norm().maxCoeff();
    EXPECT_LE(error, 1e-5 * diag) << "scale " << s << " (displacement " << moved << ")";
    RecordProperty(s < 1 ? "relative_error_1e-3" : "relative_error_1e3",
                   std::to_string(error / diag));
  }
}

TEST(Stylizer, BadInputThrowsInputError) {
  const Case c = corpus()[0];
  EXPECT_THROW(Stylizer(c.mesh.V, c.mesh.F, std::vector<int>(3, 0)), InputError);
  const NamedMesh nm = test::three_on_edge();
  try {
    Stylizer s(nm.V, nm.F, std::vector<int>(3, 0));
    ADD_FAILURE() << "a non-manifold region was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not manifold"), std::string::npos) << e.what();
  }
  Stylizer s(c.mesh.V, c.mesh.F, c.labels);
  EXPECT_THROW(s.set_region(-1, 0.5), InputError);
  EXPECT_THROW(s.set_region(s.abstraction().graph.region_count, 0.5), InputError);
  // Two regions that share no border.
  const auto& adj = s.abstraction().graph.adjacency;
  int a = -1, b = -1;
  for (int i = 0; i < s.abstraction().graph.region_count && a < 0; ++i)
    for (int j = i + 1; j < s.abstraction().graph.region_count; ++j) {
      bool shared = false;
      for (const auto& p : adj) shared |= (p.i == i && p.j == j);
      if (!shared) {
        a = i, b = j;
        break;
      }
    }
  ASSERT_GE(a, 0);
  EXPECT_THROW(s.set_border(a, b, 2.0, std::nan("")), InputError);
  EXPECT_THROW(s.set_border(a, b, std::nan(""), 2.0), InputError);
}

TEST(Stylizer, LanteriConstraintsSeePlanarization) {
  const Case c = corpus()[1];
  ASSERT_FALSE(c.landmarks.empty());
  Stylizer s(c.mesh.V, c.mesh.F, c.labels, c.landmarks);
  s.set_params(params(1.6, 0.0));
  s.update();
  s.set_params(params(1.6, 0.5));
  s.update();
  EXPECT_TRUE(s.last_update_solved()) << "T(p) includes T^p(mu), so mu re-solves";
  s.set_params(params(1.6, 0.5, 2.0));
  s.update();
  EXPECT_FALSE(s.last_update_solved()) << "smoothing never re-solves";
}

// The set-up reports every stage in order, several times within the long ones, ends at 1, and a
// "stop" answer at any call ends it with Cancelled; an error the callback throws from inside a
// parallel stage comes out as itself (OpenMP regions must not be left by an exception).
TEST(Stylizer, SetupReportsProgressAndCancels) {
  const auto& h = test::head(4);
  const NamedMesh head{"builtin_head(4)", h.V, h.F};
  const auto labels = test::vsa_labels(head, 24);
  std::vector<std::pair<double, std::string>> seen;
  const Progress record = [&](double f, const std::string& stage) {
    seen.emplace_back(f, stage);
    return true;
  };
  Stylizer s(h.V, h.F, labels, head_landmarks(h), {}, {}, record);
  // Within the parallel stages only the calling thread reports, about once per region it does.
  ASSERT_GE(seen.size(), size_t(24));
  EXPECT_EQ(seen.front().first, 0.0);
  EXPECT_EQ(seen.back().first, 1.0);
  std::vector<std::string> stages;
  for (size_t i = 0; i < seen.size(); ++i) {
    if (i) EXPECT_LE(seen[i - 1].first, seen[i].first) << seen[i].second;
    if (stages.empty() || stages.back() != seen[i].second) stages.push_back(seen[i].second);
  }
  EXPECT_EQ(stages.size(), 6u);  // each stage once, in order

  // Stop at each stage's first call, and once inside the weights' parallel loop (past the
  // stage's own first report). How many calls the parallel stages make varies from run to run.
  std::vector<std::pair<std::string, double>> stops;
  for (const std::string& stage : stages) stops.emplace_back(stage, -1.0);
  for (const auto& [f, stage] : seen)
    if (stage == "diffusing the skinning weights") {
      stops.emplace_back(stage, f);
      break;
    }
  for (const auto& [stage, after] : stops) {
    for (bool fail : {false, true}) {
      const Progress stop = [&, stage = stage, after = after](double f,
                                                              const std::string& now) -> bool {
        if (now != stage || f <= after) return true;
        if (fail) throw std::logic_error("from the callback");
        return false;
      };
      if (fail)
        EXPECT_THROW(Stylizer(h.V, h.F, labels, {}, {}, {}, stop), std::logic_error) << stage;
      else
        EXPECT_THROW(Stylizer(h.V, h.F, labels, {}, {}, {}, stop), Cancelled) << stage;
    }
  }
}

}  // namespace
}  // namespace lanteri
