// Skinning weights for the stylization transfer (paper Section 4.3): level 0 is each region's
// share of a vertex's faces; each further level is Laplacian-smoothed with twice the iterations
// of the one before. Weights are sparse (a vertex holds only the regions that reach it).
#pragma once

#include <cstdint>
#include <vector>

#include "mesh/mesh.h"

namespace lanteri {

// Per-vertex sparse weights in CSR form. Region K is "outside" (identity transform).
struct SparseWeights {
  std::vector<uint32_t> offsets;  // #V + 1
  std::vector<uint16_t> region;
  std::vector<float> weight;
  size_t bytes() const { return offsets.size() * 4 + region.size() * 2 + weight.size() * 4; }
};

// Interpolated weights at the current smoothing field: a fixed number of slots per vertex, so
// any subset of vertices can be refreshed in place and the blend reads memory in order.
struct BlendWeights {
  static constexpr int kSlots = 4;
  std::vector<uint16_t> region;  // #V * kSlots
  std::vector<float> weight;     // #V * kSlots (0 in unused slots)
};

struct PyramidOptions {
  int levels = 7;  // level 0 plus 6 smoothed levels
  // Smoothing radius of level 1 as a fraction of sqrt(surface area); it doubles every two levels
  // (iterations double every level), so the look does not depend on the mesh resolution.
  double first_radius = 0.004;
  int max_iterations = 4096;  // cap on the last level's total Jacobi iterations
  float drop_below = 1e-3f;   // weights below this are dropped (and the rest renormalized)
};

class SkinningPyramid {
 public:
  // labels  #F region per face (-1 = outside), K regions.
  SkinningPyramid(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                  const std::vector<int>& labels, int K, const PyramidOptions& options = {});

  int levels() const { return int(levels_.size()); }
  int region_count() const { return K_; }  // slot K is outside
  const SparseWeights& level(int l) const { return levels_[size_t(l)]; }
  const std::vector<int>& iterations() const { return iterations_; }  // total per level
  size_t bytes() const;

  // Fills `out` for vertices [begin, end) (or the listed ones) at smoothing s (#V levels, any real
  // in [0, levels-1]): the two nearest levels interpolated, top kSlots kept, renormalized.
  void interpolate(const std::vector<float>& s, BlendWeights& out) const;
  void interpolate(const std::vector<float>& s, const std::vector<int>& vertices,
                   BlendWeights& out) const;

 private:
  void interpolate_vertex(int v, float s, BlendWeights& out) const;
  int K_ = 0;
  std::vector<SparseWeights> levels_;
  std::vector<int> iterations_;
};

}  // namespace lanteri
