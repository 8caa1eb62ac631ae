// Spatially varying smoothing (paper Section 4.3, after Diffusion Curves): each border carries a
// smoothing scale; inside each region the scale is the harmonic interpolation of its borders'
// values (cotangent Laplace equation, Dirichlet on the borders). The field is linear in the
// border values, so each region's factorization is used once at set-up to solve for one harmonic
// basis function per border; changing a border's value then re-evaluates only the two regions
// on either side of it, with no factor kept in memory.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "progress.h"
#include "regions/region_graph.h"

namespace lanteri {

// A border that carries a smoothing value: a region pair, or a region next to outside faces.
struct SmoothingBorder {
  int region = -1, other = -1;  // other: a region id or kOutside
};

class SmoothingField {
 public:
  SmoothingField(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                 const RegionGraph& graph, const ProgressStage& progress = ProgressStage::silent());

  const std::vector<SmoothingBorder>& borders() const { return borders_; }
  int border_index(int region, int other) const;  // -1 if none
  // Sets every border's value and recomputes the whole field.
  void set_all(const std::vector<double>& values, std::vector<float>& field) const;
  // Recomputes the field after border b changed; returns the vertices whose value was rewritten
  // and the number of regions (domains) re-evaluated.
  std::vector<int> update_border(int b, const std::vector<double>& values,
                                 std::vector<float>& field, int* domains_touched) const;
  size_t bytes() const;

 private:
  void evaluate_domain(int d, const std::vector<double>& values, std::vector<float>& field) const;
  struct Domain {
    std::vector<int> interior;    // vertices solved for
    std::vector<int> border_ids;  // this domain's borders (columns of phi)
    // #interior by #border_ids harmonic basis, row-major, as 16-bit fractions of 1 (the field
    // only selects pyramid levels, so 1.5e-5 steps are ample).
    Eigen::Matrix<uint16_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> phi;
  };
  int K_ = 0;
  std::vector<SmoothingBorder> borders_;
  std::vector<Domain> domains_;                   // K regions, then outside
  std::vector<std::vector<int>> border_domains_;  // domains each border bounds
  // Dirichlet vertices: value = mean of their borders' values.
  std::vector<int> dirichlet_vertex_;
  std::vector<std::vector<int>> dirichlet_borders_;
  std::vector<std::vector<int>> border_dirichlet_;  // per border, indices into dirichlet_vertex_
};

}  // namespace lanteri
