// The anchors' non-rigid motion, carried to the full-resolution mesh (transfer, after paper
// Section 4.3). The fitted region transforms (stylization/region_transform.h) move each region
// with its plane and its anchors' in-plane motion, but the coarse solve also bends each region's
// border loop out of its plane: on ICT heads about 60 % of an anchor's motion. Each region r
// therefore carries a correction C_r, the harmonic interpolation (cotangent Laplace) of its
// anchors' residuals r_a: linear in arc length along its borders between anchors, harmonic inside,
// and continued past its borders over the band its skinning weights reach (harmonic, free at the
// far edge), so the blend sum_r w_r (T_r(x) + C_r(x)) stays smooth. The other regions' borders
// hold C_r too where r weighs enough there (kHoldWeight), to the residuals of r's map at their
// anchors: a region blended in at an anchor lands on the coarse position there, so the output
// follows the coarse solution at the anchors whatever the smoothing. At rest the residuals, and
// C_r, are zero.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "abstraction/abstraction.h"
#include "transfer/skinning_pyramid.h"

namespace lanteri {

class AnchorCorrection {
 public:
  // The band of region r is where the pyramid's widest level gives r a weight (kBandWeight).
  AnchorCorrection(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                   const Abstraction& abstraction, const SkinningPyramid& pyramid,
                   const ProgressStage& progress = ProgressStage::silent());

  // The anchors region r's correction follows: abstraction.region_anchors[r], then those of
  // the other borders within its band. Its residuals come in this order.
  const std::vector<int>& anchors(int r) const { return anchors_[size_t(r)]; }
  // Region r's correction weights at vertex v (one per anchor of anchors(r)), empty where v is
  // outside r's band.
  std::vector<double> weights(int v, int r) const;
  // Adds w C_r(v) = w sum_a phi_a(v) r_a to y, for region r's residuals `r3` (#anchors(r) by 3,
  // row-major floats).
  void add(int v, int r, const float* r3, double w, Eigen::Vector3d& y) const {
    for (uint32_t i = offsets_[size_t(v)]; i < offsets_[size_t(v) + 1]; ++i) {
      const Entry& e = entries_[i];
      if (e.region != r) continue;
      float x = 0, yy = 0, z = 0;
      e.for_each([&](int anchor, uint32_t weight) {
        const float p = float(weight);
        const float* a = r3 + 3 * size_t(anchor);
        x += p * a[0], yy += p * a[1], z += p * a[2];
      });
      y += (w / 65535.0) * Eigen::Vector3d(x, yy, z);
      return;
    }
  }
  // The correction keeps each vertex's kTerms largest anchor weights (renormalized): the
  // harmonic weights fall off fast, and an anchor or a border vertex has one or two. Inside a
  // region, four left dimples where the fifth anchor took over (the built-in bust's forehead
  // and cheeks in the main job's renders); five do not.
  static constexpr int kTerms = 5;
  // The band stops where the widest level gives the region under 4 %: beyond, w_r C_r is below
  // 4 % of the correction even at the widest smoothing. At 2 % the entries took 87 bytes per
  // vertex on a 30k head (4.4 regions a vertex), at 4 % 75; the output's roughness (99.9th
  // percentile of the displacement's cotangent Laplacian on the bust at `sculpted`, smoothing
  // 1 and 3) and bench/bench_look.py's figures did not change.
  static constexpr float kBandWeight = 0.04f;
  // Other regions' borders hold C_r where the widest level gives r at least this weight. Held to
  // its own borders alone, a region blended in from two borders away left over 20 % of the coarse
  // motion undone at 12 of the 30k head's 128 moving anchors (chord 0.1, lambda_d 2.3;
  // bench/bench_look.py), 2 now. Held across the whole band, C_r must cancel r's map far from r,
  // where r barely counts, and the steep field folded the large triangles under the chin where
  // four regions meet: the unfolding then made the output depend on the path to a look (the test
  // head's plain path to planarize 0.5 ended 0.27 % of the diagonal from a direct solve, 0.07 %
  // at 0.15).
  static constexpr float kHoldWeight = 0.15f;
  size_t bytes() const;

 private:
  static constexpr uint16_t kNoAnchor = 0xFFFF;
  struct Entry {
    uint16_t region;
    uint16_t anchor[kTerms];      // positions in the region's anchor list, kNoAnchor unused
    uint16_t weight[kTerms - 1];  // 16-bit fractions of 1, largest first; the last anchor's is
                                  // what the others leave of 65535 (2 bytes an entry saved)
    // fn(anchor, weight) for each anchor with a weight (out of 65535).
    template <typename Fn>
    void for_each(Fn&& fn) const {
      uint32_t left = 65535;
      for (int k = 0; k < kTerms - 1 && weight[k]; ++k) {  // largest first: stop at the unused
        fn(int(anchor[k]), uint32_t(weight[k]));
        left -= weight[k];
      }
      if (left && anchor[kTerms - 1] != kNoAnchor) fn(int(anchor[kTerms - 1]), left);
    }
  };
  struct Row {
    int vertex = -1;
    Entry entry;
  };
  static std::vector<Row> sparse_rows(const Eigen::MatrixXd& phi, int region);
  std::vector<std::vector<int>> anchors_;  // per region, see anchors()
  std::vector<uint32_t> offsets_;          // CSR per vertex: the regions whose band holds it
  std::vector<Entry> entries_;
};

}  // namespace lanteri
