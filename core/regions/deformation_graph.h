// Embedded deformation (Sumner, Schmid & Pauly 2007), the non-rigid model Li et al. (2009) fit to
// scans: an affine transform (A_j, t_j) on each node g_j of a graph sampled over the template,
// blended at a point p by its nearest nodes: p' = sum_j w_j(p) (A_j (p - g_j) + g_j + t_j).
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "mesh/mesh.h"
#include "mesh/spatial.h"

namespace lanteri {

class DeformationGraph {
 public:
  static constexpr int kNodesPerPoint = 4;            // k nearest nodes blended at a point
  static constexpr int kLinearSolverIterations = 50;  // CG steps per Gauss-Newton step

  // Which nodes move a point, and how much (weights sum to 1).
  struct Binding {
    std::array<int, kNodesPerPoint> node{};
    std::array<double, kNodesPerPoint> weight{};
    Vec3 rest = Vec3::Zero();  // the point before deformation
  };

  // A data term: the deformed point should reach `target` (point-to-point, weight `point`) and
  // the target's tangent plane (point-to-plane along `normal`, weight `plane`).
  struct Target {
    Binding binding;
    Vec3 target = Vec3::Zero();
    Vec3 normal = Vec3::Zero();
    double point = 0.0, plane = 0.0;
  };

  // Relative weights of the regularization: E_rot (A_j near a rotation) and E_reg (neighbouring
  // nodes predict each other's positions).
  struct Regularization {
    double rotation = 1.0;
    double smoothness = 10.0;
  };

  // Nodes are template vertices at least `spacing` apart (Poisson-disk, in vertex order);
  // edges join nodes that move a common vertex of V.
  DeformationGraph(const MatrixX3d& V, double spacing);

  Binding bind(const Vec3& p) const;
  Vec3 deform(const Binding& b) const;
  int node_count() const { return int(nodes_.rows()); }
  int edge_count() const { return int(edges_.size()); }

  // A few Gauss-Newton (Levenberg-Marquardt) steps on E_fit + E_rot + E_reg from the current
  // transforms.
  void fit(const std::vector<Target>& targets, const Regularization& reg, int iterations);

 private:
  MatrixX3d nodes_;                        // #N by 3 node positions g_j
  std::vector<std::array<double, 12>> x_;  // #N: A_j (row-major) then t_j
  std::vector<std::array<int, 2>> edges_;  // node pairs of E_reg
  std::unique_ptr<PointIndex> node_index_;
};

}  // namespace lanteri
