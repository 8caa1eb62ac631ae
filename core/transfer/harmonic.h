// Harmonic extension with the cotangent Laplacian (as libigl's cotmatrix): values given on a
// domain's boundary vertices, solved inside it. The smoothing field (per-border smoothing scales)
// and the anchor correction (the coarse anchors' non-rigid motion) both interpolate this way.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <vector>

#include "mesh/mesh.h"

namespace lanteri {

// 1/2 cot of the angle at corner (k + 2) % 3 of face f: the cotangent weight of edge
// (F(f, k), F(f, (k + 1) % 3)), clamped to +-1e3 so slivers cannot dominate; 0 for degenerate
// faces.
std::array<double, 3> half_cotangents(const MatrixX3d& V, const MatrixX3i& F, int f);

// Solves L_II X = -L_IB X_B over `faces`: `local` maps each mesh vertex of the domain to its
// interior row (>= 0) or marks it a boundary vertex (< 0); `boundary(v, row)` writes boundary
// vertex v's values (one per column). Returns #interior by `columns` values, zero where the solve
// fails (and then *solved, if given, is false).
Eigen::MatrixXd harmonic_extension(
    const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& faces,
    const std::vector<int>& local, int interior_count, int columns,
    const std::function<void(int, Eigen::Ref<Eigen::RowVectorXd>)>& boundary,
    bool* solved = nullptr);

}  // namespace lanteri
