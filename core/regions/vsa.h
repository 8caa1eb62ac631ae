// Variational Shape Approximation (Cohen-Steiner, Alliez & Desbrun 2004) with the L2,1 metric:
// the segmentation the paper uses for meshes that are not faces (Section 5).
#pragma once

#include <vector>

#include "mesh/mesh.h"
#include "regions/segmentation.h"

namespace lanteri {

struct VsaOptions {
  int regions = 24;         // K proxies; 24 suits a bust
  unsigned seed = 0;        // picks the first seed face; same seed, same labels
  int max_iterations = 40;  // Lloyd iterations (stops earlier once the labels settle)
};

// labels: #F region per face, 0..K-1, each region one connected patch.
struct VsaResult : Segmentation {
  MatrixX3d proxy_normals;  // #K unit normals of the L2,1 proxies
  double distortion = 0.0;  // sum of area-weighted |n_t - N|^2, relative to total area
  int iterations = 0;
};

// Segments the mesh into K planar-ish regions. Errors are compared on the mesh rescaled to unit
// area, so the labels do not depend on units. Throws InputError if K is not in [1, #F] or the
// mesh has more separate parts than K. Reports to `progress` once per seed and per iteration;
// throws Cancelled when it says stop.
VsaResult segment_vsa(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                      const VsaOptions& options, const Progress& progress = {});

}  // namespace lanteri
