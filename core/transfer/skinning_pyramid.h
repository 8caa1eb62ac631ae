// Skinning weights for the stylization transfer (paper Section 4.3): level 0 is each region's
// share of a vertex's faces; each further level diffuses it (heat flow with the cotangent
// Laplacian) for twice the time of the one before, so a blend is as wide in the scan's units
// wherever its triangles are small or large. Weights are sparse (a vertex holds only the regions
// that reach it).
#pragma once

#include <cstdint>
#include <vector>

#include "mesh/mesh.h"
#include "progress.h"

namespace lanteri {

// Per-vertex sparse weights in CSR form. Region K is "outside" (identity transform).
struct SparseWeights {
  std::vector<uint32_t> offsets;  // #V + 1
  std::vector<uint16_t> region;
  std::vector<uint16_t> weight;  // quantized: weight / 65535 (1.5e-5 steps)
  static constexpr float kScale = 65535.0f;
  float weight_of(size_t i) const { return float(weight[i]) / kScale; }
  size_t bytes() const { return offsets.size() * 4 + region.size() * 2 + weight.size() * 2; }
};

// Interpolated weights at the current smoothing field: a fixed number of slots per vertex, so
// any subset of vertices can be refreshed in place and the blend reads memory in order.
struct BlendWeights {
  static constexpr int kSlots = 4;
  std::vector<uint16_t> region;  // #V * kSlots
  // #V * kSlots, quantized as the levels are (weight / 65535, 0 in unused slots); a vertex's
  // slots sum to exactly 65535.
  std::vector<uint16_t> weight;
  float weight_of(size_t i) const { return float(weight[i]) / SparseWeights::kScale; }
};

struct PyramidOptions {
  int levels = 9;  // level 0 (unsmoothed) plus 8 levels, the diffusion time doubling per level
  // Blend width of smoothing s = 1 as a fraction of sqrt(surface area): about 23 sweeps' worth
  // (Jacobi sweeps on a regular mesh of the mean edge; iterations() counts in them) on a
  // 30k-vertex head. A level's width grows as sqrt(iterations), so s reads the same on any
  // resolution: s = 2 is twice as wide as s = 1.
  double default_width = 0.03;
  // Cap on the last level's sweeps' worth, for set-up time: at 375k vertices it limits the widest
  // blend to about s = 1.3 (a 30k mesh reaches about s = 2.4).
  int max_iterations = 480;
  float drop_below = 1e-3f;  // weights below this are dropped (and the rest renormalized)
};

class SkinningPyramid {
 public:
  // labels  #F region per face (-1 = outside), K regions.
  SkinningPyramid(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                  const std::vector<int>& labels, int K, const PyramidOptions& options = {},
                  const ProgressStage& progress = ProgressStage::silent());

  int levels() const { return int(levels_.size()); }
  int region_count() const { return K_; }  // slot K is outside
  // Level l's weights as stored. A vertex with no entries at a level l > 0 has level 0's there
  // (one region at weight 1: farther from every border than the level's blend reaches), so
  // read a vertex's weights through stored_level.
  const SparseWeights& level(int l) const { return levels_[size_t(l)]; }
  // The level that holds vertex v's weights at level l: l, or 0 where l has none for v.
  const SparseWeights& stored_level(int l, int v) const {
    const SparseWeights& w = levels_[size_t(l)];
    return w.offsets[size_t(v)] == w.offsets[size_t(v) + 1] ? levels_[0] : w;
  }
  const std::vector<int>& iterations() const { return iterations_; }  // total per level
  // Blend width of each level in units of the default width (level 0 = 0).
  const std::vector<float>& level_widths() const { return level_width_; }
  float max_smoothing() const { return level_width_.back(); }
  size_t bytes() const;

  // Fills `out` for all (or the listed) vertices at smoothing s (#V blend widths, 1 = default,
  // clamped to [0, max_smoothing()]): the two nearest levels interpolated, the kSlots largest
  // kept less the next largest (so the weights stay continuous where regions trade places),
  // renormalized and quantized.
  void interpolate(const std::vector<float>& s, BlendWeights& out) const;
  void interpolate(const std::vector<float>& s, const std::vector<int>& vertices,
                   BlendWeights& out) const;

 private:
  void interpolate_vertex(int v, float s, BlendWeights& out) const;
  int K_ = 0;
  std::vector<SparseWeights> levels_;
  std::vector<int> iterations_;
  std::vector<float> level_width_;
};

}  // namespace lanteri
