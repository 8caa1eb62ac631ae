// Analytic Jacobians for the region terms of the coarse energy. Each region residual depends on
// every anchor of its region through n_r, c_r and A(R_r); autodiff pays for that once per
// derivative pass (quadratic in the anchor count), the analytic form once (linear). The residual
// values are those of the functors in coarse_energy.h, and a test checks these Jacobians against
// autodiff of those functors.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "stylization/coarse_energy.h"
#include "stylization/lanteri_constraints.h"

namespace lanteri {

// n_r, c_r, A(R_r) of a region and their derivatives with respect to each parameter block of the
// residual (3x3 / 1x3 blocks; zero for blocks the region does not use).
struct RegionGeometry {
  Eigen::Vector3d n, c;
  double area = 0;
  std::vector<Eigen::Matrix3d> dn, dc;
  std::vector<Eigen::RowVector3d> dA;
  void evaluate(const RegionShape& s, double const* const* x, int blocks, double eps2,
                bool jacobians);
};

// Shared plumbing: a cost over `blocks` 3-vectors with `residuals` outputs.
class RegionCost : public ceres::CostFunction {
 protected:
  RegionCost(int blocks, int residuals) {
    set_num_residuals(residuals);
    for (int i = 0; i < blocks; ++i) mutable_parameter_block_sizes()->push_back(3);
  }
  int blocks() const { return int(parameter_block_sizes().size()); }
};

class DihedralExaggerationCost final : public RegionCost {
 public:
  DihedralExaggerationCost(DihedralExaggerationResidual f, int blocks)
      : RegionCost(blocks, 4), f_(std::move(f)) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override;
  const DihedralExaggerationResidual& functor() const { return f_; }

 private:
  DihedralExaggerationResidual f_;
};

class PlanarityCost final : public RegionCost {
 public:
  PlanarityCost(PlanarityResidual f, int blocks)
      : RegionCost(blocks, int(f.region.anchors.size())), f_(std::move(f)) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override;

 private:
  PlanarityResidual f_;
};

class AreaRatioCost final : public RegionCost {
 public:
  AreaRatioCost(AreaRatioResidual f, int blocks) : RegionCost(blocks, 1), f_(std::move(f)) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override;

 private:
  AreaRatioResidual f_;
};

class NormalCost final : public RegionCost {
 public:
  NormalCost(NormalResidual f, int blocks) : RegionCost(blocks, 4), f_(std::move(f)) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override;

 private:
  NormalResidual f_;
};

}  // namespace lanteri

namespace lanteri {

// Lanteri constraints (Eq. 11a-c) with the chain rule split at the region planes: T(p) p depends
// on the anchors only through each blended region's (n_r, c_r), so the region geometry is
// differentiated analytically and only the small map (n_r, c_r) -> w_r (R(n0_r, n_r)(p - c0_r) +
// c_r) goes through autodiff.
class LanteriCost final : public RegionCost {
 public:
  // b is unused for LanteriKind::Absolute.
  LanteriCost(LanteriKind kind, LandmarkTransform a, LandmarkTransform b, double mean_edge,
              const double* weight, int blocks);
  bool Evaluate(double const* const* x, double* r, double** J) const override;

 private:
  // q = T(p) p and, if wanted, dq/dx per block.
  void transform(const LandmarkTransform& t, double const* const* x, Eigen::Vector3d& q,
                 std::vector<Eigen::Matrix3d>* dq) const;
  // Region i's share of q and dq/dx when the transfer follows the anchors (t.fits).
  void fitted_transform(const LandmarkTransform& t, size_t i, const RegionGeometry& g,
                        double const* const* x, Eigen::Vector3d& q,
                        std::vector<Eigen::Matrix3d>* dq) const;
  LanteriKind kind_;
  LandmarkTransform a_, b_;
  double mean_edge_;
  const double* weight_;
};

// The fold guards (coarse_energy.h), analytic: ~200 of them on a 30k head, nearly all open (zero
// value and Jacobian). With autodiff of the functors a 30k head's update solve took
// 6.2-7.1 ms against 5.0-5.6 without the guards; 5.6 with these.
class TriangleFoldCost final : public ceres::SizedCostFunction<1, 3, 3, 3> {
 public:
  explicit TriangleFoldCost(TriangleFoldResidual f) : f_(f) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override;

 private:
  TriangleFoldResidual f_;
};

class EdgeTurnCost final : public ceres::SizedCostFunction<1, 3, 3> {
 public:
  explicit EdgeTurnCost(EdgeTurnResidual f) : f_(f) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override;

 private:
  EdgeTurnResidual f_;
};

}  // namespace lanteri
