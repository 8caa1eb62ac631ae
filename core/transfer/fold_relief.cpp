#include "transfer/fold_relief.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "transfer/harmonic.h"

namespace lanteri {

namespace {
constexpr int kBits = 21;  // per axis in a key
constexpr int kCells = 1 << kBits;
}  // namespace

FoldRelief::FoldRelief(const Points& V, float cell) {
  const int nV = int(V.rows());
  if (nV == 0) return;
  origin_ = V.colwise().minCoeff().transpose();
  const float extent = (V.colwise().maxCoeff().transpose() - origin_).maxCoeff();
  cell_ = std::max({cell, extent / float(kCells - 2), 1e-30f});
  std::vector<uint64_t> key_of(static_cast<size_t>(nV));
  for (int v = 0; v < nV; ++v) {
    const Eigen::Vector3i c = cell_of(V.row(v).transpose());
    key_of[size_t(v)] = key(c[0], c[1], c[2]);
  }
  vertices_.resize(size_t(nV));
  std::iota(vertices_.begin(), vertices_.end(), 0u);
  std::stable_sort(vertices_.begin(), vertices_.end(),
                   [&](uint32_t a, uint32_t b) { return key_of[a] < key_of[b]; });
  for (uint32_t i = 0; i < uint32_t(nV); ++i) {
    const uint64_t k = key_of[vertices_[i]];
    if (keys_.empty() || keys_.back() != k) {
      keys_.push_back(k);
      begin_.push_back(i);
    }
  }
  begin_.push_back(uint32_t(nV));
  keys_.shrink_to_fit();
  begin_.shrink_to_fit();
}

uint64_t FoldRelief::key(int x, int y, int z) const {
  return (uint64_t(x) << (2 * kBits)) | (uint64_t(y) << kBits) | uint64_t(z);
}

Eigen::Vector3i FoldRelief::cell_of(const Eigen::Vector3f& p) const {
  Eigen::Vector3i c;
  for (int k = 0; k < 3; ++k) {  // clamped as a float: no int overflow far off, nor from NaN
    const float x = std::floor((p[k] - origin_[k]) / cell_);
    c[k] = x >= 0 ? int(std::min(x, float(kCells - 1))) : 0;
  }
  return c;
}

std::vector<int> FoldRelief::relieve(const Points& V, const BlendWeights& weights, int regions,
                                     const std::vector<Fold>& folds, float reach, float floor,
                                     std::vector<float>& share) const {
  constexpr int S = BlendWeights::kSlots;
  if (!(reach > 0) || folds.empty()) return {};
  // The occupied cells each fold's reach overlaps, grouped by cell: a vertex lies in one cell, so
  // the cells are relieved in parallel, each vertex by its cell's folds in their order.
  std::vector<std::pair<size_t, uint32_t>> touched;  // (cell, fold)
  for (size_t fi = 0; fi < folds.size(); ++fi) {
    const Fold& f = folds[fi];
    const Eigen::Vector3f R = Eigen::Vector3f::Constant(f.radius + reach);
    const Eigen::Vector3i lo = cell_of(f.centre - R), hi = cell_of(f.centre + R);
    for (int x = lo[0]; x <= hi[0]; ++x)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int z = lo[2]; z <= hi[2]; ++z) {
          const uint64_t k = key(x, y, z);
          const auto it = std::lower_bound(keys_.begin(), keys_.end(), k);
          if (it != keys_.end() && *it == k)
            touched.push_back({size_t(it - keys_.begin()), uint32_t(fi)});
        }
  }
  std::sort(touched.begin(), touched.end());
  std::vector<size_t> group;  // where each cell's run in `touched` starts (+ the end)
  for (size_t i = 0; i < touched.size(); ++i)
    if (i == 0 || touched[i].first != touched[i - 1].first) group.push_back(i);
  group.push_back(touched.size());
  const int groups = int(group.size()) - 1;
  std::vector<std::vector<int>> changed(static_cast<size_t>(groups));
#pragma omp parallel for schedule(dynamic, 4)
  for (int g = 0; g < groups; ++g) {
    const size_t c = touched[group[size_t(g)]].first;
    for (uint32_t i = begin_[c]; i < begin_[c + 1]; ++i) {
      const int v = int(vertices_[i]);
      if (share[size_t(v)] == 0.0f) continue;
      const Eigen::Vector3f x = V.row(v).transpose();
      const uint16_t* region = weights.region.data() + size_t(v) * S;
      const uint16_t* weight = weights.weight.data() + size_t(v) * S;
      float factor = 1.0f;
      for (size_t t = group[size_t(g)]; t < group[size_t(g) + 1]; ++t) {
        const Fold& f = folds[touched[t].second];
        const float d = (x - f.centre).norm() - f.radius;
        if (d >= reach) continue;
        float omega = 0, inside = 0;  // v's blend weight of the fold's regions, of any region
        for (int s = 0; s < S; ++s) {
          if (region[s] >= regions) continue;
          inside += float(weight[s]);
          if (std::find(f.regions.begin(), f.regions.end(), region[s]) != f.regions.end())
            omega += float(weight[s]);
        }
        if (omega == 0) continue;
        omega = std::min(1.0f, omega / inside);
        const float u = std::max(d, 0.0f) / reach, h = (1 - u * u) * (1 - u * u);
        factor *= 1.0f - (1.0f - f.share) * h * omega;
      }
      if (factor >= 1.0f) continue;
      const float lowered = share[size_t(v)] * factor;
      share[size_t(v)] = lowered < floor ? 0.0f : lowered;
      changed[size_t(g)].push_back(v);
    }
  }
  std::vector<int> out;
  for (const auto& c : changed) out.insert(out.end(), c.begin(), c.end());
  return out;
}

template <class Fn>
void FoldRelief::near(const Points& V, const Eigen::Vector3f& centre, float radius, Fn&& fn) const {
  const Eigen::Vector3f R = Eigen::Vector3f::Constant(radius);
  const Eigen::Vector3i lo = cell_of(centre - R), hi = cell_of(centre + R);
  for (int x = lo[0]; x <= hi[0]; ++x)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int z = lo[2]; z <= hi[2]; ++z) {
        const uint64_t k = key(x, y, z);
        const auto it = std::lower_bound(keys_.begin(), keys_.end(), k);
        if (it == keys_.end() || *it != k) continue;
        const size_t c = size_t(it - keys_.begin());
        for (uint32_t i = begin_[c]; i < begin_[c + 1]; ++i) {
          const int v = int(vertices_[i]);
          if ((V.row(v).transpose() - centre).squaredNorm() <= radius * radius) fn(v);
        }
      }
}

std::vector<int> FoldRelief::patch(const Points& V, const std::vector<std::array<int, 3>>& faces,
                                   const std::vector<Fold>& folds, float reach,
                                   const std::vector<int>& kept, Points& out) const {
  if (folds.empty() || !(reach > 0)) return {};
  // The vertices near a fold, numbered as found, and how far inside the nearest ball each lies.
  std::vector<int> local(size_t(V.rows()), -1), vertices;
  std::vector<float> depth, amount;  // depth: how far inside its nearest ball; amount: of the patch
  for (const Fold& f : folds) {
    const float radius = f.radius + reach;
    near(V, f.centre, radius, [&](int v) {
      const float distance = (V.row(v).transpose() - f.centre).norm();
      const float u = std::max(distance - f.radius, 0.0f) / reach, h = (1 - u * u) * (1 - u * u);
      if (local[size_t(v)] < 0) {
        local[size_t(v)] = int(vertices.size());
        vertices.push_back(v);
        depth.push_back(-1e30f);
        amount.push_back(0);
      }
      const size_t i = size_t(local[size_t(v)]);
      depth[i] = std::max(depth[i], radius - distance);
      amount[i] = std::max(amount[i], f.depth * h);
    });
  }
  // The watched faces among them, in connected pieces; only the pieces that hold a fold.
  const int n = int(vertices.size());
  std::vector<int> parent(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int i) {
    while (parent[size_t(i)] != i) i = parent[size_t(i)] = parent[size_t(parent[size_t(i)])];
    return i;
  };
  std::vector<std::array<int, 3>> inside;
  for (const auto& t : faces) {
    const std::array<int, 3> l{local[size_t(t[0])], local[size_t(t[1])], local[size_t(t[2])]};
    if (l[0] < 0 || l[1] < 0 || l[2] < 0) continue;
    inside.push_back(l);
    parent[size_t(root(l[1]))] = root(l[0]);
    parent[size_t(root(l[2]))] = root(l[0]);
  }
  std::vector<char> folded(static_cast<size_t>(n), 0);
  for (const Fold& f : folds)
    if (local[size_t(f.corners[0])] >= 0) folded[size_t(root(local[size_t(f.corners[0])]))] = 1;
  std::vector<std::pair<int, int>> edges;
  MatrixX3i F(Eigen::Index(inside.size()), 3);
  int m = 0;
  for (const auto& l : inside) {
    if (!folded[size_t(root(l[0]))]) continue;
    for (int k = 0; k < 3; ++k) {
      F(m, k) = l[size_t(k)];
      edges.push_back(std::minmax(l[size_t(k)], l[size_t(k + 1) % 3]));
    }
    ++m;
  }
  F.conservativeResize(m, 3);
  std::sort(edges.begin(), edges.end());
  // The rim: the corners of the edges one patch face alone has where the ball's surface cuts the
  // mesh (within an edge length and a half of it). Such edges further in border a face that is
  // not watched (a noise needle), or the mesh's own boundary: their corners are solved too (a
  // fold among needles has all its corners on their edges).
  constexpr int kOut = -2, kRim = -1, kInner = -3;
  std::vector<int> row(static_cast<size_t>(n), kOut);
  std::vector<char> rimmed(static_cast<size_t>(n), 0);  // per piece: it has a rim to solve from
  for (size_t i = 0; i < edges.size(); ++i) {
    const auto [a, b] = edges[i];
    const bool single =
        (i == 0 || edges[i] != edges[i - 1]) && (i + 1 == edges.size() || edges[i] != edges[i + 1]);
    const float length = (V.row(vertices[size_t(a)]) - V.row(vertices[size_t(b)])).norm();
    if (single && std::min(depth[size_t(a)], depth[size_t(b)]) < 1.5f * length) {
      row[size_t(a)] = row[size_t(b)] = kRim;
      rimmed[size_t(root(a))] = 1;
    }
  }
  for (int v : kept)
    if (local[size_t(v)] >= 0) row[size_t(local[size_t(v)])] = kRim;
  std::vector<int> moved;
  for (const auto& e : edges)
    for (int v : {e.first, e.second})
      if (row[size_t(v)] == kOut && rimmed[size_t(root(v))]) {
        row[size_t(v)] = kInner;
        moved.push_back(v);
      }
  std::sort(moved.begin(), moved.end());
  moved.erase(std::unique(moved.begin(), moved.end()), moved.end());
  for (size_t i = 0; i < moved.size(); ++i) row[size_t(moved[i])] = int(i);
  if (moved.empty()) return {};
  MatrixX3d X(n, 3);
  for (int v = 0; v < n; ++v) X.row(v) = V.row(vertices[size_t(v)]).cast<double>();
  std::vector<int> all(static_cast<size_t>(m));
  std::iota(all.begin(), all.end(), 0);
  const Eigen::MatrixXd D = harmonic_extension(X, F, all, row, int(moved.size()), 3,
                                               [&](int v, Eigen::Ref<Eigen::RowVectorXd> d) {
                                                 const int g = vertices[size_t(v)];
                                                 d = (out.row(g) - V.row(g)).cast<double>();
                                               });
  for (size_t i = 0; i < moved.size(); ++i) {
    const int g = vertices[size_t(moved[i])];
    const Eigen::RowVector3f patched = V.row(g) + D.row(Eigen::Index(i)).cast<float>();
    out.row(g) += amount[size_t(moved[i])] * (patched - out.row(g));
    moved[i] = g;
  }
  return moved;
}

size_t FoldRelief::bytes() const {
  return keys_.size() * 8 + begin_.size() * 4 + vertices_.size() * 4;
}

}  // namespace lanteri
