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
                                   const std::vector<int>& kept, Points& out,
                                   const std::function<Eigen::RowVector3f(int)>& reference) const {
  if (folds.empty() || !(reach > 0)) return {};
  // The vertices near a fold, numbered as found, and how much of the patch each takes.
  std::vector<int> local(size_t(V.rows()), -1), vertices;
  std::vector<float> amount;
  for (const Fold& f : folds) {
    const float r = std::max(reach, 2 * f.radius), radius = f.radius + r;
    near(V, f.centre, radius, [&](int v) {
      const float u = std::max((V.row(v).transpose() - f.centre).norm() - f.radius, 0.0f) / r;
      if (local[size_t(v)] < 0) {
        local[size_t(v)] = int(vertices.size());
        vertices.push_back(v);
        amount.push_back(0);
      }
      float& a = amount[size_t(local[size_t(v)])];
      a = std::max(a, f.depth * (1 - u * u) * (1 - u * u));
    });
  }
  // The watched faces inside, in connected pieces; the rim: the corners of those reaching out.
  const int n = int(vertices.size());
  std::vector<int> parent(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int i) {
    while (parent[size_t(i)] != i) i = parent[size_t(i)] = parent[size_t(parent[size_t(i)])];
    return i;
  };
  constexpr int kOut = -2, kRim = -1;  // else the vertex's row in the solve
  std::vector<int> row(static_cast<size_t>(n), kOut);
  std::vector<std::array<int, 3>> inside;
  for (const auto& t : faces) {
    const std::array<int, 3> l{local[size_t(t[0])], local[size_t(t[1])], local[size_t(t[2])]};
    const int in = (l[0] >= 0) + (l[1] >= 0) + (l[2] >= 0);
    if (in == 3) {
      inside.push_back(l);
      parent[size_t(root(l[1]))] = root(l[0]);
      parent[size_t(root(l[2]))] = root(l[0]);
    } else if (in > 0) {
      for (int c : l)
        if (c >= 0) row[size_t(c)] = kRim;
    }
  }
  std::vector<char> corner(static_cast<size_t>(n), 0), folded(static_cast<size_t>(n), 0);
  for (const Fold& f : folds)
    for (int c : f.corners)
      if (local[size_t(c)] >= 0) corner[size_t(local[size_t(c)])] = 1;
  for (const Fold& f : folds)
    if (local[size_t(f.corners[0])] >= 0) folded[size_t(root(local[size_t(f.corners[0])]))] = 1;
  for (int v : kept)
    if (local[size_t(v)] >= 0 && !corner[size_t(local[size_t(v)])])
      row[size_t(local[size_t(v)])] = kRim;
  std::vector<char> rimmed(static_cast<size_t>(n), 0);  // per piece
  for (const auto& l : inside)
    for (int c : l)
      if (row[size_t(c)] == kRim) rimmed[size_t(root(c))] = 1;
  // The pieces to solve: their faces, and their inner vertices with something of a patch.
  MatrixX3i F(Eigen::Index(inside.size()), 3);
  int m = 0;
  std::vector<int> inner;  // local ids
  for (const auto& l : inside) {
    const int p = root(l[0]);
    if (!folded[size_t(p)] || !rimmed[size_t(p)]) continue;
    for (int k = 0; k < 3; ++k) {
      F(m, k) = l[size_t(k)];
      if (row[size_t(l[size_t(k)])] == kOut) {
        row[size_t(l[size_t(k)])] = int(inner.size());
        inner.push_back(l[size_t(k)]);
      }
    }
    ++m;
  }
  if (inner.empty()) return {};
  F.conservativeResize(m, 3);
  MatrixX3d X(n, 3);
  for (int v = 0; v < n; ++v) X.row(v) = V.row(vertices[size_t(v)]).cast<double>();
  Points base(n, 3);  // where the displacement is taken from
  for (int v = 0; v < n; ++v) {
    const int g = vertices[size_t(v)];
    base.row(v) = reference && row[size_t(v)] != kOut ? reference(g) : Eigen::RowVector3f(V.row(g));
  }
  std::vector<int> all(static_cast<size_t>(m));
  std::iota(all.begin(), all.end(), 0);
  bool solved = true;
  const Eigen::MatrixXd D = harmonic_extension(
      X, F, all, row, int(inner.size()), 3,
      [&](int v, Eigen::Ref<Eigen::RowVectorXd> d) {
        d = (out.row(vertices[size_t(v)]) - base.row(v)).cast<double>();
      },
      &solved);
  if (!solved) return {};
  std::vector<int> moved;
  for (size_t i = 0; i < inner.size(); ++i) {
    const float a = amount[size_t(inner[i])];
    if (!(a > 0)) continue;
    const int g = vertices[size_t(inner[i])];
    const Eigen::RowVector3f patched = base.row(inner[i]) + D.row(Eigen::Index(i)).cast<float>();
    out.row(g) += a * (patched - out.row(g));
    moved.push_back(g);
  }
  return moved;
}

size_t FoldRelief::bytes() const {
  return keys_.size() * 8 + begin_.size() * 4 + vertices_.size() * 4;
}

}  // namespace lanteri
