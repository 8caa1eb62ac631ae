// The planes-of-the-head face template (paper Section 4.1): a head whose face is divided into 32
// named planes, the rest labelled outside, with the 15 named landmarks. It is the project's own
// model, made by scripts/make_face_template.py and compiled into the library.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "mesh/landmarks.h"
#include "mesh/mesh.h"

namespace lanteri {

struct FaceTemplate {
  MatrixX3d V;                      // #V by 3, cm; x = subject's left, face along -y, z up
  MatrixX3i F;                      // #F by 3
  std::vector<int> labels;          // #F plane per face, -1 = outside (scalp, ears, neck)
  std::vector<std::string> planes;  // #32 plane names
  std::map<std::string, Landmark> landmarks;  // the 15 named landmarks (face + barycentric)
  double head_height = 0.0;                   // jaw line's lowest point to crown, cm
  // The labels as fields over the vertices, which a point inside a triangle interpolates: per
  // vertex its kNearPlanes nearest midline or left planes (by the distance to their seeds on the
  // left half, |x|) and those distances, and how far it lies inside the face's outline (cm,
  // negative outside). twin: each plane's mirror image (itself on the midline).
  static constexpr int kNearPlanes = 6;
  std::vector<std::array<int, kNearPlanes>> vertex_planes;
  std::vector<std::array<float, kNearPlanes>> vertex_plane_distances;
  std::vector<float> vertex_face_margin;
  std::vector<int> twin;
};

// The plane at a point of the template given by a face and barycentric coordinates, or -1 outside
// the face: the nearest plane and the face's outline as the vertex fields interpolate them, so
// that borders cross the triangles where the distances are equal, as the template's seeds draw
// them, instead of following the triangles' edges.
int template_plane_at(const FaceTemplate& t, int face, const Vec3& barycentric);

// The template, parsed once.
const FaceTemplate& face_template();

}  // namespace lanteri
