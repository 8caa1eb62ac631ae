// regions/vsa.h: Variational Shape Approximation (L2,1).
#include <gtest/gtest.h>

#include <cmath>

#include "regions/vsa.h"
#include "test_meshes.h"

namespace lanteri {
namespace {

using test::NamedMesh;

VsaResult run_vsa(const NamedMesh& m, int K, unsigned seed = 0) {
  const SurfaceTopology topo(m.F, int(m.V.rows()));
  VsaOptions o;
  o.regions = K;
  o.seed = seed;
  return segment_vsa(m.V, m.F, topo, o);
}

// K regions, every face labelled, each region one connected patch (checked by our own BFS),
// unit proxy normals, distortion finite and small.
void expect_valid_segmentation(const NamedMesh& m, const VsaResult& r, int K) {
  const SurfaceTopology topo(m.F, int(m.V.rows()));
  ASSERT_EQ(r.labels.size(), size_t(m.F.rows()));
  std::vector<int> faces(size_t(K), 0);
  for (int l : r.labels) {
    ASSERT_GE(l, 0);
    ASSERT_LT(l, K);
    ++faces[size_t(l)];
  }
  for (int k = 0; k < K; ++k) {
    EXPECT_GT(faces[size_t(k)], 0) << "region " << k << " is empty";
    EXPECT_EQ(test::count_patches(topo, r.labels, k), 1) << "region " << k << " is not connected";
  }
  ASSERT_EQ(r.proxy_normals.rows(), K);
  for (int k = 0; k < K; ++k) EXPECT_NEAR(r.proxy_normals.row(k).norm(), 1.0, 1e-9) << k;
  EXPECT_TRUE(std::isfinite(r.distortion));
  EXPECT_GE(r.distortion, 0.0);
  // |n_t - N|^2 <= 4; a 24-plane fit of a smooth surface is far below that.
  EXPECT_LT(r.distortion, 0.5);
  EXPECT_GE(r.iterations, 1);
}

TEST(Vsa, TwentyFourConnectedRegionsOnBuiltinHead) {
  for (int sub : {3, 4}) {
    const NamedMesh m{"builtin_head(" + std::to_string(sub) + ")", test::head(sub).V,
                      test::head(sub).F};
    SCOPED_TRACE(m.name);
    expect_valid_segmentation(m, run_vsa(m, 24), 24);
  }
}

TEST(Vsa, TwentyFourConnectedRegionsOnSharedModels) {
  LANTERI_REQUIRE_SHARED();
  for (const char* file : {"stanford-bunny.obj", "fandisk.obj"}) {
    SCOPED_TRACE(file);
    const NamedMesh m = test::shared_model(file);
    expect_valid_segmentation(m, run_vsa(m, 24), 24);
  }
}

TEST(Vsa, MoreRegionsFitBetter) {
  const NamedMesh m{"builtin_head(4)", test::head(4).V, test::head(4).F};
  const double d8 = run_vsa(m, 8).distortion, d24 = run_vsa(m, 24).distortion,
               d64 = run_vsa(m, 64).distortion;
  EXPECT_LT(d24, d8);
  EXPECT_LT(d64, d24);
}

TEST(Vsa, SameSeedSameLabels) {
  for (const auto& m : test::segmentation_corpus(false)) {
    SCOPED_TRACE(m.name);
    for (unsigned seed : {0u, 7u}) {
      const VsaResult a = run_vsa(m, 24, seed), b = run_vsa(m, 24, seed);
      EXPECT_EQ(a.labels, b.labels);
      EXPECT_EQ(a.distortion, b.distortion);
    }
  }
}

TEST(Vsa, LabelsDoNotDependOnUnits) {
  std::vector<NamedMesh> corpus = test::segmentation_corpus(false);
  corpus.push_back(test::cube());
  for (const auto& m : corpus) {
    SCOPED_TRACE(m.name);
    const int K = std::min<int>(24, int(m.F.rows()) / 2);
    const VsaResult base = run_vsa(m, K);
    for (double s : {1e-3, 1e3}) {
      NamedMesh scaled = m;
      scaled.V *= s;
      const VsaResult r = run_vsa(scaled, K);
      EXPECT_EQ(r.labels, base.labels) << "scale " << s;
      EXPECT_NEAR(r.distortion, base.distortion, 1e-9) << "scale " << s;
    }
  }
}

TEST(Vsa, RegionCountOutOfRangeThrows) {
  for (const auto& m : test::small_corpus()) {
    SCOPED_TRACE(m.name);
    const int nF = int(m.F.rows());
    EXPECT_THROW(run_vsa(m, 0), InputError);
    EXPECT_THROW(run_vsa(m, -3), InputError);
    EXPECT_THROW(run_vsa(m, nF + 1), InputError);
    const VsaResult one = run_vsa(m, 1);
    EXPECT_EQ(one.labels, std::vector<int>(size_t(nF), 0));
    EXPECT_NO_THROW(run_vsa(m, nF));
  }
}

TEST(Vsa, MorePartsThanRegionsThrows) {
  const NamedMesh two = test::two_triangles();
  try {
    run_vsa(two, 1);
    ADD_FAILURE() << "two parts, one region accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("separate parts"), std::string::npos) << e.what();
  }
  // One region per part works, and each part is its own region.
  const VsaResult r = run_vsa(two, 2);
  EXPECT_NE(r.labels[0], r.labels[1]);
}

// Fandisk is CAD: its planes meet at crisp creases, and VSA's borders must find them.
// Progress goes 0 -> 1 without stepping back, once per seed and per iteration; a "stop" answer
// ends the segmentation with Cancelled at that very call.
TEST(Vsa, ReportsProgressAndCancels) {
  const NamedMesh head{"builtin_head(4)", test::head(4).V, test::head(4).F};
  const SurfaceTopology topo(head.F, int(head.V.rows()));
  VsaOptions o;
  std::vector<double> seen;
  const Progress record = [&](double f, const std::string& stage) {
    EXPECT_FALSE(stage.empty());
    seen.push_back(f);
    return true;
  };
  const VsaResult r = segment_vsa(head.V, head.F, topo, o, record);
  ASSERT_GE(seen.size(), size_t(o.regions + r.iterations));
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  for (size_t i = 1; i < seen.size(); ++i) EXPECT_LE(seen[i - 1], seen[i]) << i;
  EXPECT_EQ(segment_vsa(head.V, head.F, topo, o).labels, r.labels);  // progress changes nothing

  for (int stop_at : {1, o.regions + 2}) {
    int calls = 0;
    const Progress stop = [&](double, const std::string&) { return ++calls < stop_at; };
    EXPECT_THROW(segment_vsa(head.V, head.F, topo, o, stop), Cancelled);
    EXPECT_EQ(calls, stop_at);
  }
}

TEST(Vsa, FandiskBordersFollowCreases) {
  LANTERI_REQUIRE_SHARED();
  const NamedMesh m = test::shared_model("fandisk.obj");
  const SurfaceTopology topo(m.F, int(m.V.rows()));
  const VsaResult r = run_vsa(m, 24);
  const FaceGeometry g = face_geometry(m.V, m.F);
  const double crease = std::cos(30.0 * M_PI / 180.0);
  int edges = 0, sharp = 0, border = 0, sharp_border = 0;
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    if (topo.edge_face_count(int(e)) != 2) continue;
    const int f0 = topo.edge_faces[size_t(topo.edge_face_offsets[e])];
    const int f1 = topo.edge_faces[size_t(topo.edge_face_offsets[e]) + 1];
    const bool is_sharp = g.normal.row(f0).dot(g.normal.row(f1)) < crease;
    const bool is_border = r.labels[size_t(f0)] != r.labels[size_t(f1)];
    ++edges;
    sharp += is_sharp;
    border += is_border;
    sharp_border += is_sharp && is_border;
  }
  ASSERT_GT(sharp, 0);
  ASSERT_GT(border, 0);
  const double share_all = double(sharp) / edges, share_border = double(sharp_border) / border;
  RecordProperty("sharp_share_all", std::to_string(share_all));
  RecordProperty("sharp_share_border", std::to_string(share_border));
  EXPECT_GE(share_border, 5.0 * share_all)
      << "sharp edges: " << share_all * 100 << "% of all edges, " << share_border * 100
      << "% of border edges";
}

}  // namespace
}  // namespace lanteri
