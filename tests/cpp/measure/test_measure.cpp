// measure/: eye-socket depth on hand-placed landmarks, planes of a cube, and the identity.
#include "measure/measure.h"
#include "test_meshes.h"

namespace lanteri::test {
namespace {

// A face looking along +Z, brows and chin in the plane z = 0, eye corners `depth` behind it;
// ears 10 apart. Mouth corners and nose bridge make a plane z = 1 (x, y free).
std::map<std::string, Vec3> face_points(double depth) {
  return {{"brow_mid_l", {2, 4, 0}},
          {"brow_mid_r", {-2, 4, 0}},
          {"chin_tip", {0, -6, 0}},
          {"inner_eye_corner_l", {1, 3, -depth}},
          {"inner_eye_corner_r", {-1, 3, -depth}},
          {"outer_eye_corner_l", {3, 3, -2 * depth}},
          {"outer_eye_corner_r", {-3, 3, -2 * depth}},
          {"nose_bridge", {0, 3.5, 1}},
          {"mouth_corner_l", {2, -3, 1}},
          {"mouth_corner_r", {-2, -3, 1}},
          {"ear_base_l", {5, 2, -5}},
          {"ear_base_r", {-5, 2, -5}}};
}

TEST(EyeSocketDepth, DistanceToThePlaneOverTheEarDistance) {
  for (double depth : {0.0, 0.5, 2.0}) {
    const auto d = eye_socket_depth(face_points(depth));
    ASSERT_EQ(d.size(), 4u);
    EXPECT_NEAR(d.at("A"), depth / 10, 1e-12);
    EXPECT_NEAR(d.at("B"), 2 * depth / 10, 1e-12);
    EXPECT_NEAR(d.at("C"), (1 + depth) / 10, 1e-12);
    EXPECT_NEAR(d.at("D"), (1 + 2 * depth) / 10, 1e-12);
  }
}

TEST(EyeSocketDepth, MissingLandmarksAreNamedNotGuessed) {
  auto points = face_points(1);
  points.erase("chin_tip");
  std::vector<std::string> missing;
  const auto d = eye_socket_depth(points, &missing);
  EXPECT_EQ(d.size(), 2u);  // C and D need no chin
  ASSERT_EQ(missing.size(), 2u);
  EXPECT_NE(missing[0].find("chin_tip"), std::string::npos);
}

TEST(PlaneMeasures, CubeFacesAreFlatAndMeetAtRightAngles) {
  const NamedMesh c = cube();
  const FaceGeometry g = face_geometry(c.V, c.F);
  std::vector<int> labels;  // one label per side, from the face normal
  for (Eigen::Index f = 0; f < c.F.rows(); ++f) {
    Eigen::Index axis;
    g.normal.row(f).cwiseAbs().maxCoeff(&axis);
    labels.push_back(int(2 * axis + (g.normal(f, axis) > 0)));
  }
  const PlaneMeasures p = plane_measures(c.V, c.F, labels, bounding_box_diagonal(c.V));
  EXPECT_EQ(p.regions, 6);
  EXPECT_EQ(p.adjacent_pairs, 12);
  EXPECT_NEAR(p.mean_angle_deg, 90, 1e-9);
  EXPECT_NEAR(p.flatness_rms, 0, 1e-12);
}

TEST(Measure, TheReferenceItselfChangesNothing) {
  for (const NamedMesh& m : small_corpus()) {
    std::vector<int> labels(size_t(m.F.rows()), 0);
    const Measurements same = measure(m.V, m.F, {}, &m.V, &labels);
    ASSERT_TRUE(same.change.has_value()) << m.name;
    EXPECT_EQ(same.change->displacement_max, 0) << m.name;
    EXPECT_EQ(same.change->flipped, 0) << m.name;
    EXPECT_EQ(same.change->max_abs_angle_change_deg, 0) << m.name;
  }
}

TEST(Measure, AGridMirroredInItsPlaneFlipsEveryTriangle) {
  for (const NamedMesh& m : {grid(4), grid(7, 0.3)}) {
    MatrixX3d mirrored = m.V;
    mirrored.col(0) *= -1;  // in-plane mirror: the same sheet, every triangle now facing -z
    const Measurements c = measure(mirrored, m.F, {}, &m.V, nullptr);
    EXPECT_EQ(c.change->flipped, m.F.rows()) << m.name;
    EXPECT_EQ(c.change->well_shaped, m.F.rows()) << m.name;  // right isosceles: 45 degrees
  }
}

TEST(Measure, MismatchedArraysAreInputErrors) {
  const NamedMesh c = cube();
  const MatrixX3d fewer = c.V.topRows(4);
  EXPECT_THROW(measure(c.V, c.F, {}, &fewer), InputError);
  const std::vector<int> short_labels(3, 0);
  EXPECT_THROW(measure(c.V, c.F, {}, nullptr, &short_labels), InputError);
}

}  // namespace
}  // namespace lanteri::test
