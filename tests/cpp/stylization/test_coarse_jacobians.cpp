// stylization/coarse_jacobians.h: the analytic region and Lanteri Jacobians must equal autodiff
// of the functors in coarse_energy.h / lanteri_constraints.h (values and derivatives), also
// when Ceres asks for only some blocks' Jacobians, and pass ceres::GradientChecker themselves.
#include <gtest/gtest.h>

#include "coarse_fixtures.h"
#include "stylization/coarse_jacobians.h"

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

INSTANTIATE_TEST_SUITE_P(Seeds, CoarseJacobians, ::testing::Values(1u, 2u, 3u, 42u, 2024u));

}  // namespace
}  // namespace lanteri
