// Meshes the project makes itself, so the main job and the tests need no user file.
#pragma once

#include <map>
#include <string>

#include "mesh/mesh.h"

namespace lanteri {

// The range of `subdivisions` builtin_head accepts (8 -> ~650k vertices).
constexpr int kBuiltinHeadMinSubdivisions = 3;
constexpr int kBuiltinHeadMaxSubdivisions = 8;

// A procedural bust: a human head with brow ridge, eye sockets with eyeballs and lids,
// cheekbones, nose (bridge, tip, wings and nostrils), lips with a mouth line, chin, jaw, ears and
// a neck cut flat. Face looks along -Y, Z up, units: cm (about 24 cm tall); manifold, one
// component, open only at the neck, mirror-symmetric in X. `subdivisions` of an icosahedron set
// the resolution: 5 -> ~9k vertices, 6 -> ~36k. Throws InputError outside the range above.
struct BuiltinHead {
  MatrixX3d V;
  MatrixX3i F;
  std::map<std::string, int> landmarks;  // Lanteri landmark name -> vertex index
};
BuiltinHead builtin_head(int subdivisions = 6);

}  // namespace lanteri
