// The abstracted mesh (paper Section 4.1, after Cohen-Steiner et al. 2004, Section 5): anchor
// vertices on the borders between regions, and each region's anchor polygon triangulated in its
// plane. The anchors are what the coarse solve moves; the triangles are for display.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mesh/mesh.h"
#include "regions/region_graph.h"

namespace lanteri {

struct AbstractionOptions {
  // An extra anchor goes where a border drifts from its chord by more than this fraction of
  // sqrt(area) of the smaller region beside it.
  double chord_tolerance = 0.2;
  // Names of the labels (the face template's planes, names[l] for label l), or empty: labels
  // chosen by geometry (VSA) or by hand. Only the reports read them: fold_warning names a folded
  // plane, and neither it nor the warnings then advise more or fewer regions.
  std::vector<std::string> label_names;
};

// A coarse border edge: two consecutive anchors along a border polyline.
struct CoarseEdge {
  int a = -1, b = -1;           // anchors, in the direction `region` traverses them
  int region = -1, other = -1;  // sides, as in BorderPolyline
  int border = -1;              // index of the polyline in RegionGraph::borders
};

struct Abstraction {
  RegionGraph graph;
  std::vector<int> anchor_vertex;  // #A mesh vertex of each anchor
  MatrixX3d anchor_position;       // #A by 3 anchor positions (mesh units)
  std::vector<char> anchor_fixed;  // #A 1 on the open boundary or next to outside faces
  std::vector<CoarseEdge> edges;   // coarse border edges (E_edge, Eq. 2)
  std::vector<std::vector<int>> region_anchors;  // #K anchors each region touches
  // #K directed coarse edges around each region, oriented with the region (Eq. 2 sums these)
  std::vector<std::vector<std::array<int, 2>>> region_loop_edges;
  std::vector<std::array<int, 3>> triangles;  // coarse triangles (anchor indices)
  std::vector<int> triangle_region;           // region of each coarse triangle
  MatrixX3d plane_normal;    // #K region plane normals n_r (Eq. 1, area-weighted, unit)
  MatrixX3d plane_centroid;  // #K region centroids c_r (area-weighted triangle centroids)
  std::vector<std::vector<int>> border_anchor_index;  // per polyline: positions of its anchors
  // Regions whose anchor loop crosses itself in their plane, where no split of a border mended
  // it (a region folded over an eye's opening, or wrapped around a bend): their triangles may
  // overlap in the plane. fold_warning says so (empty when none), for where the triangles are
  // shown or written (the CLI's segment --labels-out); it is not one of the warnings, which say
  // what changes the result.
  std::vector<int> folded_regions;
  std::string fold_warning;
  std::vector<std::string> warnings;
};

// Builds the abstracted mesh for a labelling. Throws InputError for unusable labels.
Abstraction build_abstraction(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                              const std::vector<int>& labels,
                              const AbstractionOptions& options = {});

}  // namespace lanteri
