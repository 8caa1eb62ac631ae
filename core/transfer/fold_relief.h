// Where the anchor correction folds a triangle over, the transfer takes less of it there
// (transfer, after the anchor correction). The correction follows the coarse anchors where they
// bend a region; where anchors crowd (an eyelid, a nostril) it can fold a few dense triangles.
// Each folding triangle's output is linear in the share of the correction it gets, so the share
// at which it keeps enough of its area is known (Stylizer::unfolding_share). The share is lowered
// around the fold alone, fading back to the whole correction within a reach of it (a fraction of
// the coarse edge length), so the anchors away from it still land where the coarse solve puts
// them. Scaling the folding regions' whole correction instead (as before) left the output 20 % off
// the anchors' motion at the median border anchor of a 30k head; 3 % with no scaling at all.
// Where reliefs keep finding new folds at their rims (a dense scan), what still folds after a few
// passes is patched instead: the output's displacement made harmonic around it (patch();
// Stylizer::kLocalPasses).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "transfer/skinning_pyramid.h"

namespace lanteri {

struct Fold {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // the folding triangle's centroid
  float radius = 0;               // its corners' largest distance from the centre
  float share = 1;                // the share of its corners' present correction it keeps
  std::vector<uint16_t> regions;  // its corners' blend regions
  std::array<int, 3> corners{};   // its vertices
  float depth = 1;                // how much of a patch it takes (FoldRelief::patch)
};

class FoldRelief {
 public:
  using Points = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
  // A grid of the vertices V in cells of `cell` (the first pass's reach): a relief reads only the
  // cells around its folds.
  FoldRelief(const Points& V, float cell);

  // Multiplies share[v] by 1 - (1 - fold.share) h(d / reach) w for each fold within reach of v
  // (d: v's distance past the fold's radius; h(u) = (1 - u^2)^2; w: v's blend weight of the
  // fold's regions). The fold's own corners blend only its regions, so they get fold.share; the
  // share is smooth at the reach and where the fold's regions' weights fade out, and a vertex
  // that blends none of them (across a gap: the lips) keeps its share. (Lowering every vertex
  // that blends them at all by the full h made a step where a region's blend weight ends.) A
  // share under `floor` becomes 0. Returns the vertices whose share changed (each once, grouped by
  // cell).
  // Slots of region `regions` and above are outside every region (no correction): w is over
  // the vertex's weight inside them.
  std::vector<int> relieve(const Points& V, const BlendWeights& weights, int regions,
                           const std::vector<Fold>& folds, float reach, float floor,
                           std::vector<float>& share) const;
  // Where the reliefs leave a fold (on a dense scan their rims keep folding new triangles), the
  // output's displacement from `reference` (V where null) around it is made harmonic: the
  // Stylizer passes the blend of the region transforms alone, so that a patch smooths the
  // anchor correction, which folds, and keeps the planarization, which a displacement from V
  // would smooth away too (a 30k head planarized fully: 1.48 mm of flatness, 2.20 with one).
  // Over the watched `faces` whose
  // corners all lie within the fold's radius + reach (the reach at least twice the fold's radius,
  // so that its corners' rings are inside), the cotangent Laplace equation with the displacement
  // as it is on the patch's rim: the corners of watched faces that reach out of the ball. Holes
  // inside (faces not watched, the mesh's own boundary) are free edges. Only pieces that hold a
  // fold and touch the rim are solved, and a piece whose solve fails is left as it was. A small
  // patch of smooth displacement does not fold, and the anchors outside it keep the coarse
  // motion exactly. Each vertex moves from its output to the patch's by the largest
  // fold.depth h(d / r) of the folds that reach it (d and h as in relieve(), r the fold's reach:
  // `reach`, or twice its radius where that is more), so a patch
  // grows from nothing as its fold shrinks. `kept` vertices stay where they are, but for the
  // folds' own corners (a fold would stay). Writes the vertices it moves into `out` and returns
  // them.
  std::vector<int> patch(const Points& V, const std::vector<std::array<int, 3>>& faces,
                         const std::vector<Fold>& folds, float reach, const std::vector<int>& kept,
                         Points& out,
                         const std::function<Eigen::RowVector3f(int)>& reference = {}) const;
  size_t bytes() const;

 private:
  // Calls fn(v) for each vertex within `radius` of `centre`.
  template <class Fn>
  void near(const Points& V, const Eigen::Vector3f& centre, float radius, Fn&& fn) const;
  uint64_t key(int x, int y, int z) const;
  Eigen::Vector3i cell_of(const Eigen::Vector3f& p) const;
  float cell_ = 1;
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  std::vector<uint64_t> keys_;      // occupied cells, sorted
  std::vector<uint32_t> begin_;     // per occupied cell, its first entry in vertices_ (+ the end)
  std::vector<uint32_t> vertices_;  // vertex ids by cell
};

}  // namespace lanteri
