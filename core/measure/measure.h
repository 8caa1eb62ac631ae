// Measurements of a head mesh, and of how a stylization changed it: the paper's eye-socket depth
// measures A-D (Section 3.1, Table 1), the nine Lanteri measurements (Appendix A), the angles
// between adjacent sculptor's planes and their flatness (Eq. 1), displacement and flipped
// triangles. This is analysis of any mesh, not a stage of the pipeline: it reads positions,
// faces, landmarks and labels, and never calls the stylizer. `lanteri measure`, the stylize
// report and the Python `lanteri.measure` all call `measure()` and `measurements_json()`.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mesh/mesh.h"
#if __has_include("mesh/landmarks.h")
#include "mesh/landmarks.h"
#endif
#include "stylization/lanteri_constraints.h"

namespace lanteri {

// A triangle counts as well-shaped when its smallest angle on the reference is at least this.
constexpr double kWellShapedMinAngleDeg = 20.0;

// The sculptor's planes of one mesh: one plane per label, refitted on these positions.
struct PlaneMeasures {
  int regions = 0;            // labels >= 0 present
  int adjacent_pairs = 0;     // label pairs sharing at least one edge
  double mean_angle_deg = 0;  // mean angle between the normals of adjacent planes
  double flatness_rms = 0;    // RMS distance of region vertices to their plane / diagonal
  std::vector<std::array<int, 2>> pairs;  // the adjacent label pairs, i < j
  std::vector<double> angle_deg;          // per pair
  std::vector<int> ids;                   // the labels, sorted
  std::vector<Vec3> normal;               // per label: unit plane normal (Eq. 1)
  std::vector<double> area_share;         // per label: its share of the labelled area
};

// What one mesh measures.
struct MeshMeasures {
  std::map<std::string, double> eye_socket;  // "A".."D" (those whose landmarks are present)
  std::vector<LanteriMeasure> lanteri;       // the Appendix A measurements present
  std::vector<Vec3> lanteri_value;  // per measurement: a - b for distances, a for positions
  std::map<std::string, Vec3> landmark_position;
  std::optional<PlaneMeasures> planes;  // with labels
};

// How the mesh changed from the reference (same vertices in the same order, same faces).
struct ChangeMeasures {
  std::map<std::string, double> eye_socket;  // relative: after / before - 1
  std::vector<double> lanteri;  // |d' - d| / d for distances; displacement / mean distance
  double mean_angle_change_deg = 0, mean_abs_angle_change_deg = 0, max_abs_angle_change_deg = 0;
  std::vector<double> plane_rotation_deg;  // per label: how far its plane's normal turned
  double displacement_rms = 0, displacement_max = 0;  // relative to the reference's diagonal
  int flipped = 0;              // faces whose normal turned more than 90 degrees
  int flipped_well_shaped = 0;  // of those, well-shaped on the reference
  int well_shaped = 0;          // well-shaped faces on the reference
};

struct Measurements {
  int vertices = 0, faces = 0;
  double diagonal = 0;  // bounding-box diagonal of the reference (else of the mesh)
  MeshMeasures mesh;
  std::optional<MeshMeasures> reference;
  std::optional<ChangeMeasures> change;
  std::vector<std::string> warnings;  // measures left out, and why
};

// Eye-socket depth measures A-D (Section 3.1): the distance from an eye-corner midpoint to a
// facial plane, divided by the distance between the ear bases. Only those whose landmarks are
// all in `points` are returned; `missing` (optional) receives a sentence for each left out.
std::map<std::string, double> eye_socket_depth(const std::map<std::string, Vec3>& points,
                                               std::vector<std::string>* missing = nullptr);

// Planes refitted per label (area-weighted normal and centroid, Eq. 1) and their adjacency.
// labels  #F region per face (-1 = outside); diagonal: the length flatness is divided by.
PlaneMeasures plane_measures(const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& labels,
                             double diagonal);

// Measures V, F (and, with a reference, how V changed from it). Landmarks name the same surface
// point on both meshes (a vertex, or a face and barycentric coordinates); labels may be empty.
// Throws InputError when the arrays do not match.
Measurements measure(const MatrixX3d& V, const MatrixX3i& F,
                     const std::map<std::string, Landmark>& landmarks,
                     const MatrixX3d* reference = nullptr,
                     const std::vector<int>* labels = nullptr);

// The measurements as JSON text: {"vertices", "faces", "diagonal", "landmarks", "eye_socket",
// "lanteri", "planes", "reference": {...}, "change": {...}, "warnings"} (see the README).
std::string measurements_json(const Measurements& m);

}  // namespace lanteri
