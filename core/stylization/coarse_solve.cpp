#include "stylization/coarse_solve.h"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <set>
#include <stdexcept>

#include "stylization/coarse_jacobians.h"

namespace lanteri {
namespace {
// The rows of the 3A coordinates x for the listed anchors.
std::vector<Vec3> anchor_rows(const std::vector<int>& anchors, const std::vector<double>& x) {
  std::vector<Vec3> out;
  for (int a : anchors)
    out.emplace_back(x[size_t(3 * a)], x[size_t(3 * a + 1)], x[size_t(3 * a + 2)]);
  return out;
}
// The dihedral term lowers n_i . n_j without bound short of n_i = -n_j: across a fold (a
// nostril, an ear, the lips' inner edge) where the planes already meet at over 90 degrees,
// exaggerating closes the fold onto itself and flips the dense triangles in it. The weight fades
// from full at 90 degrees between the normals to zero at 150.
double fold_guard(const Abstraction& abs, int i, int j) {
  const double c = abs.plane_normal.row(i).dot(abs.plane_normal.row(j));
  const double angle = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
  return std::clamp((150.0 - angle) / 60.0, 0.0, 1.0);
}

// A sliver region (a thin strip, a nostril's inside) has a plane its anchors barely fix: the
// dihedral term spins it and folds the dense mesh around it, and so does a speck of a region (an
// ear's fold). Its pair weights fade with its compactness 4 pi A / P^2 (1 for a disc) below 0.6
// and with its area below a fifth of the mean region's. P is the perimeter of its coarse loop (the
// chords between its anchors): the dense border zig-zags along triangle edges and noise, so its
// length grows with the resolution (1.5x the chords at 30k vertices, 2.3x at 375k), and a guard on
// it faded a 375k scan's regions, and their anchor correction, that the same scan at 30k kept.
}  // namespace

std::vector<double> sliver_guard(const Abstraction& abs) {
  constexpr double kCompact = 0.6;
  const auto& g = abs.graph;
  std::vector<double> guard(size_t(g.region_count), 1.0);
  double mean_area = 0;
  for (double a : g.region_area) mean_area += a;
  mean_area /= double(std::max<size_t>(1, g.region_area.size()));
  for (size_t r = 0; r < guard.size(); ++r) {
    double perimeter = 0;
    for (const auto& e : abs.region_loop_edges[r])
      perimeter += (abs.anchor_position.row(e[0]) - abs.anchor_position.row(e[1])).norm();
    if (perimeter > 0)
      guard[r] =
          std::clamp(4.0 * M_PI * g.region_area[r] / (perimeter * perimeter) / kCompact, 0.0, 1.0);
    if (mean_area > 0) guard[r] *= std::clamp(g.region_area[r] / (0.2 * mean_area), 0.0, 1.0);
  }
  return guard;
}

double dihedral_gain(double exaggeration) {
  const double x = std::clamp(exaggeration, 0.0, 0.999 * kDihedralLimit);
  return kDihedralGain * x / (1.0 - x / kDihedralLimit);
}

CoarseSolver::CoarseSolver(const Abstraction& abstraction,
                           std::vector<LanteriConstraint> constraints,
                           std::vector<std::vector<int>> corrected)
    : abs_(abstraction), constraints_(std::move(constraints)), corrected_(std::move(corrected)) {
  const int K = abs_.graph.region_count;
  if (corrected_.empty()) corrected_ = abs_.region_anchors;
  if (corrected_.size() != size_t(K))
    throw std::invalid_argument("CoarseSolver: one list of corrected anchors per region");
  for (int r = 0; r < K; ++r) {
    const auto& own = abs_.region_anchors[size_t(r)];
    const auto& all = corrected_[size_t(r)];
    if (all.size() < own.size() || !std::equal(own.begin(), own.end(), all.begin()))
      throw std::invalid_argument("CoarseSolver: a region's corrected anchors start with its own");
  }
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
  const std::vector<double> slivers = sliver_guard(abs_);
  for (size_t p = 0; p < adj.size(); ++p)
    border_length_w_[p] = (mean_len > 0 ? adj[p].length / mean_len : 1.0) *
                          fold_guard(abs_, adj[p].i, adj[p].j) *
                          std::min(slivers[size_t(adj[p].i)], slivers[size_t(adj[p].j)]);
  region_planarity_.assign(size_t(K), 1.0);
  region_mu_.assign(size_t(K), 0.0);
  correction_share_.assign(constraints_.size(), {1.0, 1.0});
  region_active_.assign(size_t(K), 0);
  std::vector<int> triangles(size_t(K), 0);
  for (int r : abs_.triangle_region) ++triangles[size_t(r)];
  for (int r = 0; r < K; ++r)
    region_active_[size_t(r)] = !abs_.region_loop_edges[size_t(r)].empty() &&
                                triangles[size_t(r)] && !abs_.plane_normal.row(r).isZero();
  rest_normal_.assign(size_t(K), Vec3::UnitZ());
  rest_centroid_.assign(size_t(K), Vec3::Zero());
  for (int r = 0; r < K; ++r) {
    const double span = plane_of(r, x_, rest_normal_[size_t(r)], rest_centroid_[size_t(r)]);
    // A region whose anchors all lie on one line (a lone sliver face) has no plane to turn.
    if (span < 0.5) region_active_[size_t(r)] = 0;
  }
  w_dihedral_.assign(adj.size(), 0.0);
  w_planarity_.assign(size_t(K), 0.0);
  w_turn_.assign(size_t(K), 0.0);
  quadrature_weights();
  rest_cosines();
  fit_rest_anchors();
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

double CoarseSolver::plane_of(int region, const std::vector<double>& x, Vec3& n, Vec3& c) const {
  if (abs_.region_loop_edges[size_t(region)].empty()) {
    n = abs_.plane_normal.row(region);
    c = abs_.plane_centroid.row(region);
    return 1.0;
  }
  std::map<int, int> local;
  std::vector<const double*> blocks;
  const RegionShape s = region_shape(abs_, region, block_indexer(local, blocks, x));
  double nn[3], cc[3], area;
  region_normal(s, blocks.data(), eps2_, nn);
  region_centroid_area(s, blocks.data(), eps2_, cc, &area);
  const Vec3 loop(nn[0], nn[1], nn[2]);  // |loop| < 1 by the eps2 it adds: about 0 for a line
  n = loop.normalized();
  c = Vec3(cc[0], cc[1], cc[2]);
  return loop.norm();
}

void CoarseSolver::quadrature_weights() {
  // The paper sums E_vertex (and the planarity and edge terms) over anchors and edges, while
  // E_style sums over region pairs with weights normalized to a mean of 1: a region's stiffness
  // then grows with the square of its anchor count, so the same lambda_d moves a finely anchored
  // abstraction 10x less. Each anchor instead counts by its share of the coarse border length,
  // in units of L, the mean border length per pair: the regularization sums to ~#pairs whatever
  // the anchor count, like E_style, and L makes it free of units and mesh resolution.
  const int A = anchor_count();
  const int K = abs_.graph.region_count;
  anchor_length_.assign(size_t(A), 0.0);
  std::set<std::pair<int, int>> pairs;
  double total = 0;
  for (const auto& e : abs_.edges) {
    const double len = (abs_.anchor_position.row(e.a) - abs_.anchor_position.row(e.b)).norm();
    anchor_length_[size_t(e.a)] += 0.5 * len;
    anchor_length_[size_t(e.b)] += 0.5 * len;
    pairs.insert({std::min(e.region, e.other), std::max(e.region, e.other)});
    total += len;
  }
  length_scale_ = pairs.empty() || !(total > 0) ? mean_edge_ : total / double(pairs.size());
  // An anchor between two short coarse edges would be held by almost nothing and slide freely
  // along the flat directions of the energy: each counts at least a quarter of the mean share.
  const double floor = A ? 0.25 * total / A : 0.0;
  for (double& l : anchor_length_) l = std::max(l, floor);
  region_anchor_length_.assign(size_t(K), {});
  for (int r = 0; r < K; ++r) {
    std::map<int, double> share;
    for (const auto& e : abs_.region_loop_edges[size_t(r)]) {
      const double len = (abs_.anchor_position.row(e[0]) - abs_.anchor_position.row(e[1])).norm();
      share[e[0]] += 0.5 * len;
      share[e[1]] += 0.5 * len;
    }
    for (int a : abs_.region_anchors[size_t(r)])
      region_anchor_length_[size_t(r)].push_back(share[a]);
  }
}

void CoarseSolver::rest_cosines() {
  const auto& adj = abs_.graph.adjacency;
  rest_cosine_.resize(adj.size());
  stabilizer_.resize(adj.size());
  for (size_t p = 0; p < adj.size(); ++p) {
    rest_cosine_[p] = rest_normal_[size_t(adj[p].i)].dot(rest_normal_[size_t(adj[p].j)]);
    const double drop =
        std::min(kPairDrop, kPairDropPerRest * (1.0 - rest_cosine_[p]) + kPairDropFloor);
    stabilizer_[p] = 0.5 / drop;
  }
}

void CoarseSolver::fit_rest_anchors() {
  ++fits_version_;
  const int K = abs_.graph.region_count;
  fits_.assign(size_t(K), AnchorFit{});
  for (int r = 0; r < K; ++r) {
    const auto& anchors = corrected_[size_t(r)];
    fits_[size_t(r)] = anchor_fit(anchor_rows(anchors, rest_x_), anchor_rows(anchors, input_x_),
                                  region_anchor_length_[size_t(r)], rest_normal_[size_t(r)],
                                  rest_centroid_[size_t(r)]);
  }
}

Affine CoarseSolver::region_transform(int r, double mu, const Vec3& plane_n,
                                      const Vec3& plane_c) const {
  Vec3 n1, c1;
  plane_of(r, x_, n1, c1);
  return fitted_region_transform(fits_[size_t(r)], anchor_rows(corrected_[size_t(r)], x_), n1, c1,
                                 mu, plane_n, plane_c);
}

MatrixX3d CoarseSolver::region_residuals(int r) const {
  Vec3 n1, c1;
  plane_of(r, x_, n1, c1);
  return anchor_residuals(fits_[size_t(r)], anchor_rows(corrected_[size_t(r)], x_), n1, c1);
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
                                   shape_for(pair.j, local, blocks),
                                   &w_dihedral_[p],
                                   eps2_,
                                   &rest_cosine_[p],
                                   &stabilizer_[p]};
    term_blocks_["dihedral"].push_back(P.AddResidualBlock(
        new DihedralExaggerationCost(std::move(f), int(blocks.size())), nullptr, blocks));
  }
  for (int r = 0; r < K; ++r) {
    if (!region_active_[size_t(r)]) continue;
    std::map<int, int> local;
    std::vector<double*> blocks;
    RegionShape s = shape_for(r, local, blocks);
    const int nb = int(blocks.size());
    std::vector<double> quadrature;
    for (int a : abs_.region_anchors[size_t(r)])
      quadrature.push_back(anchor_length_[size_t(a)] / length_scale_);
    term_blocks_["planarity"].push_back(P.AddResidualBlock(
        new PlanarityCost(PlanarityResidual{s, &w_planarity_[size_t(r)], eps2_, quadrature}, nb),
        nullptr, blocks));
    double c[3], rest_area;
    std::vector<const double*> cblocks(blocks.begin(), blocks.end());
    region_centroid_area(s, cblocks.data(), eps2_, c, &rest_area);
    term_blocks_["area"].push_back(P.AddResidualBlock(
        new AreaRatioCost(AreaRatioResidual{s, rest_area, &w_area_, eps2_}, nb), nullptr, blocks));
    double n0[3];
    region_normal(s, cblocks.data(), eps2_, n0);
    NormalResidual normal{s, {n0[0], n0[1], n0[2]}, &w_normal_, eps2_};
    normal.turn_rest = rest_normal_[size_t(r)].data();
    normal.turn_weight = &w_turn_[size_t(r)];
    term_blocks_["normal"].push_back(
        P.AddResidualBlock(new NormalCost(std::move(normal), nb), nullptr, blocks));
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
  add_fold_guards();
  for (int a = 0; a < A; ++a) {
    double* block = &x_[size_t(3 * a)];
    if (!P.HasParameterBlock(block)) continue;
    if (abs_.anchor_fixed[size_t(a)]) {
      P.SetParameterBlockConstant(block);
      continue;
    }
    auto* cost = new ceres::AutoDiffCostFunction<VertexResidual, 3, 3>(new VertexResidual{
        {input_x_[size_t(3 * a)], input_x_[size_t(3 * a + 1)], input_x_[size_t(3 * a + 2)]},
        length_scale_,
        &w_vertex_,
        anchor_length_[size_t(a)] / length_scale_});
    term_blocks_["vertex"].push_back(P.AddResidualBlock(cost, nullptr, block));
  }
  // Lanteri constraints through T(p). A correction may follow an anchor no active region has (the
  // border of a region outside the solve, within another's band): it stays where it is.
  std::vector<double*> unsolved;
  auto transform_for = [&](const LandmarkBlend& blend, std::map<int, int>& local,
                           std::vector<double*>& blocks) {
    LandmarkTransform t;
    t.rest_normal = &rest_normal_;
    t.rest_centroid = &rest_centroid_;
    t.planarize = &region_mu_;
    t.plane_normal = &abs_.plane_normal;
    t.plane_centroid = &abs_.plane_centroid;
    t.fits = &fits_;
    t.fits_version = &fits_version_;
    t.eps2 = eps2_;
    t.blend.point = blend.point;
    for (size_t i = 0; i < blend.regions.size(); ++i) {
      const int r = blend.regions[i];
      if (r < 0 || r >= K || !region_active_[size_t(r)]) continue;  // identity
      t.blend.regions.push_back(r);
      t.blend.weights.push_back(blend.weights[i]);
      t.blend.kappa.push_back(i < blend.kappa.size() ? blend.kappa[i] : std::vector<double>{});
      t.shapes.push_back(shape_for(r, local, blocks));
      // Only the anchors the correction weighs at the point are blocks of the residual (at most
      // AnchorCorrection::kTerms per vertex); the others get -1.
      t.corrected.emplace_back();
      auto index = block_indexer(local, blocks, x_);
      const auto& kappa = t.blend.kappa.back();
      const auto& anchors = corrected_[size_t(r)];
      for (size_t a = 0; a < anchors.size(); ++a) {
        if (a >= kappa.size() || kappa[a] == 0.0) {
          t.corrected.back().push_back(-1);
          continue;
        }
        double* block = &x_[size_t(3 * anchors[a])];
        if (!P.HasParameterBlock(block)) unsolved.push_back(block);
        t.corrected.back().push_back(index(anchors[a]));
      }
    }
    return t;
  };
  for (size_t k = 0; k < constraints_.size(); ++k) {
    const LanteriConstraint& c = constraints_[k];
    std::map<int, int> local;
    std::vector<double*> blocks;
    LandmarkTransform ta = transform_for(c.a, local, blocks);
    ta.correction_share = &correction_share_[k][0];
    LandmarkTransform tb;
    if (c.kind != LanteriKind::Absolute) {
      tb = transform_for(c.b, local, blocks);
      tb.correction_share = &correction_share_[k][1];
      if ((c.a.point - c.b.point).norm() <= 0) continue;
    }
    if (blocks.empty()) continue;
    term_blocks_["lanteri"].push_back(P.AddResidualBlock(
        new LanteriCost(c.kind, ta, tb, length_scale_, &w_lanteri_, int(blocks.size())), nullptr,
        blocks));
  }
  for (double* block : unsolved)
    if (P.HasParameterBlock(block)) P.SetParameterBlockConstant(block);
}

void CoarseSolver::add_fold_guards() {
  auto& P = *problem_;
  auto at = [&](int a) { return &x_[size_t(3 * a)]; };
  // In the problem, and not every anchor fixed.
  auto guarded = [&](std::initializer_list<int> anchors) {
    bool any_free = false;
    for (int a : anchors) {
      if (!P.HasParameterBlock(at(a))) return false;
      any_free = any_free || !abs_.anchor_fixed[size_t(a)];
    }
    return any_free;
  };
  for (const auto& t : abs_.triangles) {
    if (!guarded({t[0], t[1], t[2]})) continue;
    const Vec3 a = abs_.anchor_position.row(t[0]), b = abs_.anchor_position.row(t[1]),
               c = abs_.anchor_position.row(t[2]);
    const Vec3 x = (b - a).cross(c - a);
    if (!(x.squaredNorm() > 0)) continue;
    auto* cost = new TriangleFoldCost(
        TriangleFoldResidual{{x[0], x[1], x[2]}, x.squaredNorm(), kTriangleKept, kFoldGuardWeight});
    term_blocks_["flip_guard"].push_back(
        P.AddResidualBlock(cost, nullptr, at(t[0]), at(t[1]), at(t[2])));
  }
  // The short edges, of the borders and of the triangles, each once.
  std::set<std::pair<int, int>> edges;
  for (const auto& e : abs_.edges) edges.insert(std::minmax(e.a, e.b));
  for (const auto& t : abs_.triangles)
    for (int k = 0; k < 3; ++k) edges.insert(std::minmax(t[size_t(k)], t[size_t(k + 1) % 3]));
  for (const auto& [i, j] : edges) {
    const Vec3 e = abs_.anchor_position.row(i) - abs_.anchor_position.row(j);
    const double length = e.norm();
    if (i == j || !guarded({i, j}) || !(length > 0) || length > kShortEdge * mean_edge_) continue;
    auto* cost =
        new EdgeTurnCost(EdgeTurnResidual{{e[0], e[1], e[2]}, length, kEdgeTurn, kFoldGuardWeight});
    term_blocks_["flip_guard"].push_back(P.AddResidualBlock(cost, nullptr, at(i), at(j)));
  }
}

void CoarseSolver::apply_weights(bool rest) {
  const auto& adj = abs_.graph.adjacency;
  for (size_t p = 0; p < adj.size(); ++p)
    w_dihedral_[p] = rest ? 0.0
                          : exaggeration_scale_ * dihedral_gain(weights_.exaggeration) *
                                border_length_w_[p] * border_scale_[p];
  for (size_t r = 0; r < w_planarity_.size(); ++r)
    // The paper's planarity term is a squared distance, so its weight would depend on the units;
    // dividing by the mean coarse edge length squared (as E_vertex does) makes it scale-free.
    w_planarity_[r] = weights_.planarity * region_planarity_[r] / (length_scale_ * length_scale_);
  w_area_ = weights_.area;
  w_edge_ = weights_.edge;
  w_vertex_ = weights_.vertex;
  w_normal_ = weights_.normal;
  std::fill(w_turn_.begin(), w_turn_.end(), 0.0);
  for (size_t p = 0; p < adj.size(); ++p) {
    if (!region_active_[size_t(adj[p].i)] || !region_active_[size_t(adj[p].j)]) continue;
    w_turn_[size_t(adj[p].i)] += kTurnStabilizer * w_dihedral_[p];
    w_turn_[size_t(adj[p].j)] += kTurnStabilizer * w_dihedral_[p];
  }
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

bool CoarseSolver::set_correction_share(const std::vector<float>& per_vertex, double tolerance) {
  auto at = [&](const LandmarkBlend& b) {
    if (per_vertex.empty() || b.support.empty()) return 1.0;
    double share = 0;
    for (const auto& [v, w] : b.support) share += w * double(per_vertex.at(size_t(v)));
    return share;
  };
  std::vector<std::array<double, 2>> shares(constraints_.size());
  double change = 0;
  for (size_t k = 0; k < constraints_.size(); ++k) {
    shares[k] = {at(constraints_[k].a), at(constraints_[k].b)};
    for (int i = 0; i < 2; ++i)
      change = std::max(change, std::abs(shares[k][size_t(i)] - correction_share_[k][size_t(i)]));
  }
  if (change <= tolerance) return false;
  correction_share_ = shares;
  ++fits_version_;
  return true;
}

void CoarseSolver::set_planarization(const std::vector<double>& mu) {
  if (mu.size() != region_mu_.size())
    throw InputError("internal: one planarization value per region is needed");
  if (mu != region_mu_) ++fits_version_;
  region_mu_ = mu;
}

SolveReport CoarseSolver::run(bool rest, int max_iterations) {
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
    options.eta = 1e-4;
    // An inexact step is enough for LM from a warm start: 15 CG iterations (Ceres' default is
    // 500) take a 30k head's update from 7.7 to 5.6 ms and a planarization change from 48-58 to
    // 32-39 ms; the warm result stays within 3.7e-4 of the bounding-box diagonal of a cold solve
    // (2.7e-4 with 30 iterations), and the look figures (bench_look) at chord 0.2 are unchanged.
    options.max_linear_solver_iterations = 15;
  }
  options.max_num_iterations = rest || cold_ ? kSolveIterations : max_iterations;
  // A drag's capped solve (Stylizer::kInteractiveIterations) starts from the trust region the
  // last warm solve ended with: from Ceres' default (1e4) a Flatten step spent 3-5 of its ~10
  // steps shrinking it again (rejected steps), so 3 capped steps did next to nothing and the drag
  // fell 1.5 % of the diagonal behind (0.07 % with the warm radius). Uncapped solves keep the
  // default: a warm radius on them too took the 30k head at chord 0.1 from lambda_d 1 to 2.3 into
  // its other minimum (9.0 degrees and 2 flips against 7.7 and none, bench_look).
  const bool capped = !rest && !cold_ && max_iterations < kSolveIterations;
  if (capped && warm_radius_ > 0) options.initial_trust_region_radius = warm_radius_;
  // Converge on the cost alone: the gradient and step tolerances are absolute in the mesh's units,
  // so they would stop a scan in mm earlier than the same scan in m.
  options.function_tolerance = rest || cold_ ? 1e-9 : 1e-6;
  options.gradient_tolerance = 0.0;
  options.parameter_tolerance = 0.0;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(options, problem_.get(), &summary);
  SolveReport report;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report.iterations = int(summary.iterations.size()) - 1;
  if (!rest && !summary.iterations.empty())
    warm_radius_ = std::clamp(summary.iterations.back().trust_region_radius, 1e-2, 1e4);
  report.converged = summary.termination_type == ceres::CONVERGENCE;
  return report;
}

void CoarseSolver::solve_rest() {
  x_ = input_x_;
  run(true);
  rest_x_ = x_;
  for (size_t r = 0; r < rest_normal_.size(); ++r)
    plane_of(int(r), rest_x_, rest_normal_[r], rest_centroid_[r]);
  rest_cosines();
  fit_rest_anchors();
  rest_dirty_ = false;
}

void CoarseSolver::set_state(const std::vector<double>& x) {
  if (x.size() != x_.size()) throw std::logic_error("CoarseSolver::set_state: wrong size");
  std::copy(x.begin(), x.end(), x_.begin());  // the problem's parameter blocks point into x_
}

SolveReport CoarseSolver::solve(bool converge, int max_iterations) {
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
    // A solve from rest converges fully (the result must not depend on where it stopped); a
    // warm-started slider update stops at the default tolerance.
    cold_ = was_rest || first_solve_ || converge;
    report = run(false, max_iterations);
    first_solve_ = false;
  }
  report.terms = evaluate_terms();
  report.total = 0;
  for (const auto& [name, value] : report.terms) report.total += value;
  return report;
}

double CoarseSolver::mean_opening() const {
  const std::vector<Vec3> now = current_normals();
  const auto& adj = abs_.graph.adjacency;
  double sum = 0;
  int count = 0;
  for (const auto& pair : adj) {
    const auto i = size_t(pair.i), j = size_t(pair.j);
    if (!region_active_[i] || !region_active_[j]) continue;
    sum +=
        std::abs(angle_between(now[i], now[j]) - angle_between(rest_normal_[i], rest_normal_[j]));
    ++count;
  }
  return count ? sum / count : 0.0;
}

double CoarseSolver::unit_opening() {
  const CoarseWeights kept = weights_;
  const std::vector<double> kept_scale = border_scale_;
  const double kept_factor = exaggeration_scale_;
  CoarseWeights unit;  // the defaults, at lambda_d = 1
  unit.exaggeration = 1.0;
  unit.lanteri = false;
  set_weights(unit);
  std::fill(border_scale_.begin(), border_scale_.end(), 1.0);
  exaggeration_scale_ = 1.0;
  if (rest_dirty_) solve_rest();
  // From rest at a slider update's tolerance: a calibration needs the opening to a few percent,
  // and converging as a solve from rest does (1e-9) made the 375k head's solver set-up 1.3 s
  // at chord 0.1 (0.55 s this way).
  x_ = rest_x_;
  cold_ = false;
  run(false);
  const double opened = mean_opening();
  x_ = rest_x_;
  first_solve_ = true;
  warm_radius_ = 0;
  border_scale_ = kept_scale;
  exaggeration_scale_ = kept_factor;
  set_weights(kept);
  apply_weights(false);
  return opened;
}

void CoarseSolver::set_exaggeration_scale(double scale) {
  exaggeration_scale_ = std::max(0.0, scale);
}

std::map<std::string, double> CoarseSolver::evaluate_terms() {
  std::map<std::string, double> terms;
  for (const auto& [name, blocks] : term_blocks_) {
    double total = 0, stabilizer = 0;
    // The fourth residual of these is a stabilizer (the pair's, the region's turn).
    const bool stabilized = name == "dihedral" || name == "normal";
    for (auto id : blocks) {
      double cost = 0;
      double r[4];
      problem_->EvaluateResidualBlock(id, false, &cost, stabilized ? r : nullptr, nullptr);
      if (stabilized) {
        stabilizer += 0.5 * r[3] * r[3];
        cost -= 0.5 * r[3] * r[3];
      }
      total += cost;
    }
    if (name == "dihedral")  // report lambda_d sum w n_i . n_j, the paper's form
      for (double w : w_dihedral_) total -= w;
    if (stabilized) terms["stabilizer"] += stabilizer;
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
