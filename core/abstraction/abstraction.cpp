#include "abstraction/abstraction.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <list>
#include <map>
#include <set>
#include <unordered_map>

namespace lanteri {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
// Anchor id of a CDT vertex; -1 for points CGAL creates where constraints cross.
struct AnchorId {
  int id = -1;
};
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<AnchorId, Kernel>;
struct FaceInfo {
  int nesting = -1;
  bool inside() const { return nesting % 2 == 1; }
};
using FaceBaseInfo = CGAL::Triangulation_face_base_with_info_2<FaceInfo, Kernel>;
using FaceBase = CGAL::Constrained_triangulation_face_base_2<Kernel, FaceBaseInfo>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::Exact_predicates_tag>;

// Marks faces by how many constraint edges separate them from the infinite face (CGAL's
// polygon-with-holes recipe): odd nesting = inside the region.
void mark_domains(Cdt& cdt) {
  for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info().nesting = -1;
  std::list<Cdt::Edge> border;
  auto flood = [&](Cdt::Face_handle start, int level) {
    std::list<Cdt::Face_handle> queue{start};
    while (!queue.empty()) {
      auto fh = queue.front();
      queue.pop_front();
      if (fh->info().nesting != -1) continue;
      fh->info().nesting = level;
      for (int i = 0; i < 3; ++i) {
        Cdt::Edge e(fh, i);
        auto n = fh->neighbor(i);
        if (n->info().nesting == -1) {
          if (cdt.is_constrained(e))
            border.push_back(e);
          else
            queue.push_back(n);
        }
      }
    }
  };
  flood(cdt.infinite_face(), 0);
  while (!border.empty()) {
    Cdt::Edge e = border.front();
    border.pop_front();
    auto n = e.first->neighbor(e.second);
    if (n->info().nesting == -1) flood(n, e.first->info().nesting + 1);
  }
}

// Distance from p to segment [a, b].
double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// The warning for regions that fold over in their own plane. Named planes (the face template's)
// are told by name, with no advice: their number is the template's, so more regions would not do.
std::string fold_warning(const Abstraction& abs, const std::vector<int>& labels,
                         const AbstractionOptions& options) {
  const auto& folded = abs.folded_regions;
  auto told = [](const std::string& who, bool one) {
    return who +
           (one ? " has borders that cross in its own plane (it folds"
                : " have borders that cross in their own plane (they fold") +
           " over, as around an eye's or the mouth's opening): " + (one ? "its" : "their") +
           " coarse triangles may overlap";
  };
  if (options.label_names.empty())
    return told(std::to_string(folded.size()) + (folded.size() == 1 ? " region" : " regions"),
                folded.size() == 1) +
           "; ask for more regions, or split the face sets: smaller ones fold less";
  const std::vector<int> source = region_sources(abs.graph, labels);
  std::vector<std::string> names;
  for (int r : folded) {
    const int l = source[size_t(r)];
    const bool named =
        l >= 0 && l < int(options.label_names.size()) && !options.label_names[size_t(l)].empty();
    names.push_back(named ? options.label_names[size_t(l)] : "region " + std::to_string(r));
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  std::string list;
  for (size_t k = 0; k < names.size(); ++k)
    list += (k == 0 ? "" : k + 1 == names.size() ? " and " : ", ") + names[k];
  return told(list, names.size() == 1);
}

}  // namespace

Abstraction build_abstraction(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                              const std::vector<int>& labels, const AbstractionOptions& options) {
  if (!(options.chord_tolerance >= 0) || !std::isfinite(options.chord_tolerance))
    throw InputError(
        "chord_tolerance must be a finite number >= 0 (a fraction of a region's size), "
        "got " +
        std::to_string(options.chord_tolerance));
  Abstraction abs;
  abs.graph = build_region_graph(V, F, topo, labels);
  const RegionGraph& g = abs.graph;
  const int K = g.region_count;
  abs.warnings = g.warnings;

  // Region planes, Eq. 1: area-weighted normals and triangle centroids.
  const FaceGeometry geom = face_geometry(V, F);
  abs.plane_normal = MatrixX3d::Zero(K, 3);
  abs.plane_centroid = MatrixX3d::Zero(K, 3);
  for (int f = 0; f < int(F.rows()); ++f) {
    const int r = g.labels[size_t(f)];
    if (r < 0) continue;
    abs.plane_normal.row(r) += geom.area(f) * geom.normal.row(f);
    abs.plane_centroid.row(r) += geom.area(f) * geom.centroid.row(f);
  }
  const double mesh_area = geom.area.sum();
  for (int r = 0; r < K; ++r) {
    const double n = abs.plane_normal.row(r).norm();
    if (n > 1e-300 && std::isfinite(n) && g.region_area[size_t(r)] > kNoAreaShare * mesh_area) {
      abs.plane_normal.row(r) /= n;
    } else if (g.region_faces[size_t(r)] > 0) {
      // All its faces are degenerate (or cancel out): no plane to stylize toward.
      abs.plane_normal.row(r) = Vec3::Zero();
      abs.warnings.push_back("region " + std::to_string(r) +
                             " has no area (its faces are degenerate); it stays as it is");
    }
    if (g.region_area[size_t(r)] > 0) abs.plane_centroid.row(r) /= g.region_area[size_t(r)];
  }

  // Anchors: every corner, then split each polyline where it leaves its chord.
  std::unordered_map<int, int> anchor_of_vertex;
  auto anchor_at = [&](int v) {
    auto [it, inserted] = anchor_of_vertex.emplace(v, int(abs.anchor_vertex.size()));
    if (inserted) abs.anchor_vertex.push_back(v);
    return it->second;
  };
  for (int c : g.corners) anchor_at(c);
  auto tolerance_of = [&](const BorderPolyline& b) {
    double area = g.region_area[size_t(b.region)];
    if (b.other >= 0) area = std::min(area, g.region_area[size_t(b.other)]);
    return options.chord_tolerance * std::sqrt(area);
  };
  abs.border_anchor_index.resize(g.borders.size());
  std::vector<std::vector<int>> split(g.borders.size());  // positions along each polyline
  for (size_t bi = 0; bi < g.borders.size(); ++bi) {
    const auto& b = g.borders[bi];
    const int n = int(b.vertices.size());
    std::set<int> positions{0, n - 1};
    if (b.closed) {
      // A loop with no corner: anchor its start and the vertex farthest from it.
      int far = 0;
      double best = -1;
      for (int i = 0; i < n - 1; ++i) {
        const double d = (V.row(b.vertices[size_t(i)]) - V.row(b.vertices[0])).norm();
        if (d > best) best = d, far = i;
      }
      positions.insert(far);
    }
    const double tol = tolerance_of(b);
    std::vector<std::pair<int, int>> stack;
    for (auto it = positions.begin(); std::next(it) != positions.end(); ++it)
      stack.push_back({*it, *std::next(it)});
    while (!stack.empty()) {
      auto [i0, i1] = stack.back();
      stack.pop_back();
      if (i1 - i0 < 2) continue;
      const Vec3 a = V.row(b.vertices[size_t(i0)]), c = V.row(b.vertices[size_t(i1)]);
      int worst = -1;
      double worst_d = tol;
      for (int i = i0 + 1; i < i1; ++i) {
        const double d = segment_distance(V.row(b.vertices[size_t(i)]), a, c);
        if (d > worst_d) worst_d = d, worst = i;
      }
      if (worst < 0) continue;
      positions.insert(worst);
      stack.push_back({i0, worst});
      stack.push_back({worst, i1});
    }
    split[bi].assign(positions.begin(), positions.end());
  }

  // Each region needs >= 3 distinct anchors and no repeated coarse edge: split the longest
  // single-segment polyline at its farthest vertex until that holds.
  auto farthest_inside = [&](size_t bi, int i0, int i1) {
    const auto& b = g.borders[bi];
    const Vec3 a = V.row(b.vertices[size_t(i0)]), c = V.row(b.vertices[size_t(i1)]);
    int worst = -1;
    double worst_d = -1;
    for (int i = i0 + 1; i < i1; ++i) {
      const double d = segment_distance(V.row(b.vertices[size_t(i)]), a, c) + 1e-300 * i;
      if (d > worst_d) worst_d = d, worst = i;
    }
    return worst;
  };
  for (int pass = 0; pass < 8; ++pass) {
    bool changed = false;
    std::map<std::pair<int, int>, std::vector<std::pair<size_t, int>>> segments;  // key: vertices
    std::vector<std::set<int>> region_vertices(static_cast<size_t>(K));
    for (size_t bi = 0; bi < g.borders.size(); ++bi) {
      const auto& b = g.borders[bi];
      for (size_t s = 0; s + 1 < split[bi].size(); ++s) {
        const int u = b.vertices[size_t(split[bi][s])], w = b.vertices[size_t(split[bi][s + 1])];
        segments[{std::min(u, w), std::max(u, w)}].push_back({bi, int(s)});
        for (int side : {b.region, b.other})
          if (side >= 0) region_vertices[size_t(side)].insert({u, w});
      }
    }
    auto split_segment = [&](size_t bi, int s) {
      const int i0 = split[bi][size_t(s)], i1 = split[bi][size_t(s) + 1];
      const int mid = farthest_inside(bi, i0, i1);
      if (mid < 0) return false;
      split[bi].insert(split[bi].begin() + s + 1, mid);
      return true;
    };
    for (auto& [key, uses] : segments)
      if (uses.size() > 1 || key.first == key.second)
        for (size_t u = (key.first == key.second ? 0 : 1); u < uses.size(); ++u)
          changed |= split_segment(uses[u].first, uses[u].second);
    if (!changed)
      for (int r = 0; r < K; ++r) {
        if (region_vertices[size_t(r)].empty() || region_vertices[size_t(r)].size() >= 3) continue;
        size_t longest = g.borders.size();
        for (size_t bi = 0; bi < g.borders.size(); ++bi)
          if ((g.borders[bi].region == r || g.borders[bi].other == r) &&
              (longest == g.borders.size() || g.borders[bi].length > g.borders[longest].length))
            longest = bi;
        if (longest < g.borders.size()) {
          size_t best_s = 0;
          for (size_t s = 0; s + 1 < split[longest].size(); ++s)
            if (split[longest][s + 1] - split[longest][s] >
                split[longest][best_s + 1] - split[longest][best_s])
              best_s = s;
          changed |= split_segment(longest, int(best_s));
        }
      }
    if (!changed) break;
  }

  // Anchors, coarse edges and the display triangulation. Where a region's anchor loop crosses
  // itself in the region's plane, both crossing segments get another anchor and all is redone.
  constexpr int kMaxFoldPasses = 6;
  size_t previous_crossings = SIZE_MAX;
  for (int pass = 0;; ++pass) {
    abs.anchor_vertex.clear();
    anchor_of_vertex.clear();
    abs.edges.clear();
    abs.triangles.clear();
    abs.triangle_region.clear();
    for (int c : g.corners) anchor_at(c);
    std::vector<int> edge_segment;  // position of each coarse edge along its polyline
    for (size_t bi = 0; bi < g.borders.size(); ++bi) {
      const auto& b = g.borders[bi];
      abs.border_anchor_index[bi] = split[bi];
      std::vector<int> ids;
      for (int pos : split[bi]) ids.push_back(anchor_at(b.vertices[size_t(pos)]));
      for (size_t s = 0; s + 1 < ids.size(); ++s) {
        abs.edges.push_back({ids[s], ids[s + 1], b.region, b.other, int(bi)});
        edge_segment.push_back(int(s));
      }
    }
    const int A = int(abs.anchor_vertex.size());
    abs.anchor_position.resize(A, 3);
    abs.anchor_fixed.assign(size_t(A), 0);
    for (int a = 0; a < A; ++a) abs.anchor_position.row(a) = V.row(abs.anchor_vertex[size_t(a)]);
    abs.region_anchors.assign(size_t(K), {});
    abs.region_loop_edges.assign(size_t(K), {});
    std::vector<std::vector<int>> region_edge_ids(static_cast<size_t>(K));
    for (size_t ei = 0; ei < abs.edges.size(); ++ei) {
      const auto& e = abs.edges[ei];
      if (e.other < 0)
        for (int a : {e.a, e.b}) abs.anchor_fixed[size_t(a)] = 1;
      abs.region_loop_edges[size_t(e.region)].push_back({e.a, e.b});
      region_edge_ids[size_t(e.region)].push_back(int(ei));
      if (e.other >= 0) {
        abs.region_loop_edges[size_t(e.other)].push_back({e.b, e.a});
        region_edge_ids[size_t(e.other)].push_back(int(ei));
      }
    }
    for (int r = 0; r < K; ++r) {
      auto& list = abs.region_anchors[size_t(r)];
      for (const auto& e : abs.region_loop_edges[size_t(r)]) list.insert(list.end(), {e[0], e[1]});
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
    }

    std::vector<int> folded;
    int collinear = 0;
    std::set<std::pair<size_t, int>> crossing;  // (polyline, segment) to split
    for (int r = 0; r < K; ++r) {
      if (abs.region_loop_edges[size_t(r)].empty() || abs.plane_normal.row(r).isZero()) continue;
      const Vec3 n = abs.plane_normal.row(r);
      const Vec3 e1 = n.unitOrthogonal(), e2 = n.cross(e1);
      const Vec3 c = abs.plane_centroid.row(r);
      Cdt cdt;
      std::unordered_map<int, Cdt::Vertex_handle> handle;
      std::unordered_map<int, Eigen::Vector2d> planar;
      for (int a : abs.region_anchors[size_t(r)]) {
        const Vec3 p = abs.anchor_position.row(a).transpose() - c;
        planar[a] = Eigen::Vector2d(p.dot(e1), p.dot(e2));
        auto vh = cdt.insert(Kernel::Point_2(p.dot(e1), p.dot(e2)));
        vh->info().id = a;
        handle[a] = vh;
      }
      for (const auto& e : abs.region_loop_edges[size_t(r)])
        if (handle[e[0]] != handle[e[1]]) cdt.insert_constraint(handle[e[0]], handle[e[1]]);
      // Anchors all on one line (a flat region whose border is straight where it was sampled)
      // give a triangulation without faces: there is nothing to display, and no domain to mark.
      if (cdt.dimension() < 2) {
        ++collinear;
        continue;
      }
      mark_domains(cdt);
      const bool bad = int(cdt.number_of_vertices()) != int(abs.region_anchors[size_t(r)].size());
      for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
        if (!f->info().inside()) continue;
        const std::array<int, 3> t{f->vertex(0)->info().id, f->vertex(1)->info().id,
                                   f->vertex(2)->info().id};
        if (t[0] < 0 || t[1] < 0 || t[2] < 0) continue;  // touches a crossing point
        abs.triangles.push_back(t);
        abs.triangle_region.push_back(r);
      }
      if (!bad) continue;
      folded.push_back(r);
      // Which segments cross (sharing no anchor) in the plane.
      auto orient = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& p) {
        const double d = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x();
        return (d > 0) - (d < 0);
      };
      const auto& ids = region_edge_ids[size_t(r)];
      for (size_t x = 0; x < ids.size(); ++x)
        for (size_t y = x + 1; y < ids.size(); ++y) {
          const auto& ex = abs.edges[size_t(ids[x])];
          const auto& ey = abs.edges[size_t(ids[y])];
          if (ex.a == ey.a || ex.a == ey.b || ex.b == ey.a || ex.b == ey.b) continue;
          const auto &p1 = planar[ex.a], &p2 = planar[ex.b], &q1 = planar[ey.a], &q2 = planar[ey.b];
          if (orient(p1, p2, q1) * orient(p1, p2, q2) <= 0 &&
              orient(q1, q2, p1) * orient(q1, q2, p2) <= 0) {
            crossing.insert({size_t(ex.border), edge_segment[size_t(ids[x])]});
            crossing.insert({size_t(ey.border), edge_segment[size_t(ids[y])]});
          }
        }
    }
    // Splitting stops helping where a region truly wraps around (no plane sees it unfolded).
    bool changed = false;
    if (!folded.empty() && pass < kMaxFoldPasses && crossing.size() < previous_crossings)
      for (auto it = crossing.rbegin(); it != crossing.rend(); ++it) {  // back to front
        const auto [bi, seg] = *it;
        const int i0 = split[bi][size_t(seg)], i1 = split[bi][size_t(seg) + 1];
        const int mid = farthest_inside(bi, i0, i1);
        if (mid < 0) continue;
        split[bi].insert(split[bi].begin() + seg + 1, mid);
        changed = true;
      }
    previous_crossings = crossing.size();
    if (!changed) {
      if (collinear)
        abs.warnings.push_back(
            std::to_string(collinear) +
            " regions have all their anchors on one line; they get no display triangles" +
            (options.label_names.empty() ? " (use fewer regions on flat parts)" : ""));
      abs.folded_regions = folded;
      if (!folded.empty()) abs.fold_warning = fold_warning(abs, labels, options);
      break;
    }
  }
  return abs;
}

}  // namespace lanteri
