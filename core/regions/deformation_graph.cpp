#include "regions/deformation_graph.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

namespace lanteri {
namespace {

// The three terms are linear in the node transforms (E_rot is quadratic), so their Jacobians are
// written out: autodiff over four 12-parameter blocks per data point cost seconds per step.

// E_fit for one template point: sqrt(point) (p' - q) and sqrt(plane) n . (p' - q).
class EmbeddedFitResidual : public ceres::SizedCostFunction<4, 12, 12, 12, 12> {
 public:
  EmbeddedFitResidual(const DeformationGraph::Target& t, const std::array<Vec3, 4>& node)
      : t_(t), node_(node) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    Vec3 p = Vec3::Zero();
    std::array<Vec3, 4> d;
    for (int j = 0; j < 4; ++j) {
      const Vec3& g = node_[size_t(j)];
      d[size_t(j)] = t_.binding.rest - g;
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> A(x[j]);
      p +=
          t_.binding.weight[size_t(j)] * (A * d[size_t(j)] + g + Vec3(x[j][9], x[j][10], x[j][11]));
    }
    const Vec3 e = p - t_.target;
    const double sp = std::sqrt(t_.point), sn = std::sqrt(t_.plane);
    for (int k = 0; k < 3; ++k) r[k] = sp * e[k];
    r[3] = sn * t_.normal.dot(e);
    if (!J) return true;
    for (int j = 0; j < 4; ++j) {
      if (!J[j]) continue;
      double* Jj = J[j];
      std::fill(Jj, Jj + 48, 0.0);
      const double w = t_.binding.weight[size_t(j)];
      for (int k = 0; k < 3; ++k) {
        for (int m = 0; m < 3; ++m) {
          Jj[k * 12 + 3 * k + m] = sp * w * d[size_t(j)][m];
          Jj[3 * 12 + 3 * k + m] = sn * t_.normal[k] * w * d[size_t(j)][m];
        }
        Jj[k * 12 + 9 + k] = sp * w;
        Jj[3 * 12 + 9 + k] = sn * t_.normal[k] * w;
      }
    }
    return true;
  }

 private:
  DeformationGraph::Target t_;
  std::array<Vec3, 4> node_;
};

// E_rot: the columns of A_j orthonormal (Sumner et al., Eq. 3).
class EmbeddedRotationResidual : public ceres::SizedCostFunction<6, 12> {
 public:
  explicit EmbeddedRotationResidual(double w) : w_(w) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    const double* a = x[0];
    // Column c of A is (a[c], a[3 + c], a[6 + c]).
    auto dot = [a](int c1, int c2) {
      return a[c1] * a[c2] + a[3 + c1] * a[3 + c2] + a[6 + c1] * a[6 + c2];
    };
    static const int pairs[6][2] = {{0, 1}, {0, 2}, {1, 2}, {0, 0}, {1, 1}, {2, 2}};
    for (int i = 0; i < 6; ++i) r[i] = w_ * (dot(pairs[i][0], pairs[i][1]) - (i >= 3 ? 1.0 : 0.0));
    if (!J || !J[0]) return true;
    std::fill(J[0], J[0] + 72, 0.0);
    for (int i = 0; i < 6; ++i) {
      const int c1 = pairs[i][0], c2 = pairs[i][1];
      for (int k = 0; k < 3; ++k) {
        J[0][i * 12 + 3 * k + c1] += w_ * a[3 * k + c2];
        J[0][i * 12 + 3 * k + c2] += w_ * a[3 * k + c1];
      }
    }
    return true;
  }

 private:
  double w_;
};

// E_reg: node j's transform predicts neighbour k: A_j (g_k - g_j) + g_j + t_j - (g_k + t_k).
class EmbeddedSmoothnessResidual : public ceres::SizedCostFunction<3, 12, 12> {
 public:
  EmbeddedSmoothnessResidual(const Vec3& gj, const Vec3& gk, double w) : gj_(gj), gk_(gk), w_(w) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    const Vec3 d = gk_ - gj_;
    const double *xj = x[0], *xk = x[1];
    for (int i = 0; i < 3; ++i)
      r[i] = w_ * (xj[3 * i] * d[0] + xj[3 * i + 1] * d[1] + xj[3 * i + 2] * d[2] + gj_[i] +
                   xj[9 + i] - gk_[i] - xk[9 + i]);
    if (!J) return true;
    if (J[0]) {
      std::fill(J[0], J[0] + 36, 0.0);
      for (int i = 0; i < 3; ++i) {
        for (int m = 0; m < 3; ++m) J[0][i * 12 + 3 * i + m] = w_ * d[m];
        J[0][i * 12 + 9 + i] = w_;
      }
    }
    if (J[1]) {
      std::fill(J[1], J[1] + 36, 0.0);
      for (int i = 0; i < 3; ++i) J[1][i * 12 + 9 + i] = -w_;
    }
    return true;
  }

 private:
  Vec3 gj_, gk_;
  double w_;
};

MatrixX3d poisson_disk_nodes(const MatrixX3d& V, double spacing) {
  // Grid of cells `spacing` wide; a vertex becomes a node when no node within `spacing`.
  auto cell = [&](const Vec3& p) {
    return Eigen::Vector3i(int(std::floor(p[0] / spacing)), int(std::floor(p[1] / spacing)),
                           int(std::floor(p[2] / spacing)));
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (int64_t(c[0]) * 73856093) ^ (int64_t(c[1]) * 19349663) ^ (int64_t(c[2]) * 83492791);
  };
  std::unordered_map<int64_t, std::vector<int>> grid;
  std::vector<Vec3> nodes;
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const Vec3 p = V.row(v);
    const Eigen::Vector3i c = cell(p);
    bool free = true;
    for (int dx = -1; dx <= 1 && free; ++dx)
      for (int dy = -1; dy <= 1 && free; ++dy)
        for (int dz = -1; dz <= 1 && free; ++dz) {
          auto it = grid.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == grid.end()) continue;
          for (int n : it->second)
            if ((nodes[size_t(n)] - p).squaredNorm() < spacing * spacing) free = false;
        }
    if (!free) continue;
    grid[key(c)].push_back(int(nodes.size()));
    nodes.push_back(p);
  }
  MatrixX3d N(Eigen::Index(nodes.size()), 3);
  for (size_t i = 0; i < nodes.size(); ++i) N.row(Eigen::Index(i)) = nodes[i];
  return N;
}

}  // namespace

DeformationGraph::DeformationGraph(const MatrixX3d& V, double spacing)
    : nodes_(poisson_disk_nodes(V, spacing)) {
  if (nodes_.rows() <= kNodesPerPoint)
    throw InputError("the deformation graph needs more than four nodes: lower the node spacing");
  node_index_ = std::make_unique<PointIndex>(nodes_);
  x_.assign(size_t(nodes_.rows()), {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0});
  std::set<std::array<int, 2>> edges;
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const Binding b = bind(V.row(v));
    for (int i = 0; i < kNodesPerPoint; ++i)
      for (int k = i + 1; k < kNodesPerPoint; ++k)
        edges.insert({std::min(b.node[size_t(i)], b.node[size_t(k)]),
                      std::max(b.node[size_t(i)], b.node[size_t(k)])});
  }
  edges_.assign(edges.begin(), edges.end());
}

DeformationGraph::Binding DeformationGraph::bind(const Vec3& p) const {
  // Sumner et al.: w_j = (1 - |p - g_j| / d_max)^2, d_max the distance to the (k+1)-th node.
  int idx[kNodesPerPoint + 1];
  double d2[kNodesPerPoint + 1];
  node_index_->nearest_k(p, kNodesPerPoint + 1, idx, d2);
  Binding b;
  b.rest = p;
  const double dmax = std::sqrt(d2[kNodesPerPoint]) + 1e-12;
  double sum = 0;
  for (int j = 0; j < kNodesPerPoint; ++j) {
    b.node[size_t(j)] = idx[j];
    const double w = std::pow(std::max(0.0, 1.0 - std::sqrt(d2[j]) / dmax), 2) + 1e-9;
    b.weight[size_t(j)] = w;
    sum += w;
  }
  for (double& w : b.weight) w /= sum;
  return b;
}

Vec3 DeformationGraph::deform(const Binding& b) const {
  Vec3 out = Vec3::Zero();
  for (int j = 0; j < kNodesPerPoint; ++j) {
    const int n = b.node[size_t(j)];
    const auto& x = x_[size_t(n)];
    const Vec3 g = nodes_.row(n);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> A(x.data());
    out += b.weight[size_t(j)] * (A * (b.rest - g) + g + Vec3(x[9], x[10], x[11]));
  }
  return out;
}

void DeformationGraph::fit(const std::vector<Target>& targets, const Regularization& reg,
                           int iterations) {
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  for (auto& x : x_) problem.AddParameterBlock(x.data(), 12);
  for (const Target& t : targets) {
    std::array<Vec3, 4> g;
    for (int j = 0; j < 4; ++j) g[size_t(j)] = nodes_.row(t.binding.node[size_t(j)]);
    problem.AddResidualBlock(
        new EmbeddedFitResidual(t, g), nullptr, x_[size_t(t.binding.node[0])].data(),
        x_[size_t(t.binding.node[1])].data(), x_[size_t(t.binding.node[2])].data(),
        x_[size_t(t.binding.node[3])].data());
  }
  const double wr = std::sqrt(reg.rotation), ws = std::sqrt(reg.smoothness);
  for (auto& x : x_) problem.AddResidualBlock(new EmbeddedRotationResidual(wr), nullptr, x.data());
  for (const auto& [j, k] : edges_) {
    const Vec3 gj = nodes_.row(j), gk = nodes_.row(k);
    problem.AddResidualBlock(new EmbeddedSmoothnessResidual(gj, gk, ws), nullptr,
                             x_[size_t(j)].data(), x_[size_t(k)].data());
    problem.AddResidualBlock(new EmbeddedSmoothnessResidual(gk, gj, ws), nullptr,
                             x_[size_t(k)].data(), x_[size_t(j)].data());
  }
  ceres::Solver::Options options;
  // Conjugate gradients on the normal equations: each fit starts from the last one's transforms,
  // so a few dozen CG steps reach what a sparse Cholesky factorization (four times slower at
  // 450 nodes) does; the landmark errors of bench/bench_template.py are the same.
  options.linear_solver_type = ceres::CGNR;
  options.max_linear_solver_iterations = kLinearSolverIterations;
  options.max_num_iterations = iterations;
  options.num_threads = 2;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
}

}  // namespace lanteri
