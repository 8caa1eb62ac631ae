// The face template and its fit, on the template itself moved to another pose, scale and unit
// (exact ground truth), and on bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "mesh/spatial.h"
#include "regions/deformation_graph.h"
#include "regions/face_template.h"
#include "regions/template_fit.h"

using namespace lanteri;

TEST(FaceTemplate, HasItsPlanesAndLandmarks) {
  const FaceTemplate& t = face_template();
  EXPECT_EQ(t.planes.size(), 32u);
  EXPECT_EQ(t.labels.size(), size_t(t.F.rows()));
  std::vector<int> faces(32, 0);
  for (int l : t.labels) {
    ASSERT_GE(l, -1);
    ASSERT_LT(l, 32);
    if (l >= 0) ++faces[size_t(l)];
  }
  for (int k = 0; k < 32; ++k) EXPECT_GT(faces[size_t(k)], 10) << t.planes[size_t(k)];
  EXPECT_EQ(t.landmarks.size(), landmark_names().size());
  EXPECT_NEAR(t.head_height, 22.0, 1.5);  // cm, chin to crown
}

// The chin tip is the pogonion, the chin's most projecting point, about 15 mm above the bottom of
// the jaw line (Multi-PIE's point 8), from which the head height is measured.
TEST(FaceTemplate, ChinTipIsThePogonionAboveTheJawLine) {
  const FaceTemplate& t = face_template();
  const Vec3 chin = landmark_position(t.V, t.F, t.landmarks.at("chin_tip"));
  const double jaw_line = t.V.col(2).maxCoeff() - t.head_height;
  EXPECT_NEAR(chin.x(), 0.0, 0.05);
  EXPECT_GT(chin.z() - jaw_line, 1.0);  // cm; 1.50 now, 0 with the chin tip at point 8
  EXPECT_LT(chin.z() - jaw_line, 2.0);
  const Vec3 mouth = landmark_position(t.V, t.F, t.landmarks.at("mouth_corner_l"));
  EXPECT_LT(chin.z(), mouth.z() - 1.0);  // well below the mouth
}

// The plane fields a fit reads inside the triangles give each triangle's centre its own plane
// (but along the face's outline, which they draw through the triangles), and mirror images get
// twin planes.
TEST(FaceTemplate, PlaneFieldsAgreeWithTheTrianglesAndMirror) {
  const FaceTemplate& t = face_template();
  const Vec3 centre = Vec3::Constant(1.0 / 3.0);
  int differ = 0, inner_differ = 0;
  for (int f = 0; f < int(t.F.rows()); ++f) {
    const int plane = template_plane_at(t, f, centre);
    if (plane == t.labels[size_t(f)]) continue;
    ++differ;
    inner_differ += plane >= 0 && t.labels[size_t(f)] >= 0;
  }
  EXPECT_LT(differ, t.F.rows() / 100);         // 173 of 19,819, along the outline
  EXPECT_LE(inner_differ, t.F.rows() / 1000);  // 10: where planes' seeds are about equally far
  // A point and its mirror image: the left plane there and its right twin (or one midline plane).
  const SurfaceIndex index(t.V, t.F);
  int mirrored = 0, checked = 0;
  for (int f = 0; f < int(t.F.rows()); f += 7) {
    const Vec3 p = (t.V.row(t.F(f, 0)) + t.V.row(t.F(f, 1)) + t.V.row(t.F(f, 2))) / 3.0;
    if (std::abs(p.x()) < 0.05) continue;
    const SurfacePoint q = index.closest(Vec3(-p.x(), p.y(), p.z()));
    const int a = template_plane_at(t, f, centre), b = template_plane_at(t, q.face, q.barycentric);
    ++checked;
    mirrored += a < 0 ? b < 0 : b >= 0 && t.twin[size_t(a)] == b;
  }
  EXPECT_GE(mirrored, checked - checked / 200) << checked;
}

TEST(DeformationGraph, StartsAtRestAndFollowsATranslation) {
  const FaceTemplate& t = face_template();
  DeformationGraph g(t.V, 2.0);
  std::vector<DeformationGraph::Target> targets;
  const Vec3 shift(0.3, -0.2, 0.5);
  for (Eigen::Index v = 0; v < t.V.rows(); v += 7) {
    DeformationGraph::Target target;
    target.binding = g.bind(t.V.row(v));
    EXPECT_LT((g.deform(target.binding) - target.binding.rest).norm(), 1e-12);
    target.target = target.binding.rest + shift;
    target.point = 1.0;
    targets.push_back(target);
  }
  g.fit(targets, DeformationGraph::Regularization{}, 10);
  for (const auto& target : targets)
    EXPECT_LT((g.deform(target.binding) - target.target).norm(), 1e-4);
}

// The template in mm, turned 15 degrees and moved: the fit finds its own planes and landmarks.
TEST(TemplateFit, FindsTheTemplateInAnotherPoseAndUnit) {
  const FaceTemplate& t = face_template();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.26, Vec3(0.3, 1.0, 0.2).normalized()).matrix();
  const Vec3 move(40, -25, 310);
  MatrixX3d V(t.V.rows(), 3);
  for (Eigen::Index v = 0; v < V.rows(); ++v)
    V.row(v) = (10.0 * (R * t.V.row(v).transpose()) + move);
  const SurfaceTopology topo(t.F, int(V.rows()));
  const TemplateFitResult r = fit_face_template(V, t.F, topo, TemplateFitOptions{});
  EXPECT_TRUE(r.fit.warnings.empty());
  EXPECT_NEAR(r.fit.head_height, 10 * t.head_height, 5.0);
  double agree = 0, total = 0;
  for (size_t f = 0; f < r.labels.size(); ++f)
    if (t.labels[f] >= 0) total += 1, agree += r.labels[f] == t.labels[f];
  // 88% measured: the border smoothing and the fit's sliding along the surface move borders.
  EXPECT_GT(agree / total, 0.85);
  for (const auto& l : r.landmarks) {
    const Vec3 truth = 10.0 * (R * landmark_position(t.V, t.F, t.landmarks.at(l.name))) + move;
    EXPECT_LT((l.position - truth).norm(), 5.0) << l.name;  // mm (ear base: 4 mm)
  }
}

TEST(TemplateFit, BadInputSaysWhatToDo) {
  const FaceTemplate& t = face_template();
  const SurfaceTopology topo(t.F, int(t.V.rows()));
  TemplateFitOptions o;
  o.forward = o.up;
  EXPECT_THROW(fit_face_template(t.V, t.F, topo, o), InputError);
  o = TemplateFitOptions{};
  o.landmarks["nose"] = Vec3::Zero();
  EXPECT_THROW(fit_face_template(t.V, t.F, topo, o), InputError);
  EXPECT_THROW(parse_axis("up"), InputError);
  EXPECT_EQ(parse_axis("-Y"), Vec3(0, -1, 0));
  EXPECT_THROW(fit_face_template(t.V, t.F, topo, TemplateFitOptions{},
                                 [](double f, const std::string&) { return f < 0.1; }),
               Cancelled);
}
