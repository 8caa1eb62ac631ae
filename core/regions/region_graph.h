// Regions (sculptor's planes) from a per-face labelling: patches, borders, corners.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace lanteri {

// Side codes used alongside region ids (>= 0) on a border.
constexpr int kOutside = -1;       // faces labelled -1: never stylized, transform = identity
constexpr int kOpenBoundary = -2;  // no face: the mesh's open boundary or a non-manifold edge
// Most regions a labelling may have after splitting: region ids are stored in 16 bits when
// blending (one is kept for the outside).
constexpr int kMaxRegions = 65000;

// A maximal run of border edges between the same two sides.
struct BorderPolyline {
  int region = -1;            // a region id; the polyline runs with this region's face orientation
  int other = -1;             // another region (> region), kOutside or kOpenBoundary
  std::vector<int> vertices;  // mesh vertex indices in order; closed loops repeat the first
  bool closed = false;
  double length = 0.0;
};

// Two regions that share a border, with the border's total length (mesh units).
struct RegionAdjacency {
  int i = -1, j = -1;
  double length = 0.0;
};

struct RegionGraph {
  int region_count = 0;                    // K: labels 0..K-1 (after any split)
  std::vector<int> labels;                 // #F region per face, -1 = outside
  std::vector<int> region_faces;           // #K face count per region (0 = empty label)
  std::vector<double> region_area;         // #K surface area per region
  std::vector<BorderPolyline> borders;     // region/region, region/outside, region/boundary
  std::vector<RegionAdjacency> adjacency;  // region pairs (i < j) only
  std::vector<int> corners;  // vertices where >= 3 sides meet (boundary counts as a side)
  std::vector<std::string> warnings;
};

// Builds the region graph. A label covering several separate patches is split: the largest
// patch keeps the label and the others become new regions K, K+1, ... (reported in warnings).
// Throws InputError for labels of the wrong length or below -1, or for more than kMaxRegions
// regions after splitting.
RegionGraph build_region_graph(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo,
                               const std::vector<int>& labels);

// #K: the input label each region of `graph` came from (a split label's patches all name it;
// -1 for an empty region). `labels` are the ones the graph was built from.
std::vector<int> region_sources(const RegionGraph& graph, const std::vector<int>& labels);

}  // namespace lanteri
