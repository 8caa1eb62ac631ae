#include "regions/region_graph.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <unordered_map>

namespace lanteri {
namespace {

// Splits every label into its connected patches (through manifold edges); returns new labels.
std::vector<int> split_patches(const SurfaceTopology& topo, std::vector<int> labels, int K,
                               std::vector<std::string>& warnings) {
  const int nF = topo.nF;
  std::vector<int> patch(size_t(nF), -1);
  std::vector<std::vector<int>> patches_of_label(static_cast<size_t>(K));
  std::vector<int> patch_size;
  std::vector<int> stack;
  for (int seed = 0; seed < nF; ++seed) {
    if (labels[size_t(seed)] < 0 || patch[size_t(seed)] >= 0) continue;
    const int id = int(patch_size.size());
    patch_size.push_back(0);
    patches_of_label[size_t(labels[size_t(seed)])].push_back(id);
    patch[size_t(seed)] = id;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      ++patch_size[size_t(id)];
      for (int k = 0; k < 3; ++k) {
        const int g = topo.face_across(f, k);
        if (g >= 0 && patch[size_t(g)] < 0 && labels[size_t(g)] == labels[size_t(f)]) {
          patch[size_t(g)] = id;
          stack.push_back(g);
        }
      }
    }
  }
  std::vector<int> new_label_of_patch(patch_size.size(), -1);
  int next = K;
  for (int label = 0; label < K; ++label) {
    auto& ps = patches_of_label[size_t(label)];
    if (ps.empty()) continue;
    std::stable_sort(ps.begin(), ps.end(),
                     [&](int a, int b) { return patch_size[size_t(a)] > patch_size[size_t(b)]; });
    new_label_of_patch[size_t(ps[0])] = label;
    if (ps.size() > 1) {
      std::string moved;
      for (size_t p = 1; p < ps.size(); ++p) {
        new_label_of_patch[size_t(ps[p])] = next;
        if (p <= 8) moved += (p > 1 ? ", " : "") + std::to_string(next);
        ++next;
      }
      if (ps.size() > 9) moved += " ... " + std::to_string(next - 1);
      warnings.push_back("region " + std::to_string(label) + " was in " +
                         std::to_string(ps.size()) + " separate patches; the smaller ones became " +
                         "regions " + moved);
    }
  }
  for (int f = 0; f < nF; ++f)
    if (labels[size_t(f)] >= 0) labels[size_t(f)] = new_label_of_patch[size_t(patch[size_t(f)])];
  return labels;
}

}  // namespace

RegionGraph build_region_graph(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                               const std::vector<int>& input_labels) {
  RegionGraph g;
  const int nF = int(F.rows());
  if (int(input_labels.size()) != nF)
    throw InputError("got " + std::to_string(input_labels.size()) + " region labels for " +
                     std::to_string(nF) + " faces: give one label per (triangulated) face");
  int K = 0;
  for (int l : input_labels) {
    if (l < -1)
      throw InputError("region label " + std::to_string(l) +
                       " is invalid: labels are 0..K-1, or -1 for faces left out");
    if (l >= kMaxRegions)
      throw InputError("region label " + std::to_string(l) +
                       " is too large: number regions 0..K-1 " + "with K at most " +
                       std::to_string(kMaxRegions));
    K = std::max(K, l + 1);
  }
  if (K == 0) throw InputError("every face is labelled -1 (outside): there is nothing to stylize");
  g.labels = split_patches(topo, input_labels, K, g.warnings);
  for (int l : g.labels) g.region_count = std::max(g.region_count, l + 1);
  if (g.region_count > kMaxRegions)
    throw InputError("the labels make " + std::to_string(g.region_count) +
                     " regions once each label is split into its connected patches; Lanteri "
                     "handles at most " +
                     std::to_string(kMaxRegions) +
                     ": give each region one connected patch (or segment again)");
  const int R = g.region_count;
  g.region_faces.assign(size_t(R), 0);
  g.region_area.assign(size_t(R), 0.0);
  const FaceGeometry geom = face_geometry(V, F);
  for (int f = 0; f < nF; ++f)
    if (g.labels[size_t(f)] >= 0) {
      ++g.region_faces[size_t(g.labels[size_t(f)])];
      g.region_area[size_t(g.labels[size_t(f)])] += geom.area(f);
    }

  // Side of each edge's faces; border half-edges keyed by (region, other).
  struct DirectedEdge {
    int from, to;
  };
  std::map<std::pair<int, int>, std::vector<DirectedEdge>> pair_edges;
  std::vector<std::vector<int>> vertex_sides(size_t(V.rows()));
  auto add_side = [&](int v, int s) {
    auto& sides = vertex_sides[size_t(v)];
    if (std::find(sides.begin(), sides.end(), s) == sides.end()) sides.push_back(s);
  };
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    const int begin = topo.edge_face_offsets[e], end = topo.edge_face_offsets[e + 1];
    const int a = topo.edges[e][0], b = topo.edges[e][1];
    if (a == b) continue;
    // Each face on this edge: its side, and its direction along the edge.
    auto face_direction = [&](int f) -> DirectedEdge {
      for (int k = 0; k < 3; ++k)
        if (topo.face_edges[size_t(f)][size_t(k)] == int(e)) return {F(f, k), F(f, (k + 1) % 3)};
      return {a, b};
    };
    if (end - begin == 2) {
      const int f0 = topo.edge_faces[size_t(begin)], f1 = topo.edge_faces[size_t(begin) + 1];
      int l0 = g.labels[size_t(f0)], l1 = g.labels[size_t(f1)];
      if (l0 == l1) continue;
      int f = f0;
      if (l0 < 0 || (l1 >= 0 && l1 < l0)) {
        std::swap(l0, l1);
        f = f1;
      }
      pair_edges[{l0, l1}].push_back(face_direction(f));
      for (int v : {a, b}) {
        add_side(v, l0);
        add_side(v, l1);
      }
    } else {
      // Open boundary (one face) or non-manifold edge (three or more): a side of its own.
      for (int i = begin; i < end; ++i) {
        const int f = topo.edge_faces[size_t(i)];
        const int l = g.labels[size_t(f)];
        for (int v : {a, b}) add_side(v, kOpenBoundary);
        if (l < 0) continue;
        pair_edges[{l, kOpenBoundary}].push_back(face_direction(f));
      }
    }
  }
  // Sides of interior vertices also include the labels of all their faces.
  std::vector<char> is_corner(size_t(V.rows()), 0);
  for (int v = 0; v < int(V.rows()); ++v) {
    if (vertex_sides[size_t(v)].empty()) continue;
    for (int i = topo.vertex_face_offsets[size_t(v)]; i < topo.vertex_face_offsets[size_t(v) + 1];
         ++i)
      add_side(v, g.labels[size_t(topo.vertex_faces[size_t(i)])]);
    if (vertex_sides[size_t(v)].size() >= 3) {
      is_corner[size_t(v)] = 1;
      g.corners.push_back(v);
    }
  }

  // Chain each pair's directed edges into polylines broken at corners and branch points.
  std::unordered_map<int, std::vector<int>> out_edges;  // vertex -> indices into edge list
  std::unordered_map<int, int> degree;
  for (auto& pair : pair_edges) {
    const auto& key = pair.first;
    auto& list = pair.second;
    // Pairs involving only outside faces are never stylized.
    out_edges.clear();
    degree.clear();
    for (size_t i = 0; i < list.size(); ++i) {
      out_edges[list[i].from].push_back(int(i));
      ++degree[list[i].from];
      ++degree[list[i].to];
    }
    std::vector<char> used(list.size(), 0);
    auto is_stop = [&](int v) { return is_corner[size_t(v)] || degree[v] != 2; };
    auto walk = [&](size_t first, bool closed_loop) {
      BorderPolyline p;
      p.region = key.first;
      p.other = key.second;
      p.vertices.push_back(list[first].from);
      size_t cur = first;
      while (true) {
        used[cur] = 1;
        const int to = list[cur].to;
        p.length += (V.row(to) - V.row(list[cur].from)).norm();
        p.vertices.push_back(to);
        if (to == p.vertices.front() || (!closed_loop && is_stop(to))) break;
        size_t next = list.size();
        for (int j : out_edges[to])
          if (!used[size_t(j)]) {
            next = size_t(j);
            break;
          }
        if (next == list.size()) break;
        cur = next;
      }
      p.closed = p.vertices.front() == p.vertices.back();
      g.borders.push_back(std::move(p));
    };
    for (size_t i = 0; i < list.size(); ++i)
      if (!used[i] && is_stop(list[i].from)) walk(i, false);
    // What is left are loops with no corner: start each at its smallest vertex.
    while (true) {
      size_t start = list.size();
      for (size_t i = 0; i < list.size(); ++i)
        if (!used[i] && (start == list.size() || list[i].from < list[start].from)) start = i;
      if (start == list.size()) break;
      walk(start, true);
    }
  }
  std::map<std::pair<int, int>, double> lengths;
  for (const auto& b : g.borders)
    if (b.other >= 0) lengths[{b.region, b.other}] += b.length;
  for (const auto& [key, len] : lengths) g.adjacency.push_back({key.first, key.second, len});
  std::vector<char> has_border(size_t(R), 0);
  for (const auto& b : g.borders)
    for (int side : {b.region, b.other})
      if (side >= 0) has_border[size_t(side)] = 1;
  for (int r = 0; r < R; ++r) {
    if (g.region_faces[size_t(r)] == 0) continue;
    if (!has_border[size_t(r)])
      g.warnings.push_back("region " + std::to_string(r) +
                           " has no border: it covers a closed part on its own and stays as it is");
  }
  return g;
}

std::vector<int> region_sources(const RegionGraph& graph, const std::vector<int>& labels) {
  std::vector<int> source(size_t(graph.region_count), -1);
  for (size_t f = 0; f < labels.size() && f < graph.labels.size(); ++f)
    if (const int r = graph.labels[f]; r >= 0) source[size_t(r)] = labels[f];
  return source;
}

}  // namespace lanteri
