#include "transfer/skinning_pyramid.h"

#include <omp.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <queue>

#include "transfer/harmonic.h"

namespace lanteri {

namespace {

// Entries (vertex, weight) of one domain at one level.
struct Entry {
  int vertex;
  float weight;
};

// Standard deviations of the widest level's blend the band reaches (see band_radius).
constexpr double kBandSigmas = 3.0;

// Domain d's share of vertex v's faces (level 0).
float domain_share(const SurfaceTopology& topo, const std::vector<int>& labels, int K, int d,
                   int v) {
  const int b = topo.vertex_face_offsets[size_t(v)], e = topo.vertex_face_offsets[size_t(v) + 1];
  int mine = 0;
  for (int i = b; i < e; ++i) {
    const int l = labels[size_t(topo.vertex_faces[size_t(i)])];
    mine += (l < 0 ? K : l) == d;
  }
  return e > b ? float(mine) / float(e - b) : 0.0f;
}

// The vertices within `radius` (in units of `unit`, along the mesh's edges) of a domain's border
// vertices (share strictly below 1), both into and out of the domain, nearest first: Dijkstra, so
// every level's band is a prefix. `local_of` (-1 outside) gets each one's index, `distance` its
// distance.
struct Band {
  std::vector<int> vertices;
  std::vector<double> distance;  // ascending
};

template <typename Share>
Band border_band(const MatrixX3d& V, double unit, const SurfaceTopology& topo,
                 const std::vector<int>& verts, const Share& share, double radius,
                 std::vector<int>& local_of, std::vector<double>& distance) {
  Band band;
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int v : verts)
    if (share(v) < 1.0f) {
      distance[size_t(v)] = 0.0;
      queue.push({0.0, v});
    }
  while (!queue.empty()) {
    const auto [dv, v] = queue.top();
    queue.pop();
    if (local_of[size_t(v)] >= 0 || dv > distance[size_t(v)]) continue;
    local_of[size_t(v)] = int(band.vertices.size());
    band.vertices.push_back(v);
    band.distance.push_back(dv);
    for (int j = topo.vertex_vertex_offsets[size_t(v)];
         j < topo.vertex_vertex_offsets[size_t(v) + 1]; ++j) {
      const int u = topo.vertex_vertices[size_t(j)];
      if (local_of[size_t(u)] >= 0) continue;
      const double du = dv + (V.row(v) - V.row(u)).norm() / unit;
      if (du <= radius && (distance[size_t(u)] < 0 || du < distance[size_t(u)])) {
        distance[size_t(u)] = du;
        queue.push({du, u});
      }
    }
  }
  return band;
}

// Per face, its three half cotangents clamped at 0 (half_cotangents: corner k's weight of the edge
// F(f, k) - F(f, k + 1)), computed once for every domain's band.
using FaceCotangents = std::vector<std::array<float, 3>>;
FaceCotangents face_cotangents(const MatrixX3d& V, const MatrixX3i& F) {
  FaceCotangents cot(size_t(F.rows()));
#pragma omp parallel for schedule(static)
  for (int f = 0; f < int(F.rows()); ++f) {
    const auto w = half_cotangents(V, F, f);  // free of units
    for (int k = 0; k < 3; ++k) cot[size_t(f)][size_t(k)] = float(std::max(0.0, w[size_t(k)]));
  }
  return cot;
}

// Heat diffusion of one domain's weights inside its band, by implicit steps
// (M + dt L) x' = M x with M the lumped (barycentric) mass and L the cotangent Laplacian, its
// weights clamped at 0 so that weights stay within [0, 1] (a maximum principle). Metric, unlike
// Jacobi sweeps: a sweep spreads by one ring, so where a scan's triangles are small (eyelids,
// nostrils, lips) the blend was that much narrower, and sheared the thin triangles there until
// they folded. Vertices past the band, or past a step's prefix of it, hold their values.
class BandDiffusion {
 public:
  template <typename Share>
  // Masses in units of unit^2 (the face areas given), so that times are too.
  BandDiffusion(const MatrixX3i& F, const FaceCotangents& cotangents, const Eigen::VectorXd& area,
                double unit, const SurfaceTopology& topo, const Band& band,
                const std::vector<int>& local_of, const Share& share)
      : n_(int(band.vertices.size())), x_(n_), mass_(n_), held_(n_) {
    mass_.setZero();
    held_.setZero();
    std::vector<Eigen::Triplet<float>> cot;
    Eigen::VectorXf degree = Eigen::VectorXf::Zero(n_);
    for (int i = 0; i < n_; ++i) {
      const int v = band.vertices[size_t(i)];
      x_[i] = share(v);
      for (int a = topo.vertex_face_offsets[size_t(v)]; a < topo.vertex_face_offsets[size_t(v) + 1];
           ++a) {
        const int f = topo.vertex_faces[size_t(a)];
        mass_[i] += float(area[f] / (3.0 * unit * unit));
        for (int k = 0; k < 3; ++k) {
          const int p = F(f, k), q = F(f, (k + 1) % 3);
          const float c = cotangents[size_t(f)][size_t(k)];
          if ((p != v && q != v) || c == 0.0f) continue;
          const int u = p == v ? q : p;
          degree[i] += c;
          if (local_of[size_t(u)] >= 0)
            cot.push_back({i, local_of[size_t(u)], c});
          else
            held_[i] += c * share(u);  // outside the band: the level-0 value, 0 or 1
        }
      }
    }
    // A vertex with no area (degenerate faces only) keeps a trace of mass, so it follows its
    // neighbours instead of making the system singular.
    const float floor = 1e-6f * std::max(n_ ? mass_.mean() : 0.0f, 1e-30f);
    mass_ = mass_.cwiseMax(floor);
    // Explicit zeros on the diagonal, so that a step's matrix can add to its diagonal in place.
    for (int i = 0; i < n_; ++i) cot.push_back({i, i, 0.0f});
    adjacency_.resize(n_, n_);
    adjacency_.setFromTriplets(cot.begin(), cot.end());
    degree_ = degree;
  }

  // One implicit step of time dt over the band's first m vertices.
  void step(double dt, int m) {
    if (m <= 0) return;
    const float t = float(dt);
    const Eigen::SparseMatrix<float, Eigen::RowMajor> inner = adjacency_.topLeftCorner(m, m);
    Eigen::SparseMatrix<float, Eigen::RowMajor> A = -t * inner;
    A.diagonal() += mass_.head(m) + t * degree_.head(m);
    Eigen::VectorXf rhs = mass_.head(m).cwiseProduct(x_.head(m)) + t * held_.head(m);
    if (m < n_) rhs += t * (adjacency_.topRightCorner(m, n_ - m) * x_.tail(n_ - m));
    Eigen::ConjugateGradient<Eigen::SparseMatrix<float, Eigen::RowMajor>,
                             Eigen::Lower | Eigen::Upper>
        cg(A);
    cg.setTolerance(kTolerance);
    const Eigen::VectorXf guess = x_.head(m);
    x_.head(m) = cg.solveWithGuess(rhs, guess).cwiseMax(0.0f).cwiseMin(1.0f);
  }
  float weight(int i) const { return x_[i]; }

 private:
  // Relative residual |r| / |b|: it leaves the weights a few 1e-3 from the exact step (a smooth
  // error; a model of a straight border gives 2-4e-3). 1e-4 cost about 40 % more set-up at 375k,
  // and 1e-3 (with 3.5 sigmas) opened bench/bench_look.py's planes by the same angles within
  // 0.04 degree.
  static constexpr float kTolerance = 2e-3f;
  int n_;
  Eigen::VectorXf x_, mass_, held_, degree_;
  Eigen::SparseMatrix<float, Eigen::RowMajor> adjacency_;
};

// Drops from level w each vertex whose weights are level 0's single region at weight 1 (a vertex
// farther from every border than the level's blend reaches): most of a narrow level's vertices,
// whose entries (and the 4 bytes each costs) level 0 already holds.
void drop_level_zero_copies(const SparseWeights& zero, SparseWeights& w) {
  const size_t nV = w.offsets.size() - 1;
  uint32_t kept = 0;
  uint32_t begin = 0;
  for (size_t v = 0; v < nV; ++v) {
    const uint32_t end = w.offsets[v + 1];
    const bool copy = end - begin == 1 && w.weight[begin] == uint16_t(SparseWeights::kScale) &&
                      zero.offsets[v + 1] - zero.offsets[v] == 1 &&
                      zero.region[zero.offsets[v]] == w.region[begin];
    if (!copy)
      for (uint32_t i = begin; i < end; ++i, ++kept) {
        w.region[kept] = w.region[i];
        w.weight[kept] = w.weight[i];
      }
    begin = end;
    w.offsets[v + 1] = kept;
  }
  w.region.resize(kept);
  w.weight.resize(kept);
  w.region.shrink_to_fit();
  w.weight.shrink_to_fit();
}

}  // namespace

SkinningPyramid::SkinningPyramid(const MatrixX3d& V, const MatrixX3i& F,
                                 const SurfaceTopology& topo, const std::vector<int>& labels, int K,
                                 const PyramidOptions& options, const ProgressStage& progress)
    : K_(K) {
  const int nV = int(V.rows());
  const int L = std::max(1, options.levels);
  // Level l diffuses as long as n_l Jacobi sweeps would on a regular mesh of the mean edge h: its
  // blend is sqrt(n_l) edges wide, so a blend of width w takes (w / h)^2 sweeps' worth. Levels
  // double n from 1 up to the cap; each level's width is sqrt(n_l / n_default) default widths.
  const FaceGeometry geom = face_geometry(V, F);
  const FaceCotangents cotangents = face_cotangents(V, F);
  double edge_sum = 0;
  for (const auto& e : topo.edges) edge_sum += (V.row(e[0]) - V.row(e[1])).norm();
  const double mean_edge = topo.edges.empty() ? 1.0 : edge_sum / double(topo.edges.size());
  const double width = options.default_width * std::sqrt(geom.area.sum());
  const double n_default = std::max(1.0, std::pow(width / std::max(mean_edge, 1e-300), 2));
  // The first level sits a quarter of the default width in (or at one sweep).
  const int n1 = std::max(1, int(std::lround(n_default / 16)));
  iterations_.assign(1, 0);
  level_width_.assign(1, 0.0f);
  for (int l = 1; l < L; ++l) {
    const int n = std::min(options.max_iterations, n1 << (l - 1));
    if (n <= iterations_.back()) break;  // capped: no wider level
    iterations_.push_back(n);
    level_width_.push_back(float(std::sqrt(double(n) / n_default)));
  }
  const int levels_used = int(iterations_.size());

  // Which domains (regions, and K = outside) each vertex's faces belong to, and how much.
  const int D = K + 1;
  std::vector<std::vector<int>> domain_vertices(static_cast<size_t>(D));
  {
    std::vector<int> last(size_t(D), -1);
    for (int v = 0; v < nV; ++v)
      for (int i = topo.vertex_face_offsets[size_t(v)]; i < topo.vertex_face_offsets[size_t(v) + 1];
           ++i) {
        const int l = labels[size_t(topo.vertex_faces[size_t(i)])];
        const int d = l < 0 ? K : l;
        if (last[size_t(d)] != v) {
          last[size_t(d)] = v;
          domain_vertices[size_t(d)].push_back(v);
        }
      }
  }
  // Entries (vertex, weight) per level per domain, filled in parallel over domains.
  std::vector<std::vector<std::vector<Entry>>> entries(
      static_cast<size_t>(levels_used), std::vector<std::vector<Entry>>(static_cast<size_t>(D)));
  // Level l diffuses for time t_l = n_l h^2 / 4 (h the mean edge): what n_l Jacobi sweeps do on a
  // regular mesh of edge h. Distances, masses and times are in units of h, so the scan's units
  // cannot change the weights.
  const double unit = std::max(mean_edge, 1e-300);
  auto diffusion_time = [&](int l) { return 0.25 * double(iterations_[size_t(l)]); };
  // Each domain's solve stays within kBandSigmas standard deviations sqrt(2 t) of the widest level
  // of its border (along the edges, which is at least the distance on the surface). Implicit steps
  // leave exponential tails, so the weight there is still 2-3e-3, which the band's edge cuts: on a
  // head at lambda_d 2.3 that step is about 0.02 mm; 4 sigmas would cost a third more set-up.
  auto band_radius = [&](int l) { return kBandSigmas * std::sqrt(2.0 * diffusion_time(l)) + 2.0; };
  ParallelProgress steps(progress, D);
#pragma omp parallel
  {
    std::vector<int> local_of(size_t(nV), -1);
    std::vector<double> distance(size_t(nV), -1.0);
#pragma omp for schedule(dynamic, 1)
    for (int d = 0; d < D; ++d) {
      const auto& verts = domain_vertices[size_t(d)];
      if (!steps.step() || verts.empty()) continue;
      auto share = [&](int v) { return domain_share(topo, labels, K, d, v); };
      for (int v : verts) entries[0][size_t(d)].push_back({v, share(v)});
      const Band band = border_band(V, unit, topo, verts, share, band_radius(levels_used - 1),
                                    local_of, distance);
      BandDiffusion diffusion(F, cotangents, geom.area, unit, topo, band, local_of, share);
      for (int l = 1; l < levels_used && steps.poll(); ++l) {
        const int m =
            int(std::upper_bound(band.distance.begin(), band.distance.end(), band_radius(l)) -
                band.distance.begin());
        diffusion.step(diffusion_time(l) - diffusion_time(l - 1), m);
        // Record: the band, plus domain vertices it never reached (weight 1).
        auto& out = entries[size_t(l)][size_t(d)];
        for (size_t i = 0; i < band.vertices.size(); ++i) {
          const float w = diffusion.weight(int(i));
          if (w >= options.drop_below) out.push_back({band.vertices[i], w});
        }
        for (int v : verts)
          if (local_of[size_t(v)] < 0) out.push_back({v, 1.0f});
      }
      for (int v : band.vertices) {
        local_of[size_t(v)] = -1;
        distance[size_t(v)] = -1.0;
      }
    }
  }
  steps.finish();
  // Assemble each level's CSR and renormalize what the drop removed.
  levels_.resize(size_t(levels_used));
  for (int l = 0; l < levels_used; ++l) {
    SparseWeights& w = levels_[size_t(l)];
    w.offsets.assign(size_t(nV) + 1, 0);
    for (int d = 0; d < D; ++d)
      for (const auto& e : entries[size_t(l)][size_t(d)]) ++w.offsets[size_t(e.vertex) + 1];
    // Loose vertices get the outside weight 1 (they never move).
    for (int v = 0; v < nV; ++v)
      if (topo.vertex_face_offsets[size_t(v)] == topo.vertex_face_offsets[size_t(v) + 1])
        ++w.offsets[size_t(v) + 1];
    std::partial_sum(w.offsets.begin(), w.offsets.end(), w.offsets.begin());
    w.region.resize(w.offsets.back());
    w.weight.resize(w.offsets.back());
    std::vector<float> value(w.offsets.back());
    std::vector<uint32_t> cursor(w.offsets.begin(), w.offsets.end() - 1);
    for (int d = 0; d < D; ++d) {
      for (const auto& e : entries[size_t(l)][size_t(d)]) {
        const uint32_t at = cursor[size_t(e.vertex)]++;
        w.region[at] = uint16_t(d);
        value[at] = e.weight;
      }
      std::vector<Entry>().swap(entries[size_t(l)][size_t(d)]);
    }
    for (int v = 0; v < nV; ++v) {
      if (topo.vertex_face_offsets[size_t(v)] == topo.vertex_face_offsets[size_t(v) + 1]) {
        const uint32_t at = cursor[size_t(v)]++;
        w.region[at] = uint16_t(K);
        value[at] = 1.0f;
      }
      float sum = 0;
      for (uint32_t i = w.offsets[size_t(v)]; i < w.offsets[size_t(v) + 1]; ++i) sum += value[i];
      for (uint32_t i = w.offsets[size_t(v)]; i < w.offsets[size_t(v) + 1]; ++i)
        w.weight[i] = uint16_t(std::lround(sum > 0 ? value[i] / sum * SparseWeights::kScale : 0));
    }
    if (l > 0) drop_level_zero_copies(levels_[0], w);
  }
}

size_t SkinningPyramid::bytes() const {
  size_t b = 0;
  for (const auto& l : levels_) b += l.bytes();
  return b;
}

void SkinningPyramid::interpolate_vertex(int v, float s, BlendWeights& out) const {
  const int L = levels();
  s = std::clamp(s, 0.0f, level_width_.back());
  int l0 =
      int(std::upper_bound(level_width_.begin(), level_width_.end(), s) - level_width_.begin()) - 1;
  l0 = std::clamp(l0, 0, L - 1);
  const int l1 = std::min(l0 + 1, L - 1);
  const float t = l1 == l0 ? 0.0f
                           : (s - level_width_[size_t(l0)]) /
                                 (level_width_[size_t(l1)] - level_width_[size_t(l0)]);
  constexpr int S = BlendWeights::kSlots;
  // Merge the two levels' lists (each a handful of regions).
  uint16_t reg[32];
  float wt[32];
  int n = 0;
  auto add = [&](int level, float factor) {
    const SparseWeights& w = stored_level(level, v);
    for (uint32_t i = w.offsets[size_t(v)]; i < w.offsets[size_t(v) + 1]; ++i) {
      int k = 0;
      while (k < n && reg[k] != w.region[i]) ++k;
      if (k == n) {
        if (n == 32) continue;
        reg[n] = w.region[i];
        wt[n++] = 0.0f;
      }
      wt[k] += factor * w.weight_of(i);
    }
  };
  add(l0, 1.0f - t);
  if (t > 0 && l1 != l0) add(l1, t);
  // Keep the S largest, less the next one: a plain cut jumps where a fifth region overtakes the
  // fourth, and on the face template's small planes (the philtrum between the nose wings and the
  // upper lip) five overlap, so the jump folded triangles (32 on an ICT head with `sculpted`).
  for (int a = 0; a < std::min(n, S + 1); ++a) {
    int best = a;
    for (int b = a + 1; b < n; ++b)
      if (wt[b] > wt[best]) best = b;
    std::swap(wt[a], wt[best]);
    std::swap(reg[a], reg[best]);
  }
  const float next = n > S ? wt[S] : 0.0f;
  float sum = 0;
  for (int a = 0; a < std::min(n, S); ++a) sum += wt[a] - next;
  if (sum > 0) {
    for (int a = 0; a < std::min(n, S); ++a) wt[a] -= next;
  } else {  // S + 1 equal weights: a plain cut
    sum = 0;
    for (int a = 0; a < std::min(n, S); ++a) sum += wt[a];
  }
  // Quantized so that the slots sum to exactly 1: the rounding goes to the largest slot.
  int total = 0;
  for (int a = 0; a < S; ++a) {
    const size_t at = size_t(v) * S + size_t(a);
    const bool used = a < n && sum > 0;
    out.region[at] = used ? reg[a] : uint16_t(K_);
    out.weight[at] = used ? uint16_t(std::lround(wt[a] / sum * SparseWeights::kScale)) : 0;
    total += out.weight[at];
  }
  if (sum > 0)
    out.weight[size_t(v) * S] =
        uint16_t(int(out.weight[size_t(v) * S]) + int(SparseWeights::kScale) - total);
}

void SkinningPyramid::interpolate(const std::vector<float>& s, BlendWeights& out) const {
  const int nV = int(s.size());
  out.region.resize(size_t(nV) * BlendWeights::kSlots);
  out.weight.resize(size_t(nV) * BlendWeights::kSlots);
#pragma omp parallel for schedule(static)
  for (int v = 0; v < nV; ++v) interpolate_vertex(v, s[size_t(v)], out);
}

void SkinningPyramid::interpolate(const std::vector<float>& s, const std::vector<int>& vertices,
                                  BlendWeights& out) const {
  const int n = int(vertices.size());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i)
    interpolate_vertex(vertices[size_t(i)], s[size_t(vertices[size_t(i)])], out);
}

}  // namespace lanteri
