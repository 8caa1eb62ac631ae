// transfer/fold_relief.h: the share of the anchor correction drops around a fold, and only there;
// what still folds takes a harmonic patch of the output's displacement, and only there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "test_meshes.h"
#include "transfer/fold_relief.h"

namespace lanteri {
namespace {

using MatrixX3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
constexpr int kN = 20;  // grid(20): 21 x 21 vertices 1 apart

// Each vertex of the left half (x < 10) blends region 0 alone, of the right half region 1.
BlendWeights halves(const MatrixX3f& V) {
  BlendWeights w;
  w.region.assign(size_t(V.rows()) * BlendWeights::kSlots, 0);
  w.weight.assign(size_t(V.rows()) * BlendWeights::kSlots, 0);
  for (int v = 0; v < int(V.rows()); ++v) {
    w.region[size_t(v) * BlendWeights::kSlots] = V(v, 0) < 10 ? 0 : 1;
    w.weight[size_t(v) * BlendWeights::kSlots] = 65535;
  }
  return w;
}

// A fold on the face (i, j)-(i+1, j)-(i+1, j+1) of the grid, of regions `regions`.
Fold fold_at(const MatrixX3f& V, int i, int j, float share, std::vector<uint16_t> regions) {
  const int a = test::grid_vertex(kN, i, j), b = test::grid_vertex(kN, i + 1, j),
            c = test::grid_vertex(kN, i + 1, j + 1);
  Fold f;
  f.centre = (V.row(a) + V.row(b) + V.row(c)).transpose() / 3.0f;
  for (int v : {a, b, c}) f.radius = std::max(f.radius, (V.row(v).transpose() - f.centre).norm());
  f.share = share;
  f.regions = std::move(regions);
  f.corners = {a, b, c};
  return f;
}

TEST(FoldRelief, TheFoldKeepsItsShareAndTheShareComesBackWithinTheReach) {
  const MatrixX3f V = test::grid(kN).V.cast<float>();
  const BlendWeights w = halves(V);
  const Fold fold = fold_at(V, 4, 10, 0.4f, {0});
  const float reach = 3.0f;
  // The grid's cells only sort the vertices: any size finds the same ones.
  for (float cell : {0.7f, 50.0f}) {
    std::vector<float> other(size_t(V.rows()), 1.0f);
    const FoldRelief coarse(V, cell);
    std::vector<int> got = coarse.relieve(V, w, 2, {fold}, reach, 0.05f, other);
    std::vector<float> share(size_t(V.rows()), 1.0f);
    std::vector<int> want = FoldRelief(V, reach).relieve(V, w, 2, {fold}, reach, 0.05f, share);
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    EXPECT_EQ(got, want);
    EXPECT_EQ(other, share) << "cells of " << cell;
  }
  std::vector<float> share(size_t(V.rows()), 1.0f);
  std::vector<int> changed = FoldRelief(V, reach).relieve(V, w, 2, {fold}, reach, 0.05f, share);
  std::sort(changed.begin(), changed.end());
  for (int v :
       {test::grid_vertex(kN, 4, 10), test::grid_vertex(kN, 5, 10), test::grid_vertex(kN, 5, 11)})
    EXPECT_FLOAT_EQ(share[size_t(v)], 0.4f) << "corner " << v;
  std::vector<int> expected;
  for (int v = 0; v < int(V.rows()); ++v) {
    const float d = (V.row(v).transpose() - fold.centre).norm() - fold.radius;
    SCOPED_TRACE("vertex " + std::to_string(v) + " at " + std::to_string(d) + " past the fold");
    if (d >= reach) {
      EXPECT_EQ(share[size_t(v)], 1.0f);
      continue;
    }
    EXPECT_GE(share[size_t(v)], 0.4f - 1e-6f);
    // (1 - u^2)^2, u = d / reach: smooth, and back to 1 at the reach.
    const float u = std::max(d, 0.0f) / reach;
    EXPECT_NEAR(share[size_t(v)], 1.0f - 0.6f * (1 - u * u) * (1 - u * u), 1e-5f);
    if (share[size_t(v)] < 1.0f) expected.push_back(v);
  }
  EXPECT_EQ(changed, expected);
  EXPECT_GT(changed.size(), 20u);  // the relief spreads past the fold's own corners
}

TEST(FoldRelief, OnlyTheVerticesThatBlendTheFoldsRegionsTakeLess) {
  // A fold of region 0 at the halves' border: within the reach, the right half (region 1 alone,
  // like the far side of a gap between the lips) keeps all of its correction.
  const MatrixX3f V = test::grid(kN).V.cast<float>();
  const BlendWeights w = halves(V);
  std::vector<float> share(size_t(V.rows()), 1.0f);
  FoldRelief(V, 4.0f).relieve(V, w, 2, {fold_at(V, 8, 10, 0.5f, {0})}, 4.0f, 0.05f, share);
  int lowered = 0;
  for (int v = 0; v < int(V.rows()); ++v) {
    if (V(v, 0) >= 10) EXPECT_EQ(share[size_t(v)], 1.0f) << "vertex " << v;
    lowered += share[size_t(v)] < 1.0f;
  }
  EXPECT_GT(lowered, 10);
}

TEST(FoldRelief, TheShareFadesWithTheFoldsRegionsBlendWeight) {
  // Region 0's weight falls from 1 at x = 8 to 0 at x = 12, region 1 takes the rest: a fold of
  // region 0 lowers each vertex by that weight, so the share meets 1 where region 0 ends, with no
  // step (lowering every vertex that blends region 0 at all by the full amount made one there).
  const MatrixX3f V = test::grid(kN).V.cast<float>();
  BlendWeights w = halves(V);
  for (int v = 0; v < int(V.rows()); ++v) {
    const float w0 = std::clamp((12.0f - V(v, 0)) / 4.0f, 0.0f, 1.0f);
    const size_t at = size_t(v) * BlendWeights::kSlots;
    w.region[at] = 0, w.weight[at] = uint16_t(std::lround(w0 * 65535));
    w.region[at + 1] = 1, w.weight[at + 1] = uint16_t(65535 - w.weight[at]);
  }
  const Fold fold = fold_at(V, 8, 10, 0.3f, {0});
  const float reach = 8.0f;
  std::vector<float> share(size_t(V.rows()), 1.0f);
  FoldRelief(V, reach).relieve(V, w, 2, {fold}, reach, 0.05f, share);
  for (int i = 0; i <= kN; ++i) {
    const int v = test::grid_vertex(kN, i, 10);
    const float d = std::max((V.row(v).transpose() - fold.centre).norm() - fold.radius, 0.0f);
    const float u = d / reach, h = (1 - u * u) * (1 - u * u);
    const float w0 = std::clamp((12.0f - float(i)) / 4.0f, 0.0f, 1.0f);
    EXPECT_NEAR(share[size_t(v)], 1.0f - 0.7f * h * w0, 1e-4f) << "x = " << i;
    if (i > 0)
      EXPECT_LT(std::abs(share[size_t(v)] - share[size_t(test::grid_vertex(kN, i - 1, 10))]), 0.2f)
          << "a step at x = " << i;
    if (i >= 12) EXPECT_EQ(share[size_t(v)], 1.0f) << "x = " << i;
  }
}

TEST(FoldRelief, WeightOutsideEveryRegionDoesNotSpareTheFold) {
  // Each vertex blends region 0 at half its weight and the outside (slot region 2 of 2
  // regions, which has no correction) at the other half: the fold's corners still get its share.
  const MatrixX3f V = test::grid(kN).V.cast<float>();
  BlendWeights w = halves(V);
  for (int v = 0; v < int(V.rows()); ++v) {
    const size_t at = size_t(v) * BlendWeights::kSlots;
    w.region[at] = 0, w.weight[at] = 32768;
    w.region[at + 1] = 2, w.weight[at + 1] = 32767;
  }
  std::vector<float> share(size_t(V.rows()), 1.0f);
  FoldRelief(V, 2.0f).relieve(V, w, 2, {fold_at(V, 4, 4, 0.5f, {0})}, 2.0f, 0.05f, share);
  EXPECT_FLOAT_EQ(share[size_t(test::grid_vertex(kN, 4, 4))], 0.5f);
}

TEST(FoldRelief, FoldsMultiplyAndASmallShareBecomesNone) {
  const MatrixX3f V = test::grid(kN).V.cast<float>();
  const BlendWeights w = halves(V);
  const FoldRelief relief(V, 2.0f);
  std::vector<float> share(size_t(V.rows()), 1.0f);
  const int corner = test::grid_vertex(kN, 4, 4);
  relief.relieve(V, w, 2, {fold_at(V, 4, 4, 0.5f, {0})}, 2.0f, 0.05f, share);
  EXPECT_FLOAT_EQ(share[size_t(corner)], 0.5f);
  // A second pass over the same face (its share now halved): the shares multiply.
  relief.relieve(V, w, 2, {fold_at(V, 4, 4, 0.5f, {0})}, 2.0f, 0.05f, share);
  EXPECT_FLOAT_EQ(share[size_t(corner)], 0.25f);
  // Under the floor: nothing of the correction is left.
  relief.relieve(V, w, 2, {fold_at(V, 4, 4, 0.1f, {0})}, 2.0f, 0.05f, share);
  EXPECT_EQ(share[size_t(corner)], 0.0f);
  // No folds, or no reach: nothing changes.
  const std::vector<float> before = share;
  EXPECT_TRUE(relief.relieve(V, w, 2, {}, 2.0f, 0.05f, share).empty());
  EXPECT_TRUE(
      relief.relieve(V, w, 2, {fold_at(V, 10, 10, 0.5f, {0, 1})}, 0.0f, 0.05f, share).empty());
  EXPECT_EQ(share, before);
}

// The grid's faces as the Stylizer watches them.
std::vector<std::array<int, 3>> watched(const MatrixX3i& F) {
  std::vector<std::array<int, 3>> out;
  for (int f = 0; f < int(F.rows()); ++f) out.push_back({F(f, 0), F(f, 1), F(f, 2)});
  return out;
}

// An output that moves the grid by a linear map, with vertex (10, 10) pushed 3 cells along +x:
// the faces around it fold over.
struct PushedGrid {
  test::NamedMesh mesh = test::grid(kN);
  MatrixX3f V = mesh.V.cast<float>();
  MatrixX3f moved;
  int pushed = test::grid_vertex(kN, 10, 10);
  PushedGrid() {
    moved = V;
    for (int v = 0; v < int(V.rows()); ++v) moved.row(v) += linear(V.row(v));
    moved(pushed, 0) += 3.0f;
  }
  static Eigen::RowVector3f linear(const Eigen::RowVector3f& x) {
    return {0.1f * x[0] + 0.05f * x[1], -0.03f * x[0], 0.02f * x[0] + 0.04f * x[1]};
  }
  int flipped(const MatrixX3f& P) const {
    int n = 0;
    for (int f = 0; f < int(mesh.F.rows()); ++f) {
      const auto a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
      const Eigen::Vector3f r = (V.row(b) - V.row(a)).cross(V.row(c) - V.row(a));
      const Eigen::Vector3f p = (P.row(b) - P.row(a)).cross(P.row(c) - P.row(a));
      n += r.dot(p) < 0;
    }
    return n;
  }
};

TEST(FoldPatch, APatchUnfoldsTheFoldAndLeavesTheRestWhereItWas) {
  PushedGrid g;
  ASSERT_GT(g.flipped(g.moved), 0);
  const Fold fold = fold_at(g.V, 10, 10, 0.0f, {0});  // a face of the pushed vertex
  const float reach = 3.0f;
  MatrixX3f out = g.moved;
  const std::vector<int> changed =
      FoldRelief(g.V, reach).patch(g.V, watched(g.mesh.F), {fold}, reach, {}, out);
  EXPECT_EQ(g.flipped(out), 0);
  EXPECT_GT(changed.size(), 10u);
  // The cotangent Laplacian of a flat grid keeps linear functions: the patch gives the pushed
  // vertex back the linear map's displacement.
  EXPECT_LT((out.row(g.pushed) - g.V.row(g.pushed) - PushedGrid::linear(g.V.row(g.pushed))).norm(),
            1e-4f);
  for (int v = 0; v < int(g.V.rows()); ++v) {
    const float d = (g.V.row(v).transpose() - fold.centre).norm() - fold.radius;
    const bool listed = std::find(changed.begin(), changed.end(), v) != changed.end();
    if (d >= reach) {  // outside the ball: untouched, and not listed
      EXPECT_EQ(out.row(v), g.moved.row(v)) << "vertex " << v;
      EXPECT_FALSE(listed) << "vertex " << v;
    } else if (!listed) {
      EXPECT_EQ(out.row(v), g.moved.row(v)) << "vertex " << v << " is not listed but moved";
    }
  }
}

TEST(FoldPatch, AReachUnderAnEdgeStillTakesTheFoldsRings) {
  // The reach is at least twice the fold's radius: with a tenth of an edge, the pushed vertex's
  // ring would all be rim, and nothing could move.
  PushedGrid g;
  MatrixX3f out = g.moved;
  const auto changed = FoldRelief(g.V, 3.0f).patch(
      g.V, watched(g.mesh.F), {fold_at(g.V, 10, 10, 0.0f, {0})}, 0.1f, {}, out);
  EXPECT_FALSE(changed.empty());
  EXPECT_EQ(g.flipped(out), 0);
}

TEST(FoldPatch, APatchGrowsWithItsFoldsDepth) {
  // Depth 0 (a face that still keeps a fifth of its area): nothing moves; depth 1/2: the fold's
  // own corners move half way to the patch, so a patch grows from nothing as its fold shrinks.
  PushedGrid g;
  Fold fold = fold_at(g.V, 10, 10, 0.0f, {0});
  const FoldRelief relief(g.V, 3.0f);
  const Eigen::RowVector3f want = g.V.row(g.pushed) + PushedGrid::linear(g.V.row(g.pushed));
  fold.depth = 0.0f;
  MatrixX3f out = g.moved;
  EXPECT_TRUE(relief.patch(g.V, watched(g.mesh.F), {fold}, 3.0f, {}, out).empty());
  EXPECT_EQ(out, g.moved);
  fold.depth = 0.5f;
  relief.patch(g.V, watched(g.mesh.F), {fold}, 3.0f, {}, out);
  EXPECT_LT((out.row(g.pushed) - 0.5f * (want + g.moved.row(g.pushed))).norm(), 1e-4f);
}

TEST(FoldPatch, KeptVerticesStayAndAHoleInsideIsNoRim) {
  PushedGrid g;
  const Fold fold = fold_at(g.V, 10, 10, 0.0f, {0});
  const FoldRelief relief(g.V, 3.0f);
  // A kept vertex (a landmark's) stays where the output put it, unless it is a corner of the
  // fold itself (the fold would stay): here (11, 9) stays, and the pushed vertex, a corner, is
  // mended all the same.
  const int kept = test::grid_vertex(kN, 11, 9);
  MatrixX3f out = g.moved;
  out(kept, 1) += 0.25f;  // off the linear map: the patch would move it back
  const MatrixX3f before = out;
  relief.patch(g.V, watched(g.mesh.F), {fold}, 3.0f, {kept, g.pushed}, out);
  EXPECT_EQ(out.row(kept), before.row(kept));
  EXPECT_LT((out.row(g.pushed) - g.V.row(g.pushed) - PushedGrid::linear(g.V.row(g.pushed))).norm(),
            0.2f);
  // Faces the Stylizer does not watch (needles) leave holes: their edges are free, not rim (the
  // rim is the corners of watched faces that reach out of the ball), so a fold whose corners
  // touch one is still mended.
  std::vector<std::array<int, 3>> faces = watched(g.mesh.F), holed;
  const int hole = test::grid_vertex(kN, 9, 10);
  for (const auto& t : faces)
    if (t[0] != hole && t[1] != hole && t[2] != hole) holed.push_back(t);
  out = g.moved;
  relief.patch(g.V, holed, {fold}, 6.0f, {}, out);
  EXPECT_EQ(g.flipped(out), 0);
  // Off the linear map by 2 % of the push (the hole's free edge bends the harmonic field).
  EXPECT_LT((out.row(g.pushed) - g.V.row(g.pushed) - PushedGrid::linear(g.V.row(g.pushed))).norm(),
            0.1f);
}

}  // namespace
}  // namespace lanteri
