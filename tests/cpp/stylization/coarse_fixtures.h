// Small coarse-mesh configurations shared by the coarse energy and Jacobian tests: two quads
// (anchors 0..5) sharing the edge 1-2, as the coarse solve sees two adjacent regions.
#pragma once

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "mesh/mesh.h"
#include "stylization/coarse_energy.h"
#include "stylization/lanteri_constraints.h"

namespace lanteri::test {

inline double kWeight = 1.7;
constexpr double kEps2 = 1e-20;

constexpr int kAnchors = 6;

// Two quads sharing the edge 1-2 (anchors 0..5), as the coarse solve sees two adjacent regions.
inline RegionShape region_i() {
  return {{{0, 1}, {1, 2}, {2, 3}, {3, 0}}, {{0, 1, 2}, {0, 2, 3}}, {0, 1, 2, 3}};
}
inline RegionShape region_j() {
  return {{{1, 4}, {4, 5}, {5, 2}, {2, 1}}, {{1, 4, 5}, {1, 5, 2}}, {1, 2, 4, 5}};
}

// Unit squares: region j folded up by `fold` radians about the shared edge (x = 1).
inline std::vector<Vec3> folded(double fold) {
  const double c = std::cos(fold), s = std::sin(fold);
  return {Vec3(0, 0, 0), Vec3(1, 0, 0),     Vec3(1, 1, 0),
          Vec3(0, 1, 0), Vec3(1 + c, 0, s), Vec3(1 + c, 1, s)};
}

// A seeded random configuration near a folded pair, in units around `scale`.
inline std::vector<Vec3> random_configuration(unsigned seed, double scale = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.2, 0.2), fold(0.2, 1.2);
  std::vector<Vec3> x = folded(fold(rng));
  const Vec3 shift(u(rng) * 10, u(rng) * 10, u(rng) * 10);
  for (auto& p : x) p = scale * (p + Vec3(u(rng), u(rng), u(rng)) + shift);
  return x;
}

struct Blocks {
  std::vector<Vec3> x;
  std::vector<const double*> ptr;
  explicit Blocks(std::vector<Vec3> positions) : x(std::move(positions)) {
    for (const auto& p : x) ptr.push_back(p.data());
  }
  double const* const* data() const { return ptr.data(); }
};

template <typename Functor>
inline std::unique_ptr<ceres::CostFunction> dynamic_cost(Functor* f, int blocks, int residuals) {
  auto* cost = new ceres::DynamicAutoDiffCostFunction<Functor, 4>(f);
  for (int i = 0; i < blocks; ++i) cost->AddParameterBlock(3);
  cost->SetNumResiduals(residuals);
  return std::unique_ptr<ceres::CostFunction>(cost);
}

// T(p) for a landmark blended between the two regions (and a share of outside), with the rest
// planes taken from `rest`.
struct LandmarkRig {
  std::vector<Vec3> rest_normal, rest_centroid;
  explicit LandmarkRig(const std::vector<Vec3>& rest) {
    const Blocks b(rest);
    for (const RegionShape& s : {region_i(), region_j()}) {
      double n[3], c[3], area;
      region_normal(s, b.data(), kEps2, n);
      region_centroid_area(s, b.data(), kEps2, c, &area);
      rest_normal.emplace_back(n[0], n[1], n[2]);
      rest_centroid.emplace_back(c[0], c[1], c[2]);
    }
  }
  LandmarkTransform at(const Vec3& p, double wi, double wj) const {
    LandmarkTransform t;
    t.blend.point = p;
    t.blend.regions = {0, 1};
    t.blend.weights = {wi, wj};
    t.shapes = {region_i(), region_j()};
    t.rest_normal = &rest_normal;
    t.rest_centroid = &rest_centroid;
    t.eps2 = kEps2;
    return t;
  }
};

inline std::vector<double> residuals_of(const ceres::CostFunction& cost, const Blocks& b) {
  std::vector<double> r(size_t(cost.num_residuals()));
  EXPECT_TRUE(cost.Evaluate(b.data(), r.data(), nullptr));
  return r;
}
inline double squared_norm(const std::vector<double>& r) {
  double s = 0;
  for (double x : r) s += x * x;
  return s;
}

// The cost's Jacobian vs finite differences through ceres::GradientChecker, and a non-trivial
// Jacobian.
inline void expect_gradients_match(const ceres::CostFunction& cost, const Blocks& b) {
  // GradientChecker differentiates with Ridders' method; its default first step (1e-2 relative,
  // i.e. ~0.03 on these coordinates) extrapolates to ~1e-3 relative error on the fold, so start
  // smaller.
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-4;
  ceres::GradientChecker checker(
      &cost, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), options);
  ceres::GradientChecker::ProbeResults results;
  const bool ok = checker.Probe(b.data(), 1e-5, &results);
  ASSERT_TRUE(results.return_value);
  double max_entry = 0, max_diff = 0;
  for (size_t k = 0; k < results.jacobians.size(); ++k) {
    max_entry = std::max(max_entry, results.jacobians[k].cwiseAbs().maxCoeff());
    max_diff = std::max(
        max_diff, (results.jacobians[k] - results.numeric_jacobians[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(max_entry, 1e-6) << "the Jacobian is zero: nothing was checked";
  EXPECT_LE(max_diff, 1e-6 * std::max(1.0, max_entry)) << results.error_log;
  // GradientChecker's own entrywise relative test; entries near zero may trip it on noise,
  // which the scaled test above already covers.
  if (!ok && max_diff > 1e-8 * std::max(1.0, max_entry)) ADD_FAILURE() << results.error_log;
}

}  // namespace lanteri::test
