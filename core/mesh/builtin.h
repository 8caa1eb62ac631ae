// Meshes the project makes itself, so the main job and the tests need no user file.
#pragma once

#include <map>
#include <string>

#include "mesh/mesh.h"

namespace lanteri {

// A procedural bust: a head-shaped closed surface with brow ridge, eye sockets, nose, cheekbones,
// lips, chin and ears, cut open at the neck. Face looks along -Y, Z up, units: cm (about 24 cm
// tall). `subdivisions` of an icosahedron set the resolution: 5 -> ~10k vertices, 6 -> ~40k.
struct BuiltinHead {
  MatrixX3d V;
  MatrixX3i F;
  std::map<std::string, int> landmarks;  // Lanteri landmark name -> vertex index
};
BuiltinHead builtin_head(int subdivisions = 6);

}  // namespace lanteri
