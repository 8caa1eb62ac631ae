#include "measure/measure.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>

namespace lanteri {

namespace {

// One of Section 3.1's depth measures: a midpoint of two eye corners to a plane through three
// landmarks.
struct DepthMeasure {
  const char* name;
  const char* corner_l;
  const char* corner_r;
  std::array<const char*, 3> plane;
};

const std::vector<DepthMeasure>& depth_measures() {
  static const std::vector<DepthMeasure> all = {
      {"A", "inner_eye_corner_l", "inner_eye_corner_r", {"brow_mid_l", "brow_mid_r", "chin_tip"}},
      {"B", "outer_eye_corner_l", "outer_eye_corner_r", {"brow_mid_l", "brow_mid_r", "chin_tip"}},
      {"C",
       "inner_eye_corner_l",
       "inner_eye_corner_r",
       {"nose_bridge", "mouth_corner_l", "mouth_corner_r"}},
      {"D",
       "outer_eye_corner_l",
       "outer_eye_corner_r",
       {"nose_bridge", "mouth_corner_l", "mouth_corner_r"}},
  };
  return all;
}

std::map<std::string, Vec3> landmark_points(const MatrixX3d& V, const MatrixX3i& F,
                                            const std::map<std::string, Landmark>& landmarks) {
  std::map<std::string, Vec3> points;
  for (const auto& [name, l] : landmarks) points[name] = landmark_position(V, F, l);
  return points;
}

// Smallest interior angle of triangle f, in degrees (0 for a degenerate one).
double smallest_angle_deg(const MatrixX3d& V, const MatrixX3i& F, Eigen::Index f) {
  double smallest = 180;
  for (int k = 0; k < 3; ++k) {
    const Vec3 p = V.row(F(f, k));
    const Vec3 a = Vec3(V.row(F(f, (k + 1) % 3))) - p, b = Vec3(V.row(F(f, (k + 2) % 3))) - p;
    if (a.norm() == 0 || b.norm() == 0) return 0;
    smallest = std::min(smallest, angle_between(a, b));
  }
  return smallest;
}

// What the planes' measures need from F and the labels alone (shared by both meshes).
struct LabelLayout {
  std::vector<int> ids;                            // labels >= 0, sorted
  std::vector<std::pair<int, int>> region_vertex;  // (label, vertex), each once
  std::vector<std::array<int, 2>> pairs;           // labels sharing an edge, i < j
};

LabelLayout label_layout(const MatrixX3i& F, const std::vector<int>& labels) {
  LabelLayout layout;
  std::vector<std::pair<uint64_t, int>> edge_label;  // (edge key, label) of every face corner
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int r = labels[size_t(f)];
    if (r < 0) continue;
    for (int k = 0; k < 3; ++k) {
      const uint64_t a = uint64_t(F(f, k)), b = uint64_t(F(f, (k + 1) % 3));
      edge_label.push_back({std::min(a, b) << 32 | std::max(a, b), r});
      layout.region_vertex.push_back({r, F(f, k)});
    }
    layout.ids.push_back(r);
  }
  auto sort_unique = [](auto& v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  };
  sort_unique(layout.ids);
  sort_unique(layout.region_vertex);
  sort_unique(edge_label);
  for (size_t i = 0; i < edge_label.size();) {  // labels around one edge: a sorted run
    size_t j = i;
    while (j < edge_label.size() && edge_label[j].first == edge_label[i].first) ++j;
    for (size_t a = i; a < j; ++a)
      for (size_t b = a + 1; b < j; ++b)
        layout.pairs.push_back({edge_label[a].second, edge_label[b].second});
    i = j;
  }
  sort_unique(layout.pairs);
  return layout;
}

PlaneMeasures plane_measures(const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& labels,
                             double diagonal, const LabelLayout& layout) {
  PlaneMeasures pm;
  const FaceGeometry g = face_geometry(V, F);
  // Eq. 1: area-weighted normal and centroid per label.
  std::map<int, Vec3> normal, centroid;
  std::map<int, double> area;
  for (int r : layout.ids) {
    normal[r] = centroid[r] = Vec3::Zero();
    area[r] = 0;
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int r = labels[size_t(f)];
    if (r < 0) continue;
    normal[r] += g.area[f] * g.normal.row(f).transpose();
    centroid[r] += g.area[f] * g.centroid.row(f).transpose();
    area[r] += g.area[f];
  }
  pm.regions = int(layout.ids.size());
  for (auto& [r, n] : normal) {
    if (n.norm() > 0) n.normalize();
    if (area[r] > 0) centroid[r] /= area[r];
  }
  // Flatness: every vertex of a region's faces to the region's plane, once per region.
  double sum2 = 0;
  for (const auto& [r, v] : layout.region_vertex) {
    const double d = normal[r].dot(V.row(v).transpose() - centroid[r]);
    sum2 += d * d;
  }
  if (!layout.region_vertex.empty())
    pm.flatness_rms = std::sqrt(sum2 / double(layout.region_vertex.size())) / diagonal;
  double total_area = 0;
  for (const auto& [r, a] : area) total_area += a;
  pm.ids = layout.ids;
  for (int r : layout.ids) {
    pm.normal.push_back(normal[r]);
    pm.area_share.push_back(total_area > 0 ? area[r] / total_area : 0.0);
  }
  pm.pairs = layout.pairs;
  for (const auto& [i, j] : pm.pairs) pm.angle_deg.push_back(angle_between(normal[i], normal[j]));
  pm.adjacent_pairs = int(pm.pairs.size());
  for (double a : pm.angle_deg) pm.mean_angle_deg += a / double(pm.pairs.size());
  return pm;
}

MeshMeasures measure_one(const MatrixX3d& V, const MatrixX3i& F,
                         const std::map<std::string, Landmark>& landmarks,
                         const std::vector<int>* labels, const LabelLayout* layout, double diagonal,
                         std::vector<std::string>* warnings) {
  MeshMeasures m;
  m.landmark_position = landmark_points(V, F, landmarks);
  m.eye_socket = eye_socket_depth(m.landmark_position, warnings);
  m.lanteri = lanteri_measures(landmarks);
  for (const auto& l : m.lanteri) {
    const Vec3 a = m.landmark_position.at(l.a);
    m.lanteri_value.push_back(
        l.kind == LanteriKind::Absolute ? a : Vec3(a - m.landmark_position.at(l.b)));
  }
  if (labels) m.planes = plane_measures(V, F, *labels, diagonal, *layout);
  return m;
}

// The Lanteri changes, as the Stylizer reports them: relative change of each distance; an
// absolute position's displacement relative to the mean measured distance.
std::vector<double> lanteri_changes(const MeshMeasures& before, const MeshMeasures& after,
                                    double diagonal) {
  double scale = 0;
  int n = 0;
  for (size_t i = 0; i < before.lanteri.size(); ++i)
    if (before.lanteri[i].kind != LanteriKind::Absolute) {
      scale += before.lanteri_value[i].norm();
      ++n;
    }
  scale = n ? scale / n : diagonal;
  std::vector<double> out;
  for (size_t i = 0; i < before.lanteri.size(); ++i) {
    const Vec3 &v0 = before.lanteri_value[i], &v1 = after.lanteri_value[i];
    switch (before.lanteri[i].kind) {
      case LanteriKind::Absolute:
        out.push_back((v1 - v0).norm() / scale);
        break;
      case LanteriKind::RelativePosition:
        out.push_back((v1 - v0).norm() / v0.norm());
        break;
      default:
        out.push_back(std::abs(v1.norm() - v0.norm()) / v0.norm());
    }
  }
  return out;
}

void compare_planes(const PlaneMeasures& before, const PlaneMeasures& after, ChangeMeasures& c) {
  const size_t n = before.angle_deg.size();
  for (size_t i = 0; i < n; ++i) {
    const double d = after.angle_deg[i] - before.angle_deg[i];
    c.mean_angle_change_deg += d / double(n);
    c.mean_abs_angle_change_deg += std::abs(d) / double(n);
    c.max_abs_angle_change_deg = std::max(c.max_abs_angle_change_deg, std::abs(d));
  }
  for (size_t r = 0; r < before.normal.size(); ++r)
    c.plane_rotation_deg.push_back(angle_between(before.normal[r], after.normal[r]));
}

void compare_positions(const MatrixX3d& V, const MatrixX3d& R, double diagonal, ChangeMeasures& c) {
  const Eigen::VectorXd d = (V - R).rowwise().norm();
  c.displacement_rms = std::sqrt(d.squaredNorm() / double(std::max<Eigen::Index>(1, d.size())));
  c.displacement_max = d.size() ? d.maxCoeff() : 0.0;
  c.displacement_rms /= diagonal;
  c.displacement_max /= diagonal;
}

// Faces whose normal turned by more than 90 degrees; degenerate faces on either mesh are skipped.
void count_flips(const MatrixX3d& V, const MatrixX3d& R, const MatrixX3i& F, ChangeMeasures& c) {
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    auto normal = [&](const MatrixX3d& P) {
      const Vec3 a = P.row(F(f, 0)), b = P.row(F(f, 1)), e = P.row(F(f, 2));
      return Vec3((b - a).cross(e - a));
    };
    const bool well_shaped = smallest_angle_deg(R, F, f) >= kWellShapedMinAngleDeg;
    c.well_shaped += well_shaped;
    const Vec3 n0 = normal(R), n1 = normal(V);
    if (n0.squaredNorm() > 0 && n1.squaredNorm() > 0 && n0.dot(n1) < 0) {
      ++c.flipped;
      c.flipped_well_shaped += well_shaped;
    }
  }
}

void check_inputs(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d* reference,
                  const std::vector<int>* labels) {
  check_arrays(V, F);
  if (reference) {
    if (reference->rows() != V.rows())
      throw InputError("the reference has " + std::to_string(reference->rows()) +
                       " vertices but the mesh has " + std::to_string(V.rows()) +
                       ": give the mesh the stylization started from (same vertex order)");
    check_arrays(*reference, F);
  }
  if (labels) {
    if (labels->size() != size_t(F.rows()))
      throw InputError("there are " + std::to_string(labels->size()) + " labels but the mesh has " +
                       std::to_string(F.rows()) + " (triangulated) faces: give one label per face");
    for (int l : *labels)
      if (l < -1)
        throw InputError("label " + std::to_string(l) +
                         " is not a region: use 0, 1, ... and -1 for outside");
  }
}

}  // namespace

std::map<std::string, double> eye_socket_depth(const std::map<std::string, Vec3>& points,
                                               std::vector<std::string>* missing) {
  std::map<std::string, double> out;
  for (const auto& m : depth_measures()) {
    std::vector<std::string> absent;
    for (const char* name :
         {m.corner_l, m.corner_r, m.plane[0], m.plane[1], m.plane[2], "ear_base_l", "ear_base_r"})
      if (!points.count(name)) absent.push_back(name);
    if (!absent.empty()) {
      if (missing) {
        std::string s = std::string("eye-socket measure ") + m.name + " needs landmark(s)";
        for (const auto& a : absent) s += " " + a;
        missing->push_back(s);
      }
      continue;
    }
    const Vec3 p0 = points.at(m.plane[0]), p1 = points.at(m.plane[1]), p2 = points.at(m.plane[2]);
    const Vec3 normal = (p1 - p0).cross(p2 - p0);
    const double ears = (points.at("ear_base_l") - points.at("ear_base_r")).norm();
    const double scale = std::max({(p1 - p0).norm(), (p2 - p0).norm(), (p2 - p1).norm()});
    if (!(normal.norm() > 1e-12 * scale * scale) || !(ears > 0)) {
      if (missing)
        missing->push_back(std::string("eye-socket measure ") + m.name +
                           ": its plane's landmarks are in a line, or the ear bases coincide");
      continue;
    }
    const Vec3 mid = 0.5 * (points.at(m.corner_l) + points.at(m.corner_r));
    out[m.name] = std::abs(normal.normalized().dot(mid - p0)) / ears;
  }
  return out;
}

PlaneMeasures plane_measures(const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& labels,
                             double diagonal) {
  return plane_measures(V, F, labels, diagonal, label_layout(F, labels));
}

Measurements measure(const MatrixX3d& V, const MatrixX3i& F,
                     const std::map<std::string, Landmark>& landmarks, const MatrixX3d* reference,
                     const std::vector<int>* labels) {
  check_inputs(V, F, reference, labels);
  Measurements out;
  out.vertices = int(V.rows());
  out.faces = int(F.rows());
  out.diagonal = bounding_box_diagonal(reference ? *reference : V);
  if (!(out.diagonal > 0)) throw InputError("the mesh has no extent: all its vertices coincide");
  std::optional<LabelLayout> layout;
  if (labels) layout = label_layout(F, *labels);
  const LabelLayout* shared = layout ? &*layout : nullptr;
  out.mesh = measure_one(V, F, landmarks, labels, shared, out.diagonal, &out.warnings);
  if (!reference) return out;
  out.reference = measure_one(*reference, F, landmarks, labels, shared, out.diagonal, nullptr);
  ChangeMeasures c;
  for (const auto& [name, after] : out.mesh.eye_socket)
    if (out.reference->eye_socket.count(name) && out.reference->eye_socket.at(name) > 0)
      c.eye_socket[name] = after / out.reference->eye_socket.at(name) - 1.0;
  c.lanteri = lanteri_changes(*out.reference, out.mesh, out.diagonal);
  if (labels) compare_planes(*out.reference->planes, *out.mesh.planes, c);
  compare_positions(V, *reference, out.diagonal, c);
  count_flips(V, *reference, F, c);
  out.change = c;
  return out;
}

namespace {

using json = nlohmann::json;

json vec(const Vec3& v) { return json::array({v[0], v[1], v[2]}); }

json mesh_json(const MeshMeasures& m) {
  json j;
  j["landmarks"] = json::object();
  for (const auto& [name, p] : m.landmark_position) j["landmarks"][name] = vec(p);
  j["eye_socket"] = m.eye_socket;
  j["lanteri"] = json::object();
  for (size_t i = 0; i < m.lanteri.size(); ++i) {
    const auto& l = m.lanteri[i];
    const bool distance = l.kind == LanteriKind::RelativeDistance;
    j["lanteri"][l.label()] = {
        {"kind", l.kind == LanteriKind::Absolute ? "position"
                 : distance                      ? "distance"
                                                 : "offset"},
        {"value", distance ? json(m.lanteri_value[i].norm()) : vec(m.lanteri_value[i])}};
  }
  if (m.planes)
    j["planes"] = {{"regions", m.planes->regions},
                   {"adjacent_pairs", m.planes->adjacent_pairs},
                   {"mean_angle_deg", m.planes->mean_angle_deg},
                   {"flatness_rms", m.planes->flatness_rms}};
  return j;
}

json change_json(const Measurements& m) {
  const ChangeMeasures& c = *m.change;
  json j;
  j["eye_socket"] = c.eye_socket;
  j["lanteri"] = json::object();
  for (size_t i = 0; i < c.lanteri.size(); ++i)
    j["lanteri"][m.mesh.lanteri[i].label()] = c.lanteri[i];
  if (m.mesh.planes)
    j["planes"] = {{"mean_angle_change_deg", c.mean_angle_change_deg},
                   {"mean_abs_angle_change_deg", c.mean_abs_angle_change_deg},
                   {"max_abs_angle_change_deg", c.max_abs_angle_change_deg},
                   {"flatness_before", m.reference->planes->flatness_rms},
                   {"flatness_after", m.mesh.planes->flatness_rms}};
  if (m.mesh.planes) {
    json regions = json::array();  // per plane: label, share of the area, rotation
    const PlaneMeasures& p = *m.reference->planes;
    for (size_t r = 0; r < p.ids.size(); ++r)
      regions.push_back({{"label", p.ids[r]},
                         {"area_share", p.area_share[r]},
                         {"rotation_deg", c.plane_rotation_deg[r]}});
    j["planes"]["regions"] = regions;
  }
  j["displacement"] = {{"rms", c.displacement_rms}, {"max", c.displacement_max}};
  j["flipped"] = {{"faces", c.flipped},
                  {"well_shaped", c.flipped_well_shaped},
                  {"well_shaped_faces", c.well_shaped},
                  {"well_shaped_min_angle_deg", kWellShapedMinAngleDeg}};
  return j;
}

}  // namespace

std::string measurements_json(const Measurements& m) {
  json j = mesh_json(m.mesh);
  j["vertices"] = m.vertices;
  j["faces"] = m.faces;
  j["diagonal"] = m.diagonal;
  if (m.reference) j["reference"] = mesh_json(*m.reference);
  if (m.change) j["change"] = change_json(m);
  j["warnings"] = m.warnings;
  return j.dump();
}

}  // namespace lanteri
