// Face segmentation by template registration (paper Section 4.1, after Li et al. 2009): the
// planes-of-the-head template is aligned to the scan (a similarity from the declared axes or from
// user landmarks, then an embedded deformation fit), each scan face takes the plane of the
// closest point on the fitted template, and the template's landmarks are projected onto the scan.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "mesh/landmarks.h"
#include "mesh/mesh.h"
#include "regions/segmentation.h"

namespace lanteri {

struct TemplateFitOptions {
  Vec3 up = Vec3(0, 0, 1);        // the scan's up axis (Blender's default: +Z)
  Vec3 forward = Vec3(0, -1, 0);  // where the face looks (Blender's default: -Y)
  // User landmarks, scan coordinates: three or more besides the ear bases align the template
  // from them, and each of those holds the fit to itself (the template has no ears: its ear
  // bases are too vague to steer); all come back as given.
  std::map<std::string, Vec3> landmarks;
  int iterations = 20;  // non-rigid steps; the regularization relaxes at each
};

// A template landmark found on the scan.
struct FoundLandmark {
  std::string name;
  Vec3 position = Vec3::Zero();  // on the scan surface, scan coordinates
  int face = -1;
  Vec3 barycentric = Vec3::Zero();
  int vertex = -1;  // the scan vertex nearest the landmark
};

// How well the template fits, over the face (the scan faces that took a plane).
struct FitQuality {
  double rms = 0.0, p95 = 0.0;                    // scan -> fitted template distance, scan units
  double head_height = 0.0;                       // chin tip to the crown, scan units
  double rms_relative = 0.0, p95_relative = 0.0;  // over head_height
  double coverage = 0.0;              // share of the template's face that found scan data
  double bending = 0.0;               // 95th percentile of how far the face bent, over head height
  double scale = 0.0;                 // scan units per template cm
  std::vector<std::string> warnings;  // a sentence each; empty when the fit is good
};

struct TemplateFitResult : Segmentation {
  std::vector<FoundLandmark> landmarks;  // landmark_names() order
  FitQuality fit;
  MatrixX3d fitted_template;  // the template's vertices after the fit, scan coordinates
  MatrixX3i template_faces;   // the template's faces
};

// Throws InputError when up and forward are not two different axes, when a user landmark has an
// unknown name, and Cancelled when `progress` returns false.
TemplateFitResult fit_face_template(const MatrixX3d& V, const MatrixX3i& F,
                                    const SurfaceTopology& topo, const TemplateFitOptions& options,
                                    const Progress& progress = {});

// "z", "-y", "+x" ... -> a unit axis; throws InputError for anything else.
Vec3 parse_axis(const std::string& axis);

}  // namespace lanteri
