// The planes-of-the-head face template (paper Section 4.1): a head whose face is divided into 32
// named planes, the rest labelled outside, with the 15 named landmarks. It is the project's own
// model, made by scripts/make_face_template.py and compiled into the library.
#pragma once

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
  double head_height = 0.0;                   // chin tip to the crown, cm
};

// The template, parsed once.
const FaceTemplate& face_template();

}  // namespace lanteri
