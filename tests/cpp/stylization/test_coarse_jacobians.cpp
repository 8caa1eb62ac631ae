// stylization/coarse_jacobians.h: the analytic region and Lanteri Jacobians must equal autodiff
// of the functors in coarse_energy.h / lanteri_constraints.h (values and derivatives), also
// when Ceres asks for only some blocks' Jacobians, and pass ceres::GradientChecker themselves.
#include <gtest/gtest.h>

#include <algorithm>

#include "coarse_fixtures.h"
#include "stylization/coarse_jacobians.h"
#include "stylization/coarse_solve.h"

namespace lanteri {
namespace {

using namespace test;  // NOLINT: the fixtures are this file's vocabulary

struct Evaluation {
  std::vector<double> r;
  std::vector<Eigen::MatrixXd> J;  // residuals x 3 per block (empty where not asked for)
};

Evaluation evaluate(const ceres::CostFunction& cost, const Blocks& b,
                    const std::vector<char>& want) {
  const int m = cost.num_residuals();
  const int nb = int(cost.parameter_block_sizes().size());
  Evaluation e;
  e.r.assign(size_t(m), std::nan(""));
  std::vector<std::vector<double>> storage(static_cast<size_t>(nb));
  std::vector<double*> J(size_t(nb), nullptr);
  for (int i = 0; i < nb; ++i)
    if (want[size_t(i)]) {
      storage[size_t(i)].assign(size_t(3 * m), std::nan(""));
      J[size_t(i)] = storage[size_t(i)].data();
    }
  EXPECT_TRUE(cost.Evaluate(b.data(), e.r.data(), J.data()));
  e.J.resize(size_t(nb));
  for (int i = 0; i < nb; ++i)
    if (want[size_t(i)])
      e.J[size_t(i)] = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
          storage[size_t(i)].data(), m, 3);
  return e;
}

// Analytic vs autodiff: same residuals, same Jacobians, for all blocks and for a subset.
void expect_same(const ceres::CostFunction& analytic, const ceres::CostFunction& autodiff,
                 const Blocks& b) {
  ASSERT_EQ(analytic.num_residuals(), autodiff.num_residuals());
  ASSERT_EQ(analytic.parameter_block_sizes(), autodiff.parameter_block_sizes());
  const int nb = int(analytic.parameter_block_sizes().size());
  std::vector<char> all(size_t(nb), 1), some(size_t(nb), 0);
  for (int i = 0; i < nb; i += 2) some[size_t(i)] = 1;  // as with constant blocks
  const Evaluation ref = evaluate(autodiff, b, all);
  double scale = 0;
  for (const auto& J : ref.J) scale = std::max(scale, J.cwiseAbs().maxCoeff());
  ASSERT_GT(scale, 1e-6) << "the Jacobian is zero: nothing was compared";
  for (const auto* want : {&all, &some}) {
    const Evaluation got = evaluate(analytic, b, *want);
    for (size_t k = 0; k < ref.r.size(); ++k)
      EXPECT_NEAR(got.r[k], ref.r[k], 1e-12 * (1 + std::abs(ref.r[k]))) << "residual " << k;
    for (int i = 0; i < nb; ++i)
      if ((*want)[size_t(i)]) {
        ASSERT_TRUE(got.J[size_t(i)].allFinite()) << "block " << i << " left unwritten";
        EXPECT_LE((got.J[size_t(i)] - ref.J[size_t(i)]).cwiseAbs().maxCoeff(), 1e-9 * scale)
            << "block " << i << "\nanalytic\n"
            << got.J[size_t(i)] << "\nautodiff\n"
            << ref.J[size_t(i)];
      }
  }
  // And without Jacobians at all.
  EXPECT_EQ(residuals_of(analytic, b).size(), ref.r.size());
  expect_gradients_match(analytic, b);
}

// A region with no display triangles (its centroid falls back to the anchors' mean).
RegionShape without_triangles(RegionShape s) {
  s.triangles.clear();
  return s;
}

class CoarseJacobians : public ::testing::TestWithParam<unsigned> {};

TEST_P(CoarseJacobians, Dihedral) {
  const Blocks b(random_configuration(GetParam()));
  static const double kRestCosine = 0.3, kBeta = 4.0;
  DihedralExaggerationResidual f{region_i(), region_j(), &kWeight, kEps2, &kRestCosine, &kBeta};
  DihedralExaggerationCost analytic(f, kAnchors);
  expect_same(analytic, *dynamic_cost(new DihedralExaggerationResidual(f), kAnchors, 4), b);
}

TEST_P(CoarseJacobians, Planarity) {
  const Blocks b(random_configuration(GetParam()));
  for (const RegionShape& s : {region_i(), region_j(), without_triangles(region_j())}) {
    PlanarityResidual f{s, &kWeight, kEps2};
    PlanarityCost analytic(f, kAnchors);
    expect_same(analytic, *dynamic_cost(new PlanarityResidual(f), kAnchors, 4), b);
  }
}

TEST_P(CoarseJacobians, AreaRatio) {
  const Blocks b(random_configuration(GetParam()));
  for (const RegionShape& s : {region_i(), region_j()}) {
    AreaRatioResidual f{s, 0.8, &kWeight, kEps2};
    AreaRatioCost analytic(f, kAnchors);
    expect_same(analytic, *dynamic_cost(new AreaRatioResidual(f), kAnchors, 1), b);
  }
}

TEST_P(CoarseJacobians, Normal) {
  const Blocks b(random_configuration(GetParam()));
  for (const RegionShape& s : {region_i(), region_j(), without_triangles(region_i())}) {
    // With and without the turn stabilizer (fourth residual).
    static const double kTurnRest[3] = {0.6, 0.0, 0.8}, kTurnWeight = 3.0;
    for (const double* turn : {static_cast<const double*>(nullptr), kTurnRest}) {
      NormalResidual f{s, {0.0, 0.6, 0.8}, &kWeight, kEps2, turn, &kTurnWeight};
      NormalCost analytic(f, kAnchors);
      expect_same(analytic, *dynamic_cost(new NormalResidual(f), kAnchors, 4), b);
    }
  }
}

// The Lanteri costs away from rest (so the rotations are not the identity).
std::vector<Vec3> moved(const std::vector<Vec3>& rest, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  std::vector<Vec3> x = rest;
  for (auto& p : x) p += Vec3(u(rng), u(rng), u(rng));
  return x;
}

TEST_P(CoarseJacobians, LanteriAbsolute) {
  const auto rest = random_configuration(GetParam());
  const LandmarkRig rig(rest);
  const auto pa = rig.at(rest[2] + Vec3(0.1, -0.2, 0.05), 0.6, 0.3);
  LanteriCost analytic(LanteriKind::Absolute, pa, {}, 0.8, &kWeight, kAnchors);
  expect_same(analytic, *dynamic_cost(new LanteriAbsoluteResidual{pa, 0.8, &kWeight}, kAnchors, 3),
              Blocks(moved(rest, GetParam() + 1)));
}

TEST_P(CoarseJacobians, LanteriRelativePosition) {
  const auto rest = random_configuration(GetParam());
  const LandmarkRig rig(rest);
  const auto pa = rig.at(rest[0], 0.9, 0.1), pb = rig.at(rest[5], 0.2, 0.7);
  LanteriCost analytic(LanteriKind::RelativePosition, pa, pb, 0.8, &kWeight, kAnchors);
  expect_same(analytic,
              *dynamic_cost(new LanteriRelativePositionResidual{pa, pb, &kWeight}, kAnchors, 3),
              Blocks(moved(rest, GetParam() + 2)));
}

TEST_P(CoarseJacobians, LanteriDistance) {
  const auto rest = random_configuration(GetParam());
  const LandmarkRig rig(rest);
  const auto pa = rig.at(rest[3], 0.8, 0.2), pb = rig.at(rest[4], 0.1, 0.9);
  LanteriCost analytic(LanteriKind::RelativeDistance, pa, pb, 0.8, &kWeight, kAnchors);
  expect_same(analytic, *dynamic_cost(new LanteriDistanceResidual{pa, pb, &kWeight}, kAnchors, 1),
              Blocks(moved(rest, GetParam() + 3)));
}

// The Lanteri costs through the transfer's own map: the regions' fitted anchor motions plus the
// anchor correction at the landmark, whose anchors run past each region's own (the other region's,
// as where a region's correction is held at another region's borders).
struct FittedRig {
  std::vector<AnchorFit> fits;
  std::vector<std::vector<int>> corrected = {{0, 1, 2, 3, 4, 5}, {1, 2, 4, 5, 0, 3}};
  LandmarkRig rig;
  explicit FittedRig(const std::vector<Vec3>& rest) : rig(rest) {
    const std::vector<std::vector<double>> lengths = {{1.0, 0.7, 1.3, 0.9}, {0.8, 1.1, 1.0, 1.2}};
    for (size_t r = 0; r < 2; ++r) {
      std::vector<Vec3> at_rest, scan;
      for (int a : corrected[r]) {
        at_rest.push_back(rest[size_t(a)]);
        scan.push_back(rest[size_t(a)] + Vec3(0.01 * a, -0.02, 0.015 * (a % 3)));  // scan - rest
      }
      fits.push_back(
          anchor_fit(at_rest, scan, lengths[r], rig.rest_normal[r], rig.rest_centroid[r]));
    }
  }
  LandmarkTransform at(const Vec3& p, double wi, double wj) const {
    LandmarkTransform t = rig.at(p, wi, wj);
    t.fits = &fits;
    t.corrected = corrected;
    t.blend.kappa = {{0.3, 0.2, 0.1, 0.05, 0.15, 0.1}, {0.25, 0.1, 0.2, 0.05, 0.2, 0.1}};
    return t;
  }
};

TEST_P(CoarseJacobians, LanteriFittedWithCorrection) {
  const auto rest = random_configuration(GetParam());
  const FittedRig rig(rest);
  const Blocks b(moved(rest, GetParam() + 4));
  const auto pa = rig.at(rest[2] + Vec3(0.1, -0.2, 0.05), 0.6, 0.3);
  LanteriCost absolute(LanteriKind::Absolute, pa, {}, 0.8, &kWeight, kAnchors);
  expect_same(absolute, *dynamic_cost(new LanteriAbsoluteResidual{pa, 0.8, &kWeight}, kAnchors, 3),
              b);
  const auto p1 = rig.at(rest[3], 0.8, 0.2), p2 = rig.at(rest[4], 0.1, 0.9);
  LanteriCost distance(LanteriKind::RelativeDistance, p1, p2, 0.8, &kWeight, kAnchors);
  expect_same(distance, *dynamic_cost(new LanteriDistanceResidual{p1, p2, &kWeight}, kAnchors, 1),
              b);
}

// The fold guards: a hinge, zero (value and Jacobian) while the coarse mesh keeps its shape, and
// the functor's derivative once it folds.
TEST_P(CoarseJacobians, FoldGuards) {
  const auto x = random_configuration(GetParam());
  const Vec3 a = x[0], b = x[1], c = x[2];
  const Vec3 cross = (b - a).cross(c - a);
  const TriangleFoldResidual tri{
      {cross[0], cross[1], cross[2]}, cross.squaredNorm(), kTriangleKept, kFoldGuardWeight};
  const Vec3 e = a - b;
  const EdgeTurnResidual edge{{e[0], e[1], e[2]}, e.norm(), kEdgeTurn, kFoldGuardWeight};
  // Folded: the triangle turned over (c mirrored through a), the edge turned 90 degrees.
  const Vec3 turned = a + (b - a).cross(cross).normalized() * e.norm();
  const Blocks over({a, b, a + (a - c)}), across({a, turned});
  const TriangleFoldCost tri_analytic(tri);
  const ceres::AutoDiffCostFunction<TriangleFoldResidual, 1, 3, 3, 3> tri_autodiff(
      new TriangleFoldResidual(tri));
  EXPECT_GT(residuals_of(tri_analytic, over)[0], 0.0);
  expect_same(tri_analytic, tri_autodiff, over);
  const EdgeTurnCost edge_analytic(edge);
  const ceres::AutoDiffCostFunction<EdgeTurnResidual, 1, 3, 3> edge_autodiff(
      new EdgeTurnResidual(edge));
  EXPECT_GT(residuals_of(edge_analytic, across)[0], 0.0);
  expect_same(edge_analytic, edge_autodiff, across);
  // At rest and a little away, both are open: nothing.
  const Vec3 nudge(0.01, -0.02, 0.015);
  for (const Blocks& open : {Blocks({a, b, c}), Blocks({a + nudge, b, c - nudge})}) {
    double r = 1, J0[3] = {1, 1, 1}, J1[3] = {1, 1, 1}, J2[3] = {1, 1, 1};
    double* J[3] = {J0, J1, J2};
    ASSERT_TRUE(TriangleFoldCost(tri).Evaluate(open.data(), &r, J));
    EXPECT_EQ(r, 0.0);
    for (const double* j : {J0, J1, J2}) EXPECT_EQ(Eigen::Map<const Vec3>(j).norm(), 0.0);
    r = 1;  // the edge's cost must write them again
    std::fill(J0, J0 + 3, 1.0), std::fill(J1, J1 + 3, 1.0);
    ASSERT_TRUE(EdgeTurnCost(edge).Evaluate(open.data(), &r, J));
    EXPECT_EQ(r, 0.0);
    for (const double* j : {J0, J1}) EXPECT_EQ(Eigen::Map<const Vec3>(j).norm(), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, CoarseJacobians, ::testing::Values(1u, 2u, 3u, 42u, 2024u));

}  // namespace
}  // namespace lanteri
