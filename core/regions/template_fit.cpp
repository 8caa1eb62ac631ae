#include "regions/template_fit.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>

#include "mesh/spatial.h"
#include "regions/deformation_graph.h"
#include "regions/face_template.h"

namespace lanteri {
namespace {

// Tolerances of the fit, as fractions of the template's head height (chin to crown, ~22 cm).
constexpr double kRigidReach = 0.25;  // first correspondences of the similarity fit
constexpr double kRigidReachFinal = 0.05;
constexpr double kFitReach = 0.10;  // first correspondences of the non-rigid fit
constexpr double kFitReachFinal = 0.03;
constexpr double kNodeSpacing = 0.065;  // deformation graph nodes
constexpr double kLabelReach = 0.06;    // scan faces farther than this from the template: outside
constexpr double kOutsideKept = 0.01;   // outside patches over this share of the area stay outside
constexpr double kInlier = 0.03;        // a template point "found" the scan within this
constexpr double kDataMargin = 0.045;   // the non-rigid fit's data: the face and this much around
constexpr double kMaxNormalAngleCos = 0.5;  // correspondences within 60 degrees
// How far a face bends once the best similarity is out: 1-2% of the head height on the test
// scans, 4% on a sculpted bust (Nefertiti), 7% on the ogre, 11% on the bunny.
constexpr double kMaxBending = 0.05;
constexpr int kFitStride = 2;          // every second template vertex is a data point
constexpr int kStepsPerIteration = 2;  // Levenberg-Marquardt steps per correspondence update
// Data and regularization weights of the non-rigid fit: point-to-plane with a little
// point-to-point (more lets the face slide to the nearest scan vertices), E_rot and E_reg from 50
// halved at each step down to these floors.
constexpr double kPointWeight = 0.02, kPlaneWeight = 1.0;
constexpr double kRotationFloor = 0.2, kSmoothnessFloor = 0.2;

// The user landmarks that steer the alignment and the fit: all but the ear bases. The template
// has no ears (scripts/make_face_template.py: its ear bases lie on its smooth sides, where an ear
// would join), so an artist's ear base, on their scan's tragus, can sit centimetres from it: on
// the built-in bust, 3.3 cm below and behind. Given to the alignment, the built-in bust's
// fifteen landmarks turned the start far enough that 42 % of the face found the bust before
// bending (a warning that it may not be a face). The ear bases still come back as given.
std::map<std::string, Vec3> steering_landmarks(const std::map<std::string, Vec3>& landmarks) {
  std::map<std::string, Vec3> out;
  for (const auto& [name, p] : landmarks)
    if (name.rfind("ear_base", 0) != 0) out.emplace(name, p);
  return out;
}

// Template frame -> scan frame: y = s R x + t.
struct Similarity {
  double s = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vec3 t = Vec3::Zero();
  Vec3 to_scan(const Vec3& x) const { return s * (R * x) + t; }
  Vec3 to_template(const Vec3& y) const { return R.transpose() * (y - t) / s; }
  static Similarity from_matrix(const Eigen::Matrix4d& M) {
    Similarity S;
    const Eigen::Matrix3d A = M.topLeftCorner<3, 3>();
    S.s = std::cbrt(A.determinant());
    S.R = A / S.s;
    S.t = M.topRightCorner<3, 1>();
    return S;
  }
};

// The scan as the fit sees it: normals, which vertices lie at (or next to) its open boundary, and
// a KD-tree of its vertices.
struct Scan {
  const MatrixX3d& V;
  const MatrixX3i& F;
  MatrixX3d normals;
  std::vector<char> near_boundary;
  PointIndex index;
  Scan(const MatrixX3d& V_, const MatrixX3i& F_, const SurfaceTopology& topo)
      : V(V_), F(F_), normals(vertex_normals(V_, F_)), index(V_) {
    std::vector<char> on(size_t(V.rows()), 0);
    for (size_t e = 0; e < topo.edges.size(); ++e)
      if (topo.edge_face_count(int(e)) == 1)
        on[size_t(topo.edges[e][0])] = on[size_t(topo.edges[e][1])] = 1;
    near_boundary = on;
    for (int v = 0; v < topo.nV; ++v)
      if (on[size_t(v)])
        for (int k = topo.vertex_vertex_offsets[size_t(v)];
             k < topo.vertex_vertex_offsets[size_t(v) + 1]; ++k)
          near_boundary[size_t(topo.vertex_vertices[size_t(k)])] = 1;
  }
};

// A template point and the scan point it pulls toward (both in the template frame).
struct Match {
  int sample = -1;
  Vec3 target, normal;
  double distance = 0;
};

// Closest scan vertex of each template point X (with normals N), pruned by distance, normal
// angle and the scan's open boundary (Li et al. 2009, Section 4).
std::vector<Match> match(const Scan& scan, const Similarity& S, const MatrixX3d& X,
                         const MatrixX3d& N, double reach) {
  std::vector<Match> all(size_t(X.rows()));
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const int v = scan.index.nearest(S.to_scan(X.row(i)));
    Match m;
    m.target = S.to_template(scan.V.row(v));
    m.normal = S.R.transpose() * scan.normals.row(v).transpose();
    m.distance = (m.target - X.row(i).transpose()).norm();
    if (!scan.near_boundary[size_t(v)] && m.distance < reach &&
        m.normal.dot(N.row(i)) > kMaxNormalAngleCos)
      m.sample = int(i);
    all[size_t(i)] = m;
  }
  std::vector<Match> kept;
  for (const Match& m : all)
    if (m.sample >= 0) kept.push_back(m);
  return kept;
}

// Which template vertices lie on the face (touch a labelled face).
std::vector<char> face_vertices(const FaceTemplate& tpl) {
  std::vector<char> on(size_t(tpl.V.rows()), 0);
  for (Eigen::Index f = 0; f < tpl.F.rows(); ++f)
    if (tpl.labels[size_t(f)] >= 0)
      for (int k = 0; k < 3; ++k) on[size_t(tpl.F(f, k))] = 1;
  return on;
}

// The indices whose mask entry is set.
std::vector<int> marked(const std::vector<char>& mask) {
  std::vector<int> out;
  for (int i = 0; i < int(mask.size()); ++i)
    if (mask[size_t(i)]) out.push_back(i);
  return out;
}

// Share of the template's face vertices that found the scan within `within`.
double coverage(const std::vector<Match>& matches, const std::vector<char>& on_face,
                double within) {
  const double face = double(std::count(on_face.begin(), on_face.end(), 1));
  double found = 0;
  for (const Match& m : matches)
    if (on_face[size_t(m.sample)] && m.distance < within) found += 1;
  return found / std::max(1.0, face);
}

// Template points the similarity fit matches: every third vertex, its normal, and whether it lies
// on the face.
struct RigidSamples {
  MatrixX3d X, N;
  std::vector<char> on_face;
  explicit RigidSamples(const FaceTemplate& tpl) {
    const MatrixX3d normals = vertex_normals(tpl.V, tpl.F);
    const auto face = face_vertices(tpl);
    const Eigen::Index n = (tpl.V.rows() + 2) / 3;
    X.resize(n, 3);
    N.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      X.row(i) = tpl.V.row(3 * i);
      N.row(i) = normals.row(3 * i);
      on_face.push_back(face[size_t(3 * i)]);
    }
  }
  // The samples on the face alone.
  RigidSamples face_only() const {
    RigidSamples out;
    out.X.resize(std::count(on_face.begin(), on_face.end(), 1), 3);
    out.N.resize(out.X.rows(), 3);
    Eigen::Index k = 0;
    for (Eigen::Index i = 0; i < X.rows(); ++i)
      if (on_face[size_t(i)]) out.X.row(k) = X.row(i), out.N.row(k++) = N.row(i);
    out.on_face.assign(size_t(k), 1);
    return out;
  }

 private:
  RigidSamples() = default;
};

// Similarity ICP with trimming: Umeyama on the closest 85% of the pruned pairs.
Similarity refine_similarity(const Scan& scan, const FaceTemplate& tpl, const RigidSamples& T,
                             Similarity S, int iterations, double reach0, double reach1) {
  const double H = tpl.head_height;
  for (int it = 0; it < iterations; ++it) {
    const double a = iterations > 1 ? double(it) / (iterations - 1) : 1.0;
    auto m = match(scan, S, T.X, T.N, H * (reach0 + a * (reach1 - reach0)));
    if (m.size() < 10) break;
    std::sort(m.begin(), m.end(),
              [](const Match& x, const Match& y) { return x.distance < y.distance; });
    m.resize(std::max<size_t>(10, size_t(0.85 * double(m.size()))));
    Eigen::Matrix3Xd src(3, Eigen::Index(m.size())), dst(3, Eigen::Index(m.size()));
    for (size_t i = 0; i < m.size(); ++i) {
      src.col(Eigen::Index(i)) = T.X.row(m[i].sample).transpose();
      dst.col(Eigen::Index(i)) = S.to_scan(m[i].target);
    }
    S = Similarity::from_matrix(Eigen::umeyama(src, dst, true));
  }
  return S;
}

// The rotation taking the template's axes (x left, -y forward, z up) to the scan's.
Eigen::Matrix3d axes_rotation(const Vec3& up_in, const Vec3& forward_in) {
  const Vec3 up = up_in.normalized();
  if (!(up_in.norm() > 0) || !(forward_in.norm() > 0))
    throw InputError("the up and forward axes must not be zero");
  if (std::abs(up.dot(forward_in.normalized())) > 0.1)
    throw InputError("the up and forward axes must be perpendicular (e.g. --up z --forward -y)");
  const Vec3 forward = (forward_in - forward_in.dot(up) * up).normalized();
  Eigen::Matrix3d R;
  R.col(0) = up.cross(forward);  // the subject's left
  R.col(1) = -forward;
  R.col(2) = up;
  return R;
}

double percentile(std::vector<double> x, double q) {
  if (x.empty()) return 0.0;
  const size_t k = std::min(x.size() - 1, size_t(q * double(x.size() - 1)));
  std::nth_element(x.begin(), x.begin() + long(k), x.end());
  return x[k];
}

// Starting similarities from the declared axes and the scan's extent: the width sets the
// scale, the top of the head, the front and the middle set the translation. The scan may carry
// more than a head (shoulders, a crown, hair), so a few smaller scales, lower positions and
// +-15 degree turns are tried too.
std::vector<Similarity> initial_guesses(const Scan& scan, const FaceTemplate& tpl,
                                        const Eigen::Matrix3d& R) {
  auto extent = [](const MatrixX3d& P, const Eigen::Matrix3d& Rt) {
    std::vector<double> x(size_t(P.rows())), y(x.size()), z(x.size());
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      const Vec3 p = Rt * P.row(i).transpose();
      x[size_t(i)] = p[0], y[size_t(i)] = p[1], z[size_t(i)] = p[2];
    }
    const double x0 = percentile(x, 0.02), x1 = percentile(x, 0.98);
    return std::array<double, 4>{x1 - x0, 0.5 * (x0 + x1), percentile(y, 0.002),
                                 percentile(z, 0.998)};
  };
  const auto es = extent(scan.V, R.transpose());
  const auto et = extent(tpl.V, Eigen::Matrix3d::Identity());
  const double s0 = es[0] / et[0];
  double bottom = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < scan.V.rows(); ++i)
    bottom = std::min(bottom, R.col(2).dot(scan.V.row(i).transpose()));
  const double height = es[3] - bottom;
  std::vector<Similarity> out;
  for (double f : {0.6, 0.75, 0.9, 1.1})
    for (double drop = 0; drop <= 0.61 * height; drop += 0.1 * height) {
      Similarity S;
      S.s = s0 * f;
      S.R = R;
      S.t = R * Vec3(es[1] - S.s * et[1], es[2] - S.s * et[2], es[3] - S.s * et[3] - drop);
      out.push_back(S);
    }
  return out;
}

// The start turned by +-15 degrees about the template's vertical and lateral axes.
std::vector<Similarity> turned(const Similarity& S, const FaceTemplate& tpl) {
  const Vec3 centre = tpl.V.colwise().mean();
  std::vector<Similarity> out = {S};
  const double a = 15.0 * M_PI / 180.0;
  for (int axis = 0; axis < 2; ++axis)
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Matrix3d P =
          Eigen::AngleAxisd(sign * a, axis ? Vec3::UnitX() : Vec3::UnitZ()).toRotationMatrix();
      Similarity T = S;
      T.R = S.R * P;
      T.t = S.t + S.s * S.R * (centre - P * centre);
      out.push_back(T);
    }
  return out;
}

struct Alignment {
  Similarity S;
  double coverage = 0;  // after the similarity fit alone
};

Alignment align(const Scan& scan, const FaceTemplate& tpl, const TemplateFitOptions& options) {
  const RigidSamples N(tpl);
  const double H = tpl.head_height;
  // A start is scored by the share of the template's face that lies close on the scan: a smooth
  // surface such as a crown or a shoulder takes the face's outline but not its relief.
  auto score = [&](const Similarity& S) {
    return coverage(match(scan, S, N.X, N.N, kInlier * H), N.on_face, 0.5 * kInlier * H);
  };
  Alignment best;
  const auto steering = steering_landmarks(options.landmarks);
  if (steering.size() >= 3) {
    // From the user's landmarks: Umeyama from the template's to theirs.
    Eigen::Matrix3Xd src(3, Eigen::Index(steering.size())), dst = src;
    int i = 0;
    for (const auto& [name, p] : steering) {
      src.col(i) = landmark_position(tpl.V, tpl.F, tpl.landmarks.at(name));
      dst.col(i++) = p;
    }
    best.S = Similarity::from_matrix(Eigen::umeyama(src, dst, true));
    best.S = refine_similarity(scan, tpl, N, best.S, 10, kRigidReachFinal * 2, kRigidReachFinal);
    best.coverage = score(best.S);
    return best;
  }
  // Every start a few steps; the three best, each also turned, further; the best to the end.
  std::vector<std::pair<double, Similarity>> starts;
  for (const Similarity& guess :
       initial_guesses(scan, tpl, axes_rotation(options.up, options.forward))) {
    const Similarity S =
        refine_similarity(scan, tpl, N, guess, 4, kRigidReach, kRigidReachFinal * 3);
    starts.push_back({score(S), S});
  }
  std::sort(starts.begin(), starts.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  best.coverage = -1;
  for (size_t k = 0; k < std::min<size_t>(3, starts.size()); ++k)
    for (const Similarity& start : turned(starts[k].second, tpl)) {
      const Similarity S =
          refine_similarity(scan, tpl, N, start, 8, kRigidReachFinal * 3, kRigidReachFinal);
      const double c = score(S);
      if (c > best.coverage) best = {S, c};
    }
  best.S = refine_similarity(scan, tpl, N, best.S, 10, kRigidReachFinal * 2, kRigidReachFinal);
  // Last, on the face alone: the back of the head and the neck, which scans often lack or carry
  // hair and shoulders on, no longer tilt it.
  best.S = refine_similarity(scan, tpl, N.face_only(), best.S, 10, kRigidReachFinal * 2,
                             kRigidReachFinal);
  best.coverage = score(best.S);
  return best;
}

struct NonrigidFit {
  MatrixX3d X;                            // fitted template vertices, template frame
  std::map<std::string, Vec3> landmarks;  // fitted template landmarks, template frame
  double coverage = 0;
  double bending = 0;  // 95th percentile of how far the face bent, over head height
};

// The template vertices whose matches drive the non-rigid fit: the face and a margin around it.
// The rest of the template (crown, back of the head, neck) is carried along by the graph's
// regularization: scans lack it or differ there (hair, shoulders, a cut), and fitting it pulls
// the face: on a scan without the back of the head the chin slid up by 11 mm.
std::vector<char> face_and_margin(const FaceTemplate& tpl, const std::vector<int>& face,
                                  double margin) {
  MatrixX3d P(Eigen::Index(face.size()), 3);
  for (size_t i = 0; i < face.size(); ++i) P.row(Eigen::Index(i)) = tpl.V.row(face[i]);
  const PointIndex index(P);
  std::vector<char> out(size_t(tpl.V.rows()), 0);
  for (Eigen::Index v = 0; v < tpl.V.rows(); ++v) {
    double d2 = 0;
    index.nearest(tpl.V.row(v), &d2);
    out[size_t(v)] = d2 < margin * margin;
  }
  return out;
}

// How far the face had to bend from the aligned template (a face bends little), once the
// similarity that best carries the template's face onto the fitted one X is taken out: the 95th
// percentile over the face vertices, over the head height.
double bending(const FaceTemplate& tpl, const MatrixX3d& X, const std::vector<int>& face) {
  Eigen::Matrix3Xd rest(3, Eigen::Index(face.size())), fitted(3, rest.cols());
  for (size_t i = 0; i < face.size(); ++i) {
    rest.col(Eigen::Index(i)) = tpl.V.row(face[i]).transpose();
    fitted.col(Eigen::Index(i)) = X.row(face[i]).transpose();
  }
  const Similarity moved = Similarity::from_matrix(Eigen::umeyama(rest, fitted, true));
  std::vector<double> bent;
  for (Eigen::Index i = 0; i < rest.cols(); ++i)
    bent.push_back((fitted.col(i) - moved.to_scan(rest.col(i))).norm() / tpl.head_height);
  return percentile(bent, 0.95);
}

// Embedded deformation fit (Li et al. 2009): point-to-plane + point-to-point data terms over
// pruned closest points, user landmarks, and E_rot / E_reg halved at each step.
NonrigidFit fit_nonrigid(const Scan& scan, const Similarity& S, const FaceTemplate& tpl,
                         const TemplateFitOptions& options, const ProgressStage& progress) {
  const double H = tpl.head_height;
  DeformationGraph graph(tpl.V, kNodeSpacing * H);
  std::vector<DeformationGraph::Binding> bindings(size_t(tpl.V.rows()));
  for (Eigen::Index v = 0; v < tpl.V.rows(); ++v) bindings[size_t(v)] = graph.bind(tpl.V.row(v));
  std::vector<DeformationGraph::Target> user;
  for (const auto& [name, p] : steering_landmarks(options.landmarks)) {
    DeformationGraph::Target t;
    t.binding = graph.bind(landmark_position(tpl.V, tpl.F, tpl.landmarks.at(name)));
    t.target = S.to_template(p);
    t.point = 50.0;
    user.push_back(t);
  }
  const auto on_face = face_vertices(tpl);
  const std::vector<int> face = marked(on_face);
  const auto data = face_and_margin(tpl, face, kDataMargin * H);
  auto deformed = [&] {
    MatrixX3d X(tpl.V.rows(), 3);
    for (Eigen::Index v = 0; v < X.rows(); ++v) X.row(v) = graph.deform(bindings[size_t(v)]);
    return X;
  };
  NonrigidFit out;
  const int n = std::max(1, options.iterations);
  for (int it = 0; it < n; ++it) {
    const double a = n > 1 ? double(it) / (n - 1) : 1.0;
    const MatrixX3d X = deformed();
    const MatrixX3d N = vertex_normals(X, tpl.F);
    const double reach = H * (kFitReach + a * (kFitReachFinal - kFitReach));
    const auto matches = match(scan, S, X, N, reach);
    std::vector<DeformationGraph::Target> targets = user;
    for (const Match& m : matches) {
      if (m.sample % kFitStride || !data[size_t(m.sample)]) continue;
      DeformationGraph::Target t;
      t.binding = bindings[size_t(m.sample)];
      t.target = m.target;
      t.normal = m.normal;
      t.point = kPointWeight;
      t.plane = kPlaneWeight;
      targets.push_back(t);
    }
    DeformationGraph::Regularization reg;
    reg.smoothness = std::max(kSmoothnessFloor, 50.0 * std::pow(0.5, it));
    reg.rotation = std::max(kRotationFloor, 50.0 * std::pow(0.5, it));
    graph.fit(targets, reg, kStepsPerIteration);
    progress.report(double(it + 1) / n);
  }
  out.X = deformed();
  out.coverage = coverage(match(scan, S, out.X, vertex_normals(out.X, tpl.F), kInlier * H), on_face,
                          kInlier * H);
  out.bending = bending(tpl, out.X, face);
  for (const auto& [name, l] : tpl.landmarks)
    out.landmarks[name] = graph.deform(graph.bind(landmark_position(tpl.V, tpl.F, l)));
  return out;
}

// Each scan face takes the plane of the closest point on the fitted template (labels); faces far
// from it or facing away stay outside, but keep that plane as `nearest`.
struct TransferredLabels {
  std::vector<int> labels, nearest;
};
TransferredLabels transfer_labels(const Scan& scan, const Similarity& S, const FaceTemplate& tpl,
                                  const MatrixX3d& X, const SurfaceIndex& fitted) {
  const FaceGeometry scan_faces = face_geometry(scan.V, scan.F);
  const FaceGeometry tpl_faces = face_geometry(X, tpl.F);
  TransferredLabels out;
  out.labels.assign(size_t(scan.F.rows()), -1);
  out.nearest.assign(size_t(scan.F.rows()), -1);
  const double reach = kLabelReach * tpl.head_height;
#pragma omp parallel for schedule(dynamic, 1024)
  for (Eigen::Index f = 0; f < scan.F.rows(); ++f) {
    const SurfacePoint p = fitted.closest(S.to_template(scan_faces.centroid.row(f)));
    const Vec3 n = S.R.transpose() * scan_faces.normal.row(f).transpose();
    out.nearest[size_t(f)] = template_plane_at(tpl, p.face, p.barycentric);
    if (p.distance < reach && n.dot(tpl_faces.normal.row(p.face)) > 0.0)
      out.labels[size_t(f)] = out.nearest[size_t(f)];
  }
  return out;
}

// Connected patches of equal label (across manifold edges).
std::vector<int> label_patches(const std::vector<int>& labels, const SurfaceTopology& topo,
                               int* count) {
  std::vector<int> patch(labels.size(), -1);
  int n = 0;
  for (int f0 = 0; f0 < topo.nF; ++f0) {
    if (patch[size_t(f0)] >= 0) continue;
    std::vector<int> stack = {f0};
    patch[size_t(f0)] = n;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const int g = topo.face_across(f, k);
        if (g >= 0 && patch[size_t(g)] < 0 && labels[size_t(g)] == labels[size_t(f)]) {
          patch[size_t(g)] = n;
          stack.push_back(g);
        }
      }
    }
    ++n;
  }
  *count = n;
  return patch;
}

// Each plane keeps its largest patch (outside keeps every patch over 1% of the area); the
// islands are handed to the neighbours they touch, breadth-first.
void merge_islands(std::vector<int>& labels, const SurfaceTopology& topo,
                   const Eigen::VectorXd& area) {
  int n = 0;
  const std::vector<int> patch = label_patches(labels, topo, &n);
  std::vector<double> patch_area(size_t(n), 0.0);
  std::vector<int> patch_label(size_t(n), -1);
  for (int f = 0; f < topo.nF; ++f) {
    patch_area[size_t(patch[size_t(f)])] += area[f];
    patch_label[size_t(patch[size_t(f)])] = labels[size_t(f)];
  }
  const double total = area.sum();
  std::map<int, int> largest;
  for (int p = 0; p < n; ++p) {
    auto it = largest.find(patch_label[size_t(p)]);
    if (it == largest.end() || patch_area[size_t(p)] > patch_area[size_t(it->second)])
      largest[patch_label[size_t(p)]] = p;
  }
  std::vector<char> keep(size_t(n), 0);
  for (int p = 0; p < n; ++p)
    keep[size_t(p)] = largest[patch_label[size_t(p)]] == p ||
                      (patch_label[size_t(p)] < 0 && patch_area[size_t(p)] > kOutsideKept * total);
  std::queue<int> queue;
  std::vector<char> assigned(labels.size(), 0);
  for (int f = 0; f < topo.nF; ++f)
    if (keep[size_t(patch[size_t(f)])]) assigned[size_t(f)] = 1, queue.push(f);
  while (!queue.empty()) {
    const int f = queue.front();
    queue.pop();
    for (int k = 0; k < 3; ++k) {
      const int g = topo.face_across(f, k);
      if (g >= 0 && !assigned[size_t(g)]) {
        assigned[size_t(g)] = 1;
        labels[size_t(g)] = labels[size_t(f)];
        queue.push(g);
      }
    }
  }
  for (int f = 0; f < topo.nF; ++f)
    if (!assigned[size_t(f)]) labels[size_t(f)] = -1;  // a part of the mesh with no kept patch
}

// Majority filter: a face whose neighbours mostly agree on another label takes it, so borders
// follow the planes instead of zig-zagging along single triangles.
void smooth_borders(std::vector<int>& labels, const SurfaceTopology& topo, int passes) {
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<int> next = labels;
    for (int f = 0; f < topo.nF; ++f) {
      int g[3];
      for (int k = 0; k < 3; ++k) g[k] = topo.face_across(f, k);
      for (int k = 0; k < 3; ++k) {
        const int a = g[k], b = g[(k + 1) % 3];
        if (a >= 0 && b >= 0 && labels[size_t(a)] == labels[size_t(b)] &&
            labels[size_t(a)] != labels[size_t(f)]) {
          next[size_t(f)] = labels[size_t(a)];
          break;
        }
      }
    }
    labels.swap(next);
  }
}

// Outside patches too small to keep, enclosed by the face (a nostril's inside, a scan's fold,
// faces the template does not reach), take the plane of their closest template point, which is
// where the face's geometry puts them; the island merge would hand them to whichever plane its
// breadth-first fill reached first (on a symmetric head, 3 cm2 more nose wing on one side).
void fill_small_outside(std::vector<int>& labels, const std::vector<int>& nearest,
                        const SurfaceTopology& topo, const Eigen::VectorXd& area) {
  int n = 0;
  const std::vector<int> patch = label_patches(labels, topo, &n);
  std::vector<double> patch_area(size_t(n), 0.0);
  for (int f = 0; f < topo.nF; ++f) patch_area[size_t(patch[size_t(f)])] += area[f];
  const double total = area.sum();
  for (int f = 0; f < topo.nF; ++f)
    if (labels[size_t(f)] < 0 && patch_area[size_t(patch[size_t(f)])] <= kOutsideKept * total)
      labels[size_t(f)] = nearest[size_t(f)];
}

// Label clean-up (Section 4.1): each plane one connected patch, borders smoothed.
void clean_labels(std::vector<int>& labels, const std::vector<int>& nearest,
                  const SurfaceTopology& topo, const Eigen::VectorXd& area) {
  fill_small_outside(labels, nearest, topo, area);
  merge_islands(labels, topo, area);
  smooth_borders(labels, topo, 3);
  merge_islands(labels, topo, area);  // smoothing may cut a thin patch in two
}

std::vector<FoundLandmark> transfer_landmarks(const Scan& scan, const Similarity& S,
                                              const NonrigidFit& fit,
                                              const TemplateFitOptions& options) {
  const SurfaceIndex surface(scan.V, scan.F);
  std::vector<FoundLandmark> out;
  for (const std::string& name : landmark_names()) {
    auto user = options.landmarks.find(name);
    const Vec3 p =
        user != options.landmarks.end() ? user->second : S.to_scan(fit.landmarks.at(name));
    const SurfacePoint s = surface.closest(p);
    FoundLandmark l;
    l.name = name;
    l.position = s.point;
    l.face = s.face;
    l.barycentric = s.barycentric;
    int k = 0;
    s.barycentric.maxCoeff(&k);
    l.vertex = scan.F(s.face, k);
    out.push_back(l);
  }
  return out;
}

FitQuality measure_fit(const Scan& scan, const Similarity& S, const FaceTemplate& tpl,
                       const std::vector<int>& labels, const SurfaceIndex& fitted,
                       double rigid_coverage, const NonrigidFit& nonrigid) {
  const double fit_coverage = nonrigid.coverage;
  std::vector<char> on_face(size_t(scan.V.rows()), 0);
  for (Eigen::Index f = 0; f < scan.F.rows(); ++f)
    if (labels[size_t(f)] >= 0)
      for (int k = 0; k < 3; ++k) on_face[size_t(scan.F(f, k))] = 1;
  const std::vector<int> verts = marked(on_face);
  std::vector<double> d(verts.size());
#pragma omp parallel for schedule(static)
  for (long i = 0; i < long(verts.size()); ++i)
    d[size_t(i)] = S.s * fitted.closest(S.to_template(scan.V.row(verts[size_t(i)]))).distance;
  FitQuality q;
  q.scale = S.s;
  q.head_height = S.s * tpl.head_height;
  q.coverage = fit_coverage;
  q.bending = nonrigid.bending;
  double sum2 = 0;
  for (double x : d) sum2 += x * x;
  q.rms = d.empty() ? 0.0 : std::sqrt(sum2 / double(d.size()));
  q.p95 = percentile(d, 0.95);
  q.rms_relative = q.rms / q.head_height;
  q.p95_relative = q.p95 / q.head_height;
  auto pct = [](double x) { return std::to_string(int(std::lround(100 * x))) + "%"; };
  if (rigid_coverage < 0.5 || fit_coverage < 0.6)
    q.warnings.push_back("the face template found only " + pct(rigid_coverage) +
                         " of itself on this mesh before bending and " + pct(fit_coverage) +
                         " after: it may not be a face, or the up/forward axes are wrong (check "
                         "--up/--forward, or give three landmarks)");
  else if (q.bending > kMaxBending)
    q.warnings.push_back("the face template had to bend by " + pct(q.bending) +
                         " of the head height to fit: it may not be a face, or not a whole "
                         "one; check the labels, or give three landmarks");
  else if (q.p95_relative > 0.05)
    q.warnings.push_back("the face template fits loosely (95% of the face within " +
                         pct(q.p95_relative) +
                         " of the head height): check the labels, or give "
                         "three landmarks");
  return q;
}

void check_landmark_names(const std::map<std::string, Vec3>& landmarks) {
  const auto& names = landmark_names();
  for (const auto& [name, p] : landmarks) {
    if (std::find(names.begin(), names.end(), name) == names.end())
      throw InputError("unknown landmark '" + name +
                       "': use one of inner_eye_corner_l/_r, "
                       "outer_eye_corner_l/_r, brow_mid_l/_r, nose_bridge, nose_tip, "
                       "nose_wing_l/_r, mouth_corner_l/_r, chin_tip, ear_base_l/_r");
    if (!p.allFinite())
      throw InputError("landmark '" + name + "' has a NaN or infinite coordinate");
  }
}

}  // namespace

Vec3 parse_axis(const std::string& axis) {
  std::string a;
  for (char c : axis) a += char(std::tolower(static_cast<unsigned char>(c)));
  double sign = 1;
  if (!a.empty() && (a[0] == '-' || a[0] == '+')) {
    sign = a[0] == '-' ? -1 : 1;
    a = a.substr(1);
  }
  if (a == "x") return sign * Vec3::UnitX();
  if (a == "y") return sign * Vec3::UnitY();
  if (a == "z") return sign * Vec3::UnitZ();
  throw InputError("axis '" + axis + "' is not one of x, y, z, -x, -y, -z");
}

TemplateFitResult fit_face_template(const MatrixX3d& V, const MatrixX3i& F,
                                    const SurfaceTopology& topo, const TemplateFitOptions& options,
                                    const Progress& progress) {
  check_arrays(V, F);
  check_landmark_names(options.landmarks);
  axes_rotation(options.up, options.forward);  // checks the axes before any work
  const ProgressStage aligning(progress, 0.0, 0.2, "aligning the template");
  const ProgressStage fitting(progress, 0.2, 0.85, "fitting the template");
  const ProgressStage labelling(progress, 0.85, 0.95, "labelling the planes");
  const ProgressStage finding(progress, 0.95, 1.0, "finding the landmarks");
  const FaceTemplate& tpl = face_template();
  aligning.report(0);
  const Scan scan(V, F, topo);
  const Alignment aligned = align(scan, tpl, options);
  fitting.report(0);
  const NonrigidFit fit = fit_nonrigid(scan, aligned.S, tpl, options, fitting);
  labelling.report(0);
  const SurfaceIndex fitted(fit.X, tpl.F);
  TemplateFitResult out;
  TransferredLabels transferred = transfer_labels(scan, aligned.S, tpl, fit.X, fitted);
  out.labels = std::move(transferred.labels);
  clean_labels(out.labels, transferred.nearest, topo, face_geometry(V, F).area);
  out.region_names = tpl.planes;
  finding.report(0);
  out.landmarks = transfer_landmarks(scan, aligned.S, fit, options);
  out.fit = measure_fit(scan, aligned.S, tpl, out.labels, fitted, aligned.coverage, fit);
  out.fitted_template.resize(fit.X.rows(), 3);
  for (Eigen::Index v = 0; v < fit.X.rows(); ++v)
    out.fitted_template.row(v) = aligned.S.to_scan(fit.X.row(v));
  out.template_faces = tpl.F;
  finding.report(1);
  return out;
}

}  // namespace lanteri
