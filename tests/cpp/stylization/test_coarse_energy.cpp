// stylization/coarse_energy.h, lanteri_constraints.h and region_transform.h: every residual
// functor's autodiff Jacobian against finite differences (ceres::GradientChecker), the terms'
// values where the paper fixes them, and the rotation / region transform they are built on.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "coarse_fixtures.h"
#include "stylization/coarse_energy.h"
#include "stylization/lanteri_constraints.h"
#include "stylization/region_transform.h"

namespace lanteri {
namespace {

using namespace test;  // NOLINT: the fixtures are this file's vocabulary

class CoarseEnergy : public ::testing::TestWithParam<unsigned> {};

const double kRestCosine = 0.4;
const double kBeta = 2.0;

TEST_P(CoarseEnergy, DihedralExaggerationGradient) {
  const Blocks b(random_configuration(GetParam()));
  auto cost = dynamic_cost(new DihedralExaggerationResidual{region_i(), region_j(), &kWeight, kEps2,
                                                            &kRestCosine, &kBeta},
                           kAnchors, 4);
  expect_gradients_match(*cost, b);
}

TEST_P(CoarseEnergy, PlanarityGradient) {
  const Blocks b(random_configuration(GetParam()));
  auto cost = dynamic_cost(new PlanarityResidual{region_j(), &kWeight, kEps2}, kAnchors, 4);
  expect_gradients_match(*cost, b);
}

TEST_P(CoarseEnergy, AreaRatioGradient) {
  const Blocks b(random_configuration(GetParam()));
  auto cost = dynamic_cost(new AreaRatioResidual{region_i(), 0.8, &kWeight, kEps2}, kAnchors, 1);
  expect_gradients_match(*cost, b);
}

TEST_P(CoarseEnergy, NormalGradient) {
  const Blocks b(random_configuration(GetParam()));
  static const double kTurnRest[3] = {0.6, 0.0, 0.8}, kTurnWeight = 3.0;
  for (const double* turn : {static_cast<const double*>(nullptr), kTurnRest}) {
    auto cost = dynamic_cost(
        new NormalResidual{region_j(), {0.0, 0.6, 0.8}, &kWeight, kEps2, turn, &kTurnWeight},
        kAnchors, 4);
    expect_gradients_match(*cost, b);
  }
}

TEST_P(CoarseEnergy, EdgeLengthGradient) {
  const Blocks b(random_configuration(GetParam()));
  ceres::AutoDiffCostFunction<EdgeLengthResidual, 1, 3, 3> cost(
      new EdgeLengthResidual{0.9, &kWeight});
  const Blocks pair({b.x[1], b.x[4]});
  expect_gradients_match(cost, pair);
}

TEST_P(CoarseEnergy, VertexGradient) {
  const Blocks b(random_configuration(GetParam()));
  ceres::AutoDiffCostFunction<VertexResidual, 3, 3> cost(
      new VertexResidual{{0.1, 0.2, 0.3}, 0.7, &kWeight});
  const Blocks one({b.x[2]});
  expect_gradients_match(cost, one);
}

TEST_P(CoarseEnergy, LanteriAbsoluteGradient) {
  const auto rest = random_configuration(GetParam());
  const LandmarkRig rig(rest);
  auto moved = rest;
  std::mt19937 rng(GetParam() + 100);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (auto& p : moved) p += Vec3(u(rng), u(rng), u(rng));
  auto cost = dynamic_cost(
      new LanteriAbsoluteResidual{rig.at(rest[2] + Vec3(0.1, -0.2, 0.05), 0.6, 0.3), 0.8, &kWeight},
      kAnchors, 3);
  expect_gradients_match(*cost, Blocks(moved));
}

TEST_P(CoarseEnergy, LanteriRelativePositionGradient) {
  const auto rest = random_configuration(GetParam());
  const LandmarkRig rig(rest);
  auto moved = rest;
  std::mt19937 rng(GetParam() + 200);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (auto& p : moved) p += Vec3(u(rng), u(rng), u(rng));
  auto cost = dynamic_cost(new LanteriRelativePositionResidual{rig.at(rest[0], 0.9, 0.1),
                                                               rig.at(rest[5], 0.2, 0.7), &kWeight},
                           kAnchors, 3);
  expect_gradients_match(*cost, Blocks(moved));
}

TEST_P(CoarseEnergy, LanteriDistanceGradient) {
  const auto rest = random_configuration(GetParam());
  const LandmarkRig rig(rest);
  auto moved = rest;
  std::mt19937 rng(GetParam() + 300);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (auto& p : moved) p += Vec3(u(rng), u(rng), u(rng));
  auto cost = dynamic_cost(
      new LanteriDistanceResidual{rig.at(rest[3], 0.8, 0.2), rig.at(rest[4], 0.1, 0.9), &kWeight},
      kAnchors, 1);
  expect_gradients_match(*cost, Blocks(moved));
}

INSTANTIATE_TEST_SUITE_P(Seeds, CoarseEnergy, ::testing::Values(1u, 2u, 3u, 42u, 2024u));

// ---------------------------------------------------------------------------------------------
// Values: 1/2 |r|^2 equals the paper's term.

// The stabilizer adds w beta (n_i . n_j - c0)^2 and nothing at the rest cosine.
TEST(CoarseEnergyValues, DihedralStabilizerIsQuadraticInTheCosineChange) {
  const double beta = 3.0;
  for (double fold : {0.3, 1.2, 2.5}) {
    const double c0 = std::cos(1.0);
    DihedralExaggerationResidual f{region_i(), region_j(), &kWeight, kEps2, &c0, &beta};
    auto cost = dynamic_cost(new DihedralExaggerationResidual(f), kAnchors, 4);
    const auto r = residuals_of(*cost, Blocks(folded(fold)));
    EXPECT_NEAR(0.5 * r[3] * r[3], kWeight * beta * std::pow(std::cos(fold) - c0, 2), 1e-9)
        << "fold " << fold;
  }
}

TEST(CoarseEnergyValues, DihedralIsWeightTimesOnePlusCosine) {
  for (double fold : {0.0, 0.3, M_PI / 2, 2.0, 3.0}) {
    for (double scale : {1e-3, 1.0, 1e3}) {
      std::vector<Vec3> x = folded(fold);
      for (auto& p : x) p *= scale;
      auto cost =
          dynamic_cost(new DihedralExaggerationResidual{region_i(), region_j(), &kWeight,
                                                        kEps2 * scale * scale * scale * scale},
                       kAnchors, 4);
      // n_i . n_j = cos(fold): |n_i + n_j|^2 = 2 + 2 cos(fold).
      EXPECT_NEAR(squared_norm(residuals_of(*cost, Blocks(x))), kWeight * (2 + 2 * std::cos(fold)),
                  1e-9)
          << "fold " << fold << " scale " << scale;
    }
  }
}

TEST(CoarseEnergyValues, PlanarityVanishesOnAPlaneOnly) {
  for (unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    // A planar quad in a random plane.
    const Vec3 n = Vec3(u(rng), u(rng), u(rng)).normalized();
    const Vec3 e1 = n.unitOrthogonal(), e2 = n.cross(e1), o(u(rng), u(rng), u(rng));
    std::vector<Vec3> x = {o, o + e1, o + e1 + e2, o + e2, o, o};
    auto cost = dynamic_cost(new PlanarityResidual{region_i(), &kWeight, kEps2}, kAnchors, 4);
    EXPECT_LE(squared_norm(residuals_of(*cost, Blocks(x))), 1e-24);
    x[2] += 0.1 * n;  // one corner off the plane
    EXPECT_GT(squared_norm(residuals_of(*cost, Blocks(x))), 1e-4);
  }
}

TEST(CoarseEnergyValues, AreaEdgeVertexAndNormalAtAndAwayFromRest) {
  const Blocks rest(folded(0.7));
  auto area = dynamic_cost(new AreaRatioResidual{region_i(), 1.0, &kWeight, kEps2}, kAnchors, 1);
  EXPECT_NEAR(residuals_of(*area, rest)[0], 0.0, 1e-9);
  std::vector<Vec3> doubled = rest.x;
  for (auto& p : doubled) p *= 2;  // area 4: r = sqrt(2 w) (1 - 4)
  EXPECT_NEAR(residuals_of(*area, Blocks(doubled))[0], std::sqrt(2 * kWeight) * -3.0, 1e-9);

  ceres::AutoDiffCostFunction<EdgeLengthResidual, 1, 3, 3> edge(
      new EdgeLengthResidual{2.0, &kWeight});
  const Blocks ab({Vec3(0, 0, 0), Vec3(0, 3, 4)});  // |e| = 5
  EXPECT_NEAR(residuals_of(edge, ab)[0], std::sqrt(2 * kWeight) * (1 - 2.5), 1e-9);

  ceres::AutoDiffCostFunction<VertexResidual, 3, 3> vertex(
      new VertexResidual{{1, 2, 3}, 0.5, &kWeight});
  const auto rv = residuals_of(vertex, Blocks({Vec3(1, 2, 4)}));
  EXPECT_NEAR(rv[0], 0.0, 1e-12);
  EXPECT_NEAR(rv[2], std::sqrt(kWeight) / 0.5, 1e-12);

  auto normal =
      dynamic_cost(new NormalResidual{region_i(), {0, 0, 1}, &kWeight, kEps2}, kAnchors, 4);
  EXPECT_LE(squared_norm(residuals_of(*normal, rest)), 1e-18);
  auto tilted =
      dynamic_cost(new NormalResidual{region_j(), {0, 0, 1}, &kWeight, kEps2}, kAnchors, 4);
  // n_j is z rotated by 0.7: |n - z|^2 = 2 - 2 cos 0.7.
  EXPECT_NEAR(squared_norm(residuals_of(*tilted, rest)), kWeight * (2 - 2 * std::cos(0.7)), 1e-9);

  // The turn stabilizer, t / 2 (1 - n . m)^2: nothing at its rest normal.
  const double z[3] = {0, 0, 1}, t = 5.0;
  auto held =
      dynamic_cost(new NormalResidual{region_i(), {0, 0, 1}, &kWeight, kEps2, z, &t}, kAnchors, 4);
  EXPECT_LE(squared_norm(residuals_of(*held, rest)), 1e-18);
  auto turned =
      dynamic_cost(new NormalResidual{region_j(), {0, 0, 1}, &kWeight, kEps2, z, &t}, kAnchors, 4);
  const auto r = residuals_of(*turned, rest);
  EXPECT_NEAR(0.5 * r[3] * r[3], 0.5 * t * std::pow(1 - std::cos(0.7), 2), 1e-9);
}

TEST(CoarseEnergyValues, LanteriResidualsVanishAtRestAndSeeTranslation) {
  for (unsigned seed : {5u, 6u, 7u}) {
    const auto rest = random_configuration(seed);
    const LandmarkRig rig(rest);
    const auto pa = rig.at(rest[0] + Vec3(0.2, 0.3, 0), 0.7, 0.2);  // 0.1 outside
    const auto pb = rig.at(rest[5], 0.4, 0.5);                      // 0.1 outside
    auto absolute = dynamic_cost(new LanteriAbsoluteResidual{pa, 0.5, &kWeight}, kAnchors, 3);
    auto relative =
        dynamic_cost(new LanteriRelativePositionResidual{pa, pb, &kWeight}, kAnchors, 3);
    auto distance = dynamic_cost(new LanteriDistanceResidual{pa, pb, &kWeight}, kAnchors, 1);
    const Blocks at_rest(rest);
    EXPECT_LE(squared_norm(residuals_of(*absolute, at_rest)), 1e-20);
    EXPECT_LE(squared_norm(residuals_of(*relative, at_rest)), 1e-20);
    EXPECT_LE(squared_norm(residuals_of(*distance, at_rest)), 1e-20);
    // Translate every anchor by t: both landmarks move by 0.9 t (0.1 stays with outside).
    const Vec3 t(0.3, -0.1, 0.2);
    std::vector<Vec3> moved = rest;
    for (auto& p : moved) p += t;
    const auto ra = residuals_of(*absolute, Blocks(moved));
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(ra[size_t(k)], std::sqrt(kWeight) / 0.5 * 0.9 * t[k], 1e-9);
    EXPECT_LE(squared_norm(residuals_of(*relative, Blocks(moved))), 1e-20);
    EXPECT_LE(squared_norm(residuals_of(*distance, Blocks(moved))), 1e-20);
  }
}

// ---------------------------------------------------------------------------------------------
// rotation_between and region_transform.

void expect_rotation(const Vec3& n, const Vec3& m, double tol_map, double tol_orth) {
  double R[9];
  rotation_between(n.data(), m.data(), R);
  const Eigen::Matrix3d M = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R);
  EXPECT_LE((M * n - m).norm(), tol_map) << "n " << n.transpose() << " m " << m.transpose();
  EXPECT_LE((M.transpose() * M - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), tol_orth)
      << "n " << n.transpose() << " m " << m.transpose();
  EXPECT_NEAR(M.determinant(), 1.0, tol_orth) << "n " << n.transpose() << " m " << m.transpose();
}

TEST(RotationBetween, RandomEqualAndOppositePairs) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  auto random_unit = [&] { return Vec3(g(rng), g(rng), g(rng)).normalized(); };
  for (int i = 0; i < 200; ++i) expect_rotation(random_unit(), random_unit(), 1e-12, 1e-12);
  std::vector<Vec3> ns = {Vec3::UnitX(),
                          Vec3::UnitY(),
                          Vec3::UnitZ(),
                          -Vec3::UnitX(),
                          Vec3(1, 1, 1).normalized(),
                          Vec3(0.95, 0.3, 0).normalized()};
  for (int i = 0; i < 20; ++i) ns.push_back(random_unit());
  for (const Vec3& n : ns) {
    // Equal: exactly the identity.
    double R[9];
    rotation_between(n.data(), n.data(), R);
    const Eigen::Matrix3d M = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R);
    EXPECT_LE((M - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
    // Opposite: a half-turn.
    expect_rotation(n, -n, 1e-12, 1e-12);
    // Nearly opposite, on either side of the switch to the half-turn.
    const Vec3 perp = n.unitOrthogonal();
    for (double angle : {1e-2, 1e-4, 1e-5, 3e-6, 1e-7}) {
      const Vec3 m = (-n * std::cos(angle) + perp * std::sin(angle)).normalized();
      expect_rotation(n, m, std::max(1e-9, 2 * angle), 1e-6);
    }
  }
}

TEST(RegionTransform, IdentityWithoutChange) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (int i = 0; i < 50; ++i) {
    const Vec3 n = Vec3(g(rng), g(rng), g(rng)).normalized();
    const Vec3 c(g(rng), g(rng), g(rng));
    const Vec3 pn = Vec3(g(rng), g(rng), g(rng)).normalized(), pc(g(rng), g(rng), g(rng));
    const Affine t = region_transform(n, c, n, c, 0.0, pn, pc);
    EXPECT_LE((t.A - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LE(t.b.norm(), 1e-12 * (1 + c.norm()));
  }
}

TEST(RegionTransform, RigidPartMapsRestPlaneToCurrentPlane) {
  std::mt19937 rng(4);
  std::normal_distribution<double> g;
  for (int i = 0; i < 50; ++i) {
    const Vec3 n0 = Vec3(g(rng), g(rng), g(rng)).normalized(), c0(g(rng), g(rng), g(rng));
    const Vec3 n1 = Vec3(g(rng), g(rng), g(rng)).normalized(), c1(g(rng), g(rng), g(rng));
    const Affine t = region_transform(n0, c0, n1, c1, 0.0, n0, c0);
    EXPECT_LE((t(c0) - c1).norm(), 1e-12);
    EXPECT_LE((t.A * n0 - n1).norm(), 1e-12);
    EXPECT_LE((t.A.transpose() * t.A - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(t.A.determinant(), 1.0, 1e-12);
  }
}

TEST(RegionTransform, PlanarizeScalesDistanceToPlaneByOneMinusMu) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  for (double scale : {1e-3, 1.0, 1e3}) {
    for (int i = 0; i < 30; ++i) {
      const Vec3 pn = Vec3(g(rng), g(rng), g(rng)).normalized();
      const Vec3 pc = scale * Vec3(g(rng), g(rng), g(rng));
      const Vec3 n1 = Vec3(g(rng), g(rng), g(rng)).normalized();
      const Vec3 c1 = scale * Vec3(g(rng), g(rng), g(rng));
      for (double mu : {0.0, 0.25, 0.5, 1.0}) {
        // No plane change: distances to the plane shrink by (1 - mu).
        const Affine still = region_transform(pn, pc, pn, pc, mu, pn, pc);
        // The rest plane moves to (n1, c1): the planarized points follow it.
        const Affine moved = region_transform(pn, pc, n1, c1, mu, pn, pc);
        for (int k = 0; k < 10; ++k) {
          const Vec3 x = pc + scale * Vec3(g(rng), g(rng), g(rng));
          const double d = pn.dot(x - pc);
          EXPECT_NEAR(pn.dot(still(x) - pc), (1 - mu) * d, 1e-12 * scale);
          EXPECT_NEAR(n1.dot(moved(x) - c1), (1 - mu) * d, 1e-12 * scale);
        }
      }
    }
  }
}

}  // namespace
}  // namespace lanteri
