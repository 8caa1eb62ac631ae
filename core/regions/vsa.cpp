#include "regions/vsa.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <random>

namespace lanteri {
namespace {

// Errors and distances are compared as integers on a fixed grid: rounding differences between
// a mesh and its rescaled copy then cannot reorder ties, which keeps labels scale-invariant.
inline uint64_t quantize(double x) {
  constexpr double kGrid = 1099511627776.0;  // 2^40
  const double q = std::round(x * kGrid);
  return q >= 1.8e19 ? std::numeric_limits<uint64_t>::max() : uint64_t(q);
}

struct QueueItem {
  uint64_t key;
  int face;
  int proxy;
  bool operator>(const QueueItem& o) const {
    if (key != o.key) return key > o.key;
    if (face != o.face) return face > o.face;
    return proxy > o.proxy;
  }
};
using MinQueue = std::priority_queue<QueueItem, std::vector<QueueItem>, std::greater<QueueItem>>;

struct FaceGraph {
  std::vector<std::array<int, 3>> neighbour;  // -1 where there is none
};

}  // namespace

VsaResult segment_vsa(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                      const VsaOptions& options, const Progress& progress) {
  const ProgressStage seeding(progress, 0.0, 0.2, "placing the seeds");
  const ProgressStage fitting(progress, 0.2, 1.0, "fitting the planes");
  const int nF = int(F.rows());
  const int K = options.regions;
  if (K < 1 || K > nF)
    throw InputError("VSA needs between 1 and " + std::to_string(nF) +
                     " regions for this mesh; got " + std::to_string(K));
  if (options.max_iterations < 1)
    throw InputError("VSA needs at least one iteration; got max_iterations = " +
                     std::to_string(options.max_iterations));
  const FaceGeometry geom = face_geometry(V, F);
  const double total_area = geom.area.sum();
  if (!(total_area > 0))
    throw InputError("every face of the mesh has zero area: there is no surface to segment");
  const Eigen::VectorXd area = geom.area / total_area;  // unit total area: scale-free
  const double length_scale = std::sqrt(total_area);
  // A face of no area has no normal to start a proxy from, and its area-weighted error is 0 under
  // every proxy: as a seed it would keep a region of itself.
  auto seedable = [&](int f) { return area(f) > kNoAreaShare; };

  FaceGraph graph;
  graph.neighbour.resize(size_t(nF));
  for (int f = 0; f < nF; ++f)
    for (int k = 0; k < 3; ++k) graph.neighbour[size_t(f)][size_t(k)] = topo.face_across(f, k);

  // Farthest-point seeding on the face graph (Dijkstra between centroids). Faces another part
  // of the mesh holds are infinitely far, so every part gets a seed before any gets two.
  std::vector<int> seeds;
  {
    std::vector<double> dist(size_t(nF), std::numeric_limits<double>::infinity());
    std::mt19937 rng(options.seed);
    int next = int(rng() % uint32_t(nF));
    for (int i = 0; i < nF && !seedable(next); ++i) next = (next + 1) % nF;
    using Item = std::pair<uint64_t, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (int s = 0; s < K; ++s) {
      seeding.report(double(s) / K);
      seeds.push_back(next);
      dist[size_t(next)] = 0;
      queue.push({0, next});
      while (!queue.empty()) {
        auto [d, f] = queue.top();
        queue.pop();
        if (quantize(dist[size_t(f)]) < d) continue;
        for (int g : graph.neighbour[size_t(f)]) {
          if (g < 0) continue;
          const double nd =
              dist[size_t(f)] + (geom.centroid.row(f) - geom.centroid.row(g)).norm() / length_scale;
          if (nd < dist[size_t(g)]) {
            dist[size_t(g)] = nd;
            queue.push({quantize(nd), g});
          }
        }
      }
      // Farthest face next; unreached parts (infinite distance) first, ties to the lowest index.
      int best = -1;
      uint64_t best_key = 0;
      for (int f = 0; f < nF; ++f) {
        if (!seedable(f)) continue;
        const uint64_t key = std::isinf(dist[size_t(f)]) ? std::numeric_limits<uint64_t>::max()
                                                         : quantize(dist[size_t(f)]);
        if (best < 0 || key > best_key) {
          best = f;
          best_key = key;
        }
      }
      if (s + 1 < K && best_key == 0)
        throw InputError("the mesh has fewer usable faces than the " + std::to_string(K) +
                         " regions asked for");
      next = best;
    }
    for (int f = 0; f < nF; ++f)
      if (std::isinf(dist[size_t(f)]))
        throw InputError("the mesh has more separate parts than the " + std::to_string(K) +
                         " regions asked for: ask for more regions, or delete the loose parts");
  }

  VsaResult result;
  result.labels.assign(size_t(nF), -1);
  result.proxy_normals = MatrixX3d::Zero(K, 3);
  auto error = [&](int f, int p) {
    return area(f) * (geom.normal.row(f) - result.proxy_normals.row(p)).squaredNorm();
  };
  std::vector<int> previous, best_labels;
  uint64_t best_key = 0;
  int best_iteration = -1;
  constexpr int kPatience = 5;
  // Proxies start as the seeds' normals.
  for (int p = 0; p < K; ++p) result.proxy_normals.row(p) = geom.normal.row(seeds[size_t(p)]);
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    fitting.report(double(iteration) / options.max_iterations);
    // Flood: every face goes to the proxy that reaches it with the smallest error first.
    std::fill(result.labels.begin(), result.labels.end(), -1);
    MinQueue queue;
    for (int p = 0; p < K; ++p) {
      const int s = seeds[size_t(p)];
      result.labels[size_t(s)] = p;
    }
    for (int p = 0; p < K; ++p)
      for (int g : graph.neighbour[size_t(seeds[size_t(p)])])
        if (g >= 0 && result.labels[size_t(g)] < 0) queue.push({quantize(error(g, p)), g, p});
    while (!queue.empty()) {
      const QueueItem item = queue.top();
      queue.pop();
      if (result.labels[size_t(item.face)] >= 0) continue;
      result.labels[size_t(item.face)] = item.proxy;
      for (int g : graph.neighbour[size_t(item.face)])
        if (g >= 0 && result.labels[size_t(g)] < 0)
          queue.push({quantize(error(g, item.proxy)), g, item.proxy});
    }
    // Fit: each proxy normal is its region's area-weighted mean normal.
    MatrixX3d sum = MatrixX3d::Zero(K, 3);
    for (int f = 0; f < nF; ++f) sum.row(result.labels[size_t(f)]) += area(f) * geom.normal.row(f);
    for (int p = 0; p < K; ++p) {
      const double len = sum.row(p).norm();
      if (len > 0) result.proxy_normals.row(p) = sum.row(p) / len;
    }
    result.iterations = iteration + 1;
    // Flooding does not make the distortion fall monotonically: keep the best partition seen,
    // and stop once it has not improved for a few iterations (or the labels settle).
    double distortion = 0;
    for (int f = 0; f < nF; ++f) distortion += error(f, result.labels[size_t(f)]);
    const uint64_t key = quantize(distortion);
    if (best_iteration < 0 || key < best_key) {
      best_key = key;
      best_iteration = iteration;
      best_labels = result.labels;
    }
    if (result.labels == previous || iteration - best_iteration >= kPatience) break;
    previous = result.labels;
    // Next seeds: the face of each region that its proxy fits best.
    std::vector<uint64_t> best(size_t(K), std::numeric_limits<uint64_t>::max());
    for (int f = 0; f < nF; ++f) {
      const int p = result.labels[size_t(f)];
      if (!seedable(f)) continue;
      const uint64_t e = quantize(error(f, p));
      if (e < best[size_t(p)] || (e == best[size_t(p)] && f < seeds[size_t(p)])) {
        best[size_t(p)] = e;
        seeds[size_t(p)] = f;
      }
    }
  }
  fitting.report(1);
  result.labels = best_labels;
  // Proxies of the partition returned.
  MatrixX3d sum = MatrixX3d::Zero(K, 3);
  for (int f = 0; f < nF; ++f) sum.row(result.labels[size_t(f)]) += area(f) * geom.normal.row(f);
  for (int p = 0; p < K; ++p)
    if (sum.row(p).norm() > 0) result.proxy_normals.row(p) = sum.row(p).normalized();
  result.distortion = 0;
  for (int f = 0; f < nF; ++f) result.distortion += error(f, result.labels[size_t(f)]);
  return result;
}

}  // namespace lanteri
