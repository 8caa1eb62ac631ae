#include "transfer/skinning_pyramid.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace lanteri {

SkinningPyramid::SkinningPyramid(const MatrixX3d& V, const MatrixX3i& F,
                                 const SurfaceTopology& topo, const std::vector<int>& labels, int K,
                                 const PyramidOptions& options, const ProgressStage& progress)
    : K_(K) {
  const int nV = int(V.rows());
  const int L = std::max(1, options.levels);
  // n Jacobi sweeps spread a weight over about sqrt(n) rings, so a blend of width w needs
  // (w / mean edge)^2 sweeps. Levels double the sweeps from 1 up to the cap; each level's width is
  // then sqrt(n_l / n_default) in units of the default width.
  const FaceGeometry geom = face_geometry(V, F);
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
  struct Entry {
    int vertex;
    float weight;
  };
  std::vector<std::vector<std::vector<Entry>>> entries(
      static_cast<size_t>(levels_used), std::vector<std::vector<Entry>>(static_cast<size_t>(D)));
  const auto& nbr_off = topo.vertex_vertex_offsets;
  const auto& nbr = topo.vertex_vertices;
  const int total_iterations = iterations_.back();
  // A weight diffuses about sqrt(k / 2) rings in k Jacobi sweeps; past ~3.5 sigma its change is
  // below 2e-4 (under the 1e-3 drop threshold), so sweeps skip vertices farther from the border.
  auto reach = [](int k) { return int(std::ceil(2.5 * std::sqrt(double(k)) + 2.0)); };
  const int max_depth = std::min(total_iterations, reach(total_iterations));
  ParallelProgress steps(progress, D);
#pragma omp parallel
  {
    std::vector<int> local_of(size_t(nV), -1);
    std::vector<int> order, depth_start, offsets, neighbours;
    std::vector<float> cur, nxt, inverse_degree;
#pragma omp for schedule(dynamic, 1)
    for (int d = 0; d < D; ++d) {
      const auto& verts = domain_vertices[size_t(d)];
      if (!steps.step() || verts.empty()) continue;
      auto share = [&](int v) {
        const int b = topo.vertex_face_offsets[size_t(v)],
                  e = topo.vertex_face_offsets[size_t(v) + 1];
        int mine = 0;
        for (int i = b; i < e; ++i) {
          const int l = labels[size_t(topo.vertex_faces[size_t(i)])];
          mine += (l < 0 ? K : l) == d;
        }
        return e > b ? float(mine) / float(e - b) : 0.0f;
      };
      // Breadth-first from the border vertices (0 < w < 1), both into and out of the domain:
      // local arrays in that order keep the sweeps cache-friendly and let sweep k touch only a
      // prefix (depth <= min(k, reach(k))).
      order.clear();
      depth_start.assign(1, 0);
      for (int v : verts) {
        const float w = share(v);
        if (w < 1.0f) {
          local_of[size_t(v)] = int(order.size());
          order.push_back(v);
        }
      }
      for (int depth = 0; depth <= max_depth && depth_start.back() < int(order.size()); ++depth) {
        const int begin = depth_start.back(), end = int(order.size());
        depth_start.push_back(end);
        for (int i = begin; i < end; ++i) {
          const int v = order[size_t(i)];
          for (int j = nbr_off[size_t(v)]; j < nbr_off[size_t(v) + 1]; ++j) {
            const int u = nbr[size_t(j)];
            if (local_of[size_t(u)] < 0) {
              local_of[size_t(u)] = int(order.size());
              order.push_back(u);
            }
          }
        }
      }
      // depth_start[t] = first local index of depth t; the last ring (depth max_depth + 1) is
      // read but never updated.
      const int n_local = int(order.size());
      const int n_updated = depth_start.size() > 1 ? depth_start.back() : n_local;
      offsets.assign(size_t(n_updated) + 1, 0);
      neighbours.clear();
      for (int i = 0; i < n_updated; ++i) {
        const int v = order[size_t(i)];
        for (int j = nbr_off[size_t(v)]; j < nbr_off[size_t(v) + 1]; ++j)
          neighbours.push_back(local_of[size_t(nbr[size_t(j)])]);
        offsets[size_t(i) + 1] = int(neighbours.size());
      }
      cur.resize(size_t(n_local));
      for (int i = 0; i < n_local; ++i) cur[size_t(i)] = share(order[size_t(i)]);
      nxt = cur;
      // Level 0 entries.
      for (int v : verts) entries[0][size_t(d)].push_back({v, share(v)});
      int done = 0;
      inverse_degree.resize(size_t(n_updated));
      for (int i = 0; i < n_updated; ++i) {
        const int deg = offsets[size_t(i) + 1] - offsets[size_t(i)];
        inverse_degree[size_t(i)] = deg ? 1.0f / float(deg) : 0.0f;
      }
      // Sweeps alternate between the two buffers; past the updated prefix both hold the
      // initial values, and the prefix only grows, so swapping needs no copy.
      float* a = cur.data();
      float* b = nxt.data();
      const int* nb = neighbours.data();
      const int* off = offsets.data();
      for (int l = 1; l < levels_used && steps.poll(); ++l) {
        for (; done < iterations_[size_t(l)]; ++done) {
          const int k = done + 1;
          const int depth = std::min({k, reach(k), int(depth_start.size()) - 2});
          // A domain with no border vertex (a closed part on its own) has nothing to sweep.
          const int count =
              depth_start.size() < 2 ? 0 : depth_start[size_t(std::max(depth, 0)) + 1];
          for (int i = 0; i < count; ++i) {
            if (off[i] == off[i + 1]) {
              b[i] = a[i];
              continue;
            }
            float sum = 0;
            for (int j = off[i]; j < off[i + 1]; ++j) sum += a[nb[j]];
            b[i] = sum * inverse_degree[size_t(i)];
          }
          std::swap(a, b);
        }
        if (a != cur.data()) std::copy(a, a + n_local, cur.data());
        a = cur.data();
        b = nxt.data();
        std::copy(a, a + n_local, b);
        // Record: the band, plus domain vertices the band never reached (weight 1).
        auto& out = entries[size_t(l)][size_t(d)];
        for (int i = 0; i < n_local; ++i)
          if (cur[size_t(i)] >= options.drop_below)
            out.push_back({order[size_t(i)], cur[size_t(i)]});
        for (int v : verts)
          if (local_of[size_t(v)] < 0) out.push_back({v, 1.0f});
      }
      for (int v : order) local_of[size_t(v)] = -1;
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
    const SparseWeights& w = levels_[size_t(level)];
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
  // Keep the S largest.
  for (int a = 0; a < std::min(n, S); ++a) {
    int best = a;
    for (int b = a + 1; b < n; ++b)
      if (wt[b] > wt[best]) best = b;
    std::swap(wt[a], wt[best]);
    std::swap(reg[a], reg[best]);
  }
  float sum = 0;
  for (int a = 0; a < std::min(n, S); ++a) sum += wt[a];
  for (int a = 0; a < S; ++a) {
    const size_t at = size_t(v) * S + size_t(a);
    if (a < n && sum > 0) {
      out.region[at] = reg[a];
      out.weight[at] = wt[a] / sum;
    } else {
      out.region[at] = uint16_t(K_);
      out.weight[at] = 0.0f;
    }
  }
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
