// mesh/builtin.h: the built-in bust is a clean disc-shaped surface, mirror-symmetric, head-sized,
// with its landmarks where they belong on a face.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <string>

#include "mesh/builtin.h"
#include "mesh/mesh.h"
#include "test_meshes.h"

namespace lanteri {
namespace {

const std::vector<int> kLevels = {3, 4, 5, 6};

Vec3 at(const BuiltinHead& h, const std::string& landmark) {
  return h.V.row(h.landmarks.at(landmark)).transpose();
}

TEST(BuiltinHead, RefusesSubdivisionsOutsideItsRangeBeforeBuilding) {
  for (int bad : {kBuiltinHeadMinSubdivisions - 1, kBuiltinHeadMaxSubdivisions + 1, 30, -1}) {
    SCOPED_TRACE(bad);
    try {
      builtin_head(bad);
      FAIL() << "no error";
    } catch (const InputError& e) {
      const std::string range = "from " + std::to_string(kBuiltinHeadMinSubdivisions) + " to " +
                                std::to_string(kBuiltinHeadMaxSubdivisions);
      EXPECT_NE(std::string(e.what()).find(range), std::string::npos) << e.what();
    }
  }
}

TEST(BuiltinHead, ResolutionGrowsFourfoldPerSubdivision) {
  EXPECT_GT(test::head(5).V.rows(), 8000);
  EXPECT_LT(test::head(5).V.rows(), 12000);
  EXPECT_GT(test::head(6).V.rows(), 32000);
  EXPECT_LT(test::head(6).V.rows(), 45000);
  for (int sub : {3, 4, 5}) {
    const double ratio = double(test::head(sub + 1).V.rows()) / double(test::head(sub).V.rows());
    EXPECT_NEAR(ratio, 4.0, 0.25) << sub;
  }
}

// Manifold, one component, consistently oriented, no loose or degenerate parts, one boundary
// loop (the neck), and the closed-up surface encloses a positive volume (normals point out).
TEST(BuiltinHead, IsAnOrientedDiscOpenAtTheNeck) {
  for (int sub : kLevels) {
    SCOPED_TRACE("builtin_head(" + std::to_string(sub) + ")");
    const BuiltinHead& h = test::head(sub);
    const SurfaceTopology topo(h.F, int(h.V.rows()));
    const MeshReport r = analyze_mesh(h.V, h.F, topo);
    EXPECT_TRUE(r.manifold());
    EXPECT_EQ(r.components, 1);
    EXPECT_EQ(r.inconsistent_edges, 0);
    EXPECT_EQ(r.degenerate_faces, 0);
    EXPECT_EQ(r.loose_vertices, 0);
    EXPECT_GT(r.boundary_edges, 0);
    EXPECT_EQ(int(h.V.rows()) - int(topo.edges.size()) + int(h.F.rows()), 1);  // a disc
    // Volume of the surface closed by a fan to the neck's centre.
    const Vec3 o(0, 0, h.V.col(2).minCoeff());
    double volume = 0;
    for (Eigen::Index f = 0; f < h.F.rows(); ++f) {
      const Vec3 a = h.V.row(h.F(f, 0)).transpose() - o, b = h.V.row(h.F(f, 1)).transpose() - o,
                 c = h.V.row(h.F(f, 2)).transpose() - o;
      volume += a.dot(b.cross(c)) / 6.0;
    }
    EXPECT_GT(volume, 2500.0);  // cm^3: a head and a little neck
    EXPECT_LT(volume, 5500.0);
  }
}

// No fold-overs: neighbouring faces never turn back on each other (up to 140k vertices).
TEST(BuiltinHead, NeighbouringFacesDoNotFoldOver) {
  for (int sub : {3, 4, 5, 6, 7}) {
    SCOPED_TRACE("builtin_head(" + std::to_string(sub) + ")");
    const BuiltinHead& h = test::head(sub);
    const SurfaceTopology topo(h.F, int(h.V.rows()));
    const FaceGeometry g = face_geometry(h.V, h.F);
    int folds = 0;
    for (size_t e = 0; e < topo.edges.size(); ++e) {
      if (topo.edge_face_count(int(e)) != 2) continue;
      const int f0 = topo.edge_faces[size_t(topo.edge_face_offsets[e])];
      const int f1 = topo.edge_faces[size_t(topo.edge_face_offsets[e]) + 1];
      if (g.normal.row(f0).dot(g.normal.row(f1)) < -0.5) ++folds;
    }
    EXPECT_EQ(folds, 0);
  }
}

// Every vertex has its mirror image across x = 0, and the paired landmarks are mirror images.
TEST(BuiltinHead, IsMirrorSymmetric) {
  for (int sub : kLevels) {
    SCOPED_TRACE("builtin_head(" + std::to_string(sub) + ")");
    const BuiltinHead& h = test::head(sub);
    std::set<std::array<double, 3>> points;
    for (Eigen::Index v = 0; v < h.V.rows(); ++v) points.insert({h.V(v, 0), h.V(v, 1), h.V(v, 2)});
    int unmatched = 0;
    for (Eigen::Index v = 0; v < h.V.rows(); ++v)
      unmatched += !points.count({-h.V(v, 0), h.V(v, 1), h.V(v, 2)});
    EXPECT_EQ(unmatched, 0);
    for (const std::string name : {"inner_eye_corner", "outer_eye_corner", "brow_mid", "nose_wing",
                                   "mouth_corner", "ear_base"}) {
      const Vec3 l = at(h, name + "_l"), r = at(h, name + "_r");
      EXPECT_GT(l.x(), 0) << name;
      EXPECT_DOUBLE_EQ(l.x(), -r.x()) << name;
      EXPECT_DOUBLE_EQ(l.y(), r.y()) << name;
      EXPECT_DOUBLE_EQ(l.z(), r.z()) << name;
    }
  }
}

// Face along -y, z up, cm: a bust about 23-24 cm tall with the nose tip foremost.
// (Expected sizes: an average adult head, scaled by 0.93 as builtin.cpp says.)
TEST(BuiltinHead, IsAHeadSizedBustFacingMinusY) {
  for (int sub : kLevels) {
    SCOPED_TRACE("builtin_head(" + std::to_string(sub) + ")");
    const BuiltinHead& h = test::head(sub);
    const Vec3 lo = h.V.colwise().minCoeff(), hi = h.V.colwise().maxCoeff();
    EXPECT_NEAR(hi.z() - lo.z(), 23.7, 0.8);  // height
    EXPECT_NEAR(hi.y() - lo.y(), 20.2, 1.0);  // nose tip to the back of the skull
    EXPECT_NEAR(hi.x() - lo.x(), 17.1, 1.0);  // ear to ear
    if (sub >= 4) {
      EXPECT_LT(at(h, "nose_tip").y(), lo.y() + 0.1);  // the most forward point
    }
    EXPECT_LT(at(h, "nose_tip").y(), at(h, "chin_tip").y() - 1.0);
  }
}

// The fifteen landmarks, distinct, each where it belongs on the face.
TEST(BuiltinHead, LandmarksSitWhereTheyBelong) {
  const std::set<std::string> names = {
      "inner_eye_corner_l", "inner_eye_corner_r", "outer_eye_corner_l", "outer_eye_corner_r",
      "brow_mid_l",         "brow_mid_r",         "nose_bridge",        "nose_tip",
      "nose_wing_l",        "nose_wing_r",        "mouth_corner_l",     "mouth_corner_r",
      "chin_tip",           "ear_base_l",         "ear_base_r"};
  for (int sub : {4, 5, 6}) {
    SCOPED_TRACE("builtin_head(" + std::to_string(sub) + ")");
    const BuiltinHead& h = test::head(sub);
    std::set<std::string> got;
    std::set<int> vertices;
    for (const auto& [name, v] : h.landmarks) {
      got.insert(name);
      vertices.insert(v);
      EXPECT_GE(v, 0);
      EXPECT_LT(v, h.V.rows());
    }
    EXPECT_EQ(got, names);
    EXPECT_EQ(vertices.size(), names.size());  // no two on one vertex

    // Midline landmarks on the midline, top to bottom: bridge, tip, chin.
    for (const std::string name : {"nose_bridge", "nose_tip", "chin_tip"})
      EXPECT_EQ(at(h, name).x(), 0.0) << name;
    EXPECT_GT(at(h, "nose_bridge").z(), at(h, "nose_tip").z());
    EXPECT_GT(at(h, "nose_tip").z(), at(h, "mouth_corner_l").z());
    EXPECT_GT(at(h, "mouth_corner_l").z(), at(h, "chin_tip").z());

    // Eyes: corners set back in their sockets, behind the brow and the bridge of the nose, below
    // the brow, inner corners nearer the midline; about 2.5-3 cm from corner to corner.
    for (const std::string side : {"_l", "_r"}) {
      const Vec3 inner = at(h, "inner_eye_corner" + side), outer = at(h, "outer_eye_corner" + side),
                 brow = at(h, "brow_mid" + side);
      for (const Vec3& corner : {inner, outer}) {
        EXPECT_GT(corner.y(), brow.y() + 0.4) << side;
        EXPECT_GT(corner.y(), at(h, "nose_bridge").y() + 0.8) << side;
        EXPECT_LT(corner.z(), brow.z() - 1.0) << side;
        EXPECT_GT(corner.z(), at(h, "nose_tip").z() + 1.5) << side;
      }
      EXPECT_LT(std::abs(inner.x()), std::abs(outer.x())) << side;
      EXPECT_NEAR((outer - inner).norm(), 2.5, 0.4) << side;
      EXPECT_NEAR(inner.z(), outer.z(), 0.6) << side;
    }
    // The eyes are about one eye-width apart.
    EXPECT_NEAR(at(h, "inner_eye_corner_l").x() - at(h, "inner_eye_corner_r").x(), 3.4, 0.6);

    // Nose wings either side of the tip, behind it, as wide as the eyes are apart.
    const Vec3 wing = at(h, "nose_wing_l");
    EXPECT_GT(wing.y(), at(h, "nose_tip").y() + 1.0);
    EXPECT_NEAR(2 * wing.x(), 3.4, 0.6);
    EXPECT_NEAR(wing.z(), at(h, "nose_tip").z(), 2.0);

    // Mouth corners level, below the wings, about 5 cm apart, behind the lips' middle.
    const Vec3 mouth = at(h, "mouth_corner_l");
    EXPECT_EQ(mouth.z(), at(h, "mouth_corner_r").z());
    EXPECT_LT(mouth.z(), wing.z() - 2.0);
    EXPECT_NEAR(2 * mouth.x(), 4.6, 0.6);

    // Ear bases on the sides of the head, far behind the face, near eye-to-mouth height.
    const Vec3 ear = at(h, "ear_base_l");
    EXPECT_GT(ear.x(), 7.0);
    EXPECT_GT(ear.y(), at(h, "outer_eye_corner_l").y() + 6.0);
    EXPECT_LT(ear.z(), at(h, "outer_eye_corner_l").z());
    EXPECT_GT(ear.z(), mouth.z());
    EXPECT_NEAR(at(h, "ear_base_l").x() - at(h, "ear_base_r").x(), 14.5, 1.5);
  }
}

}  // namespace
}  // namespace lanteri
