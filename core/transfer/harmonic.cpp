#include "transfer/harmonic.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

namespace lanteri {

std::array<double, 3> half_cotangents(const MatrixX3d& V, const MatrixX3i& F, int f) {
  std::array<double, 3> w{};
  for (int k = 0; k < 3; ++k) {
    const int i = F(f, k), j = F(f, (k + 1) % 3), o = F(f, (k + 2) % 3);
    const Vec3 a = V.row(i) - V.row(o), b = V.row(j) - V.row(o);
    const double cross = a.cross(b).norm();
    w[size_t(k)] = cross > 1e-300 ? std::clamp(0.5 * a.dot(b) / cross, -1e3, 1e3) : 0.0;
  }
  return w;
}

Eigen::MatrixXd harmonic_extension(
    const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& faces,
    const std::vector<int>& local, int interior_count, int columns,
    const std::function<void(int, Eigen::Ref<Eigen::RowVectorXd>)>& boundary, bool* solved) {
  if (solved) *solved = true;
  const int n = interior_count;
  if (n == 0 || columns == 0) return Eigen::MatrixXd::Zero(n, columns);
  std::vector<Eigen::Triplet<double>> ii;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, columns);
  Eigen::RowVectorXd row(columns);
  std::vector<double> diagonal(size_t(n), 0.0);
  for (int f : faces) {
    const auto w = half_cotangents(V, F, f);
    for (int k = 0; k < 3; ++k) {
      if (w[size_t(k)] == 0.0) continue;
      const int i = F(f, k), j = F(f, (k + 1) % 3);
      for (auto [p, q] : {std::array<int, 2>{i, j}, std::array<int, 2>{j, i}}) {
        const int lp = local[size_t(p)], lq = local[size_t(q)];
        if (lp < 0) continue;
        diagonal[size_t(lp)] += w[size_t(k)];
        if (lq >= 0) {
          ii.emplace_back(lp, lq, -w[size_t(k)]);
        } else {
          boundary(q, row);
          rhs.row(lp) += w[size_t(k)] * row;
        }
      }
    }
  }
  double mean_diag = 0;
  for (double x : diagonal) mean_diag += std::abs(x);
  mean_diag /= n;
  for (int i = 0; i < n; ++i) ii.emplace_back(i, i, diagonal[size_t(i)] + 1e-9 * mean_diag);
  Eigen::SparseMatrix<double> L(n, n);
  L.setFromTriplets(ii.begin(), ii.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(L);
  if (solver.info() != Eigen::Success) {
    if (solved) *solved = false;
    return Eigen::MatrixXd::Zero(n, columns);
  }
  Eigen::MatrixXd x = solver.solve(rhs);
  if (solved) *solved = x.allFinite();
  return x.unaryExpr([](double v) { return std::isfinite(v) ? v : 0.0; });
}

}  // namespace lanteri
