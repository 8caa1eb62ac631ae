#include "stylization/coarse_solve.h"

#include <chrono>
#include <numeric>

#include "stylization/coarse_jacobians.h"

namespace lanteri {
CoarseSolver::CoarseSolver(const Abstraction& abstraction,
                           std::vector<LanteriConstraint> constraints)
    : abs_(abstraction), constraints_(std::move(constraints)) {
  const int K = abs_.graph.region_count;
  const int A = int(abs_.anchor_vertex.size());
  input_x_.resize(size_t(3 * A));
  for (int a = 0; a < A; ++a)
    for (int k = 0; k < 3; ++k) input_x_[size_t(3 * a + k)] = abs_.anchor_position(a, k);
  x_ = rest_x_ = input_x_;
  double sum = 0;
  for (const auto& e : abs_.edges)
    sum += (abs_.anchor_position.row(e.a) - abs_.anchor_position.row(e.b)).norm();
  mean_edge_ = abs_.edges.empty() ? 1.0 : std::max(sum / double(abs_.edges.size()), 1e-300);
  eps2_ = 1e-20 * mean_edge_ * mean_edge_ * mean_edge_ * mean_edge_;

  const auto& adj = abs_.graph.adjacency;
  border_scale_.assign(adj.size(), 1.0);
  border_length_w_.assign(adj.size(), 1.0);
  double mean_len = 0;
  for (const auto& p : adj) mean_len += p.length;
  if (!adj.empty()) mean_len /= double(adj.size());
  for (size_t p = 0; p < adj.size(); ++p)
    border_length_w_[p] = mean_len > 0 ? adj[p].length / mean_len : 1.0;
  region_planarity_.assign(size_t(K), 1.0);
  region_mu_.assign(size_t(K), 0.0);
  region_active_.assign(size_t(K), 0);
  std::vector<int> triangles(size_t(K), 0);
  for (int r : abs_.triangle_region) ++triangles[size_t(r)];
  for (int r = 0; r < K; ++r)
    region_active_[size_t(r)] = !abs_.region_loop_edges[size_t(r)].empty() &&
                                triangles[size_t(r)] && !abs_.plane_normal.row(r).isZero();
  rest_normal_.assign(size_t(K), Vec3::UnitZ());
  rest_centroid_.assign(size_t(K), Vec3::Zero());
  for (int r = 0; r < K; ++r) plane_of(r, x_, rest_normal_[size_t(r)], rest_centroid_[size_t(r)]);
  w_dihedral_.assign(adj.size(), 0.0);
  w_planarity_.assign(size_t(K), 0.0);
  build();
  apply_weights(false);
}

namespace {

// A region as a residual sees it, with anchors numbered by `index` (which also collects the
// residual's parameter blocks).
template <typename Index>
RegionShape region_shape(const Abstraction& abs, int region, Index&& index) {
  RegionShape s;
  for (int a : abs.region_anchors[size_t(region)]) s.anchors.push_back(index(a));
  for (const auto& e : abs.region_loop_edges[size_t(region)])
    s.loop.push_back({index(e[0]), index(e[1])});
  for (size_t t = 0; t < abs.triangles.size(); ++t)
    if (abs.triangle_region[t] == region)
      s.triangles.push_back(
          {index(abs.triangles[t][0]), index(abs.triangles[t][1]), index(abs.triangles[t][2])});
  return s;
}

// Numbers anchors in order of first use, appending each one's coordinates to `blocks`.
template <typename Pointer, typename X>
auto block_indexer(std::map<int, int>& local, std::vector<Pointer>& blocks, X& x) {
  return [&local, &blocks, &x](int anchor) {
    auto [it, inserted] = local.emplace(anchor, int(blocks.size()));
    if (inserted) blocks.push_back(&x[size_t(3 * anchor)]);
    return it->second;
  };
}

}  // namespace

RegionShape CoarseSolver::shape_for(int region, std::map<int, int>& local,
                                    std::vector<double*>& blocks) {
  return region_shape(abs_, region, block_indexer(local, blocks, x_));
}

void CoarseSolver::plane_of(int region, const std::vector<double>& x, Vec3& n, Vec3& c) const {
  if (abs_.region_loop_edges[size_t(region)].empty()) {
    n = abs_.plane_normal.row(region);
    c = abs_.plane_centroid.row(region);
    return;
  }
  std::map<int, int> local;
  std::vector<const double*> blocks;
  const RegionShape s = region_shape(abs_, region, block_indexer(local, blocks, x));
  double nn[3], cc[3], area;
  region_normal(s, blocks.data(), eps2_, nn);
  region_centroid_area(s, blocks.data(), eps2_, cc, &area);
  n = Vec3(nn[0], nn[1], nn[2]).normalized();
  c = Vec3(cc[0], cc[1], cc[2]);
}

void CoarseSolver::build() {
  problem_ = std::make_unique<ceres::Problem>();
  const int K = abs_.graph.region_count;
  const int A = anchor_count();
  auto& P = *problem_;
  // Dihedral exaggeration over region pairs.
  for (size_t p = 0; p < abs_.graph.adjacency.size(); ++p) {
    const auto& pair = abs_.graph.adjacency[p];
    if (!region_active_[size_t(pair.i)] || !region_active_[size_t(pair.j)]) continue;
    std::map<int, int> local;
    std::vector<double*> blocks;
    DihedralExaggerationResidual f{shape_for(pair.i, local, blocks),
                                   shape_for(pair.j, local, blocks), &w_dihedral_[p], eps2_};
    term_blocks_["dihedral"].push_back(P.AddResidualBlock(
        new DihedralExaggerationCost(std::move(f), int(blocks.size())), nullptr, blocks));
  }
  for (int r = 0; r < K; ++r) {
    if (!region_active_[size_t(r)]) continue;
    std::map<int, int> local;
    std::vector<double*> blocks;
    RegionShape s = shape_for(r, local, blocks);
    const int nb = int(blocks.size());
    term_blocks_["planarity"].push_back(P.AddResidualBlock(
        new PlanarityCost(PlanarityResidual{s, &w_planarity_[size_t(r)], eps2_}, nb), nullptr,
        blocks));
    double c[3], rest_area;
    std::vector<const double*> cblocks(blocks.begin(), blocks.end());
    region_centroid_area(s, cblocks.data(), eps2_, c, &rest_area);
    term_blocks_["area"].push_back(P.AddResidualBlock(
        new AreaRatioCost(AreaRatioResidual{s, rest_area, &w_area_, eps2_}, nb), nullptr, blocks));
    double n0[3];
    region_normal(s, cblocks.data(), eps2_, n0);
    term_blocks_["normal"].push_back(P.AddResidualBlock(
        new NormalCost(NormalResidual{s, {n0[0], n0[1], n0[2]}, &w_normal_, eps2_}, nb), nullptr,
        blocks));
  }
  for (const auto& e : abs_.edges) {
    if (abs_.anchor_fixed[size_t(e.a)] && abs_.anchor_fixed[size_t(e.b)]) continue;
    if (!P.HasParameterBlock(&x_[size_t(3 * e.a)]) || !P.HasParameterBlock(&x_[size_t(3 * e.b)]))
      continue;
    const double len = (abs_.anchor_position.row(e.a) - abs_.anchor_position.row(e.b)).norm();
    if (!(len > 0)) continue;
    auto* cost = new ceres::AutoDiffCostFunction<EdgeLengthResidual, 1, 3, 3>(
        new EdgeLengthResidual{len, &w_edge_});
    term_blocks_["edge"].push_back(
        P.AddResidualBlock(cost, nullptr, &x_[size_t(3 * e.a)], &x_[size_t(3 * e.b)]));
  }
  for (int a = 0; a < A; ++a) {
    double* block = &x_[size_t(3 * a)];
    if (!P.HasParameterBlock(block)) continue;
    if (abs_.anchor_fixed[size_t(a)]) {
      P.SetParameterBlockConstant(block);
      continue;
    }
    auto* cost = new ceres::AutoDiffCostFunction<VertexResidual, 3, 3>(new VertexResidual{
        {input_x_[size_t(3 * a)], input_x_[size_t(3 * a + 1)], input_x_[size_t(3 * a + 2)]},
        mean_edge_,
        &w_vertex_});
    term_blocks_["vertex"].push_back(P.AddResidualBlock(cost, nullptr, block));
  }
  // Lanteri constraints through T(p).
  auto transform_for = [&](const LandmarkBlend& blend, std::map<int, int>& local,
                           std::vector<double*>& blocks) {
    LandmarkTransform t;
    t.rest_normal = &rest_normal_;
    t.rest_centroid = &rest_centroid_;
    t.planarize = &region_mu_;
    t.plane_normal = &abs_.plane_normal;
    t.plane_centroid = &abs_.plane_centroid;
    t.eps2 = eps2_;
    t.blend.point = blend.point;
    for (size_t i = 0; i < blend.regions.size(); ++i) {
      const int r = blend.regions[i];
      if (r < 0 || r >= K || !region_active_[size_t(r)]) continue;  // identity
      t.blend.regions.push_back(r);
      t.blend.weights.push_back(blend.weights[i]);
      t.shapes.push_back(shape_for(r, local, blocks));
    }
    return t;
  };
  for (const auto& c : constraints_) {
    std::map<int, int> local;
    std::vector<double*> blocks;
    LandmarkTransform ta = transform_for(c.a, local, blocks);
    LandmarkTransform tb;
    if (c.kind != LanteriKind::Absolute) {
      tb = transform_for(c.b, local, blocks);
      if ((c.a.point - c.b.point).norm() <= 0) continue;
    }
    if (blocks.empty()) continue;
    term_blocks_["lanteri"].push_back(P.AddResidualBlock(
        new LanteriCost(c.kind, ta, tb, mean_edge_, &w_lanteri_, int(blocks.size())), nullptr,
        blocks));
  }
}

void CoarseSolver::apply_weights(bool rest) {
  const auto& adj = abs_.graph.adjacency;
  for (size_t p = 0; p < adj.size(); ++p)
    w_dihedral_[p] = rest ? 0.0 : weights_.exaggeration * border_length_w_[p] * border_scale_[p];
  for (size_t r = 0; r < w_planarity_.size(); ++r)
    // The paper's planarity term is a squared distance, so its weight would depend on the units;
    // dividing by the mean coarse edge length squared (as E_vertex does) makes it scale-free.
    w_planarity_[r] = weights_.planarity * region_planarity_[r] / (mean_edge_ * mean_edge_);
  w_area_ = weights_.area;
  w_edge_ = weights_.edge;
  w_vertex_ = weights_.vertex;
  w_normal_ = weights_.normal;
  w_lanteri_ = rest || !weights_.lanteri ? 0.0 : weights_.vertex * weights_.lanteri_weight;
}

void CoarseSolver::set_weights(const CoarseWeights& w) {
  if (w.planarity != weights_.planarity || w.area != weights_.area || w.edge != weights_.edge ||
      w.vertex != weights_.vertex || w.normal != weights_.normal)
    rest_dirty_ = true;
  weights_ = w;
}

void CoarseSolver::set_border_scale(int pair, double scale) {
  if (pair < 0 || pair >= int(border_scale_.size()))
    throw InputError("there is no border " + std::to_string(pair));
  border_scale_[size_t(pair)] = std::max(0.0, scale);
}

void CoarseSolver::set_region_planarity(int region, double factor) {
  if (region < 0 || region >= int(region_planarity_.size()))
    throw InputError("there is no region " + std::to_string(region));
  factor = std::max(0.0, factor);
  if (region_planarity_[size_t(region)] != factor) rest_dirty_ = true;
  region_planarity_[size_t(region)] = factor;
}

void CoarseSolver::set_planarization(const std::vector<double>& mu) {
  if (mu.size() != region_mu_.size())
    throw InputError("internal: one planarization value per region is needed");
  region_mu_ = mu;
}

SolveReport CoarseSolver::run(bool rest) {
  apply_weights(rest);
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  if (rest) {
    // The rest solve starts from the scan's anchors and may take large steps: exact steps.
    options.linear_solver_type =
        ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
            ? ceres::SPARSE_NORMAL_CHOLESKY
            : ceres::DENSE_NORMAL_CHOLESKY;
    options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  } else {
    // Warm-started slider updates: conjugate gradients on the normal equations. A factorization
    // of the ~200 densely coupled parameters (Lanteri and dihedral rows span whole regions) cost
    // ~1.8 ms per step, half the update budget; CGNR reaches the same minimum (within 3e-5 of
    // the bounding box on a 30k head) in under half the time.
    options.linear_solver_type = ceres::CGNR;
    options.preconditioner_type = ceres::JACOBI;
  }
  options.max_num_iterations = 100;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(options, problem_.get(), &summary);
  SolveReport report;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report.iterations = int(summary.iterations.size()) - 1;
  report.converged = summary.termination_type == ceres::CONVERGENCE;
  return report;
}

void CoarseSolver::solve_rest() {
  x_ = input_x_;
  run(true);
  rest_x_ = x_;
  for (size_t r = 0; r < rest_normal_.size(); ++r)
    plane_of(int(r), rest_x_, rest_normal_[r], rest_centroid_[r]);
  rest_dirty_ = false;
}

SolveReport CoarseSolver::solve() {
  bool was_rest = false;
  if (rest_dirty_) {
    solve_rest();
    was_rest = true;
  }
  SolveReport report;
  double total_weight = 0;
  for (size_t p = 0; p < border_scale_.size(); ++p) total_weight += border_scale_[p];
  // With nothing to exaggerate, the rest state is the answer (the scan comes back exactly) --
  // unless the Lanteri constraints have planarization to make up for.
  bool planarized = false;
  for (double mu : region_mu_) planarized |= mu > 0.0;
  const bool lanteri_active = weights_.lanteri && !constraints_.empty() && planarized;
  if ((weights_.exaggeration == 0.0 || total_weight == 0.0) && !lanteri_active) {
    x_ = rest_x_;
    apply_weights(false);
    report.skipped = true;
    report.converged = true;
  } else {
    if (was_rest) x_ = rest_x_;
    report = run(false);
  }
  report.terms = evaluate_terms();
  report.total = 0;
  for (const auto& [name, value] : report.terms) report.total += value;
  return report;
}

std::map<std::string, double> CoarseSolver::evaluate_terms() {
  std::map<std::string, double> terms;
  for (const auto& [name, blocks] : term_blocks_) {
    double total = 0;
    for (auto id : blocks) {
      double cost = 0;
      problem_->EvaluateResidualBlock(id, false, &cost, nullptr, nullptr);
      total += cost;
    }
    if (name == "dihedral")  // report lambda_d sum w n_i . n_j, the paper's form
      for (double w : w_dihedral_) total -= w;
    terms[name] = total;
  }
  return terms;
}

namespace {
MatrixX3d as_matrix(const std::vector<double>& x) {
  MatrixX3d m(Eigen::Index(x.size() / 3), 3);
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (int k = 0; k < 3; ++k) m(i, k) = x[size_t(3 * i + k)];
  return m;
}
}  // namespace

MatrixX3d CoarseSolver::input_anchors() const { return as_matrix(input_x_); }
MatrixX3d CoarseSolver::rest_anchors() const { return as_matrix(rest_x_); }
MatrixX3d CoarseSolver::current_anchors() const { return as_matrix(x_); }

void CoarseSolver::current_planes(std::vector<Vec3>& normals, std::vector<Vec3>& centroids) const {
  normals.resize(rest_normal_.size());
  centroids.resize(rest_normal_.size());
  for (size_t r = 0; r < normals.size(); ++r) plane_of(int(r), x_, normals[r], centroids[r]);
}

std::vector<Vec3> CoarseSolver::current_normals() const {
  std::vector<Vec3> n, c;
  current_planes(n, c);
  return n;
}

std::vector<Vec3> CoarseSolver::current_centroids() const {
  std::vector<Vec3> n, c;
  current_planes(n, c);
  return c;
}

int CoarseSolver::solved_anchor_count() const {
  int n = 0;
  for (char f : abs_.anchor_fixed) n += !f;
  return n;
}

}  // namespace lanteri
