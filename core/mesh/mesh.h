// The mesh model: indexed triangle arrays, their adjacency, and input validation.
//
// Vertex order is never changed: everything downstream maps 1:1 onto the input's vertices and
// (triangulated) faces. Adjacency is kept as CSR arrays over the indexed mesh rather than in a
// halfedge kernel, because a halfedge kernel cannot hold the non-manifold input we must be able to
// load, count and report before refusing it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace lanteri {

using MatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatrixX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Vec3 = Eigen::Vector3d;

// An error whose message is a sentence for the user: what is wrong and what to do.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A triangle mesh as loaded: V #V by 3 positions, F #F by 3 vertex indices, and for each triangle
// the index of the input polygon it came from (polygons are fan-triangulated in input order).
struct TriangleMesh {
  MatrixX3d V;
  MatrixX3i F;
  std::vector<int> source_polygon;  // #F input polygon per triangle
  int polygon_count = 0;            // polygons in the file (== #F for a triangle mesh)
};

// Reads OBJ, PLY, STL or OFF (core/mesh/mesh_io.h: float64, every count checked before it is
// reserved), keeping the file's vertex order. Throws InputError for anything it cannot read.
TriangleMesh load_mesh(const std::string& path);

// Writes V, F (and optionally a per-face int property `region`) as binary PLY, or as OBJ
// (by extension). Faces are written exactly as given, even where a halfedge kernel would refuse
// them.
void save_mesh(const std::string& path, const MatrixX3d& V, const MatrixX3i& F,
               const std::vector<int>* face_region = nullptr);

// Throws InputError for what no later stage can work with: an empty mesh, indices out of range,
// NaN or infinite coordinates.
void check_arrays(const MatrixX3d& V, const MatrixX3i& F);

// Throws InputError for positions the stylization cannot resolve: a mesh less than 1e-6 or more
// than 1e6 units across, or farther from the origin than 100 times its size (the solve and the
// float32 output lose the detail there). Scale or move the mesh first.
void check_working_range(const MatrixX3d& V);

// Edge and incidence structure of an indexed triangle mesh (CSR arrays, built in O(F log F)).
struct SurfaceTopology {
  int nV = 0, nF = 0;
  std::vector<std::array<int, 2>> edges;                    // #E vertex pairs, first < second
  std::vector<std::array<int, 3>> face_edges;               // #F edge of (F(f,k), F(f,k+1))
  std::vector<int> edge_face_offsets, edge_faces;           // CSR: faces around each edge
  std::vector<int> vertex_face_offsets, vertex_faces;       // CSR: faces around each vertex
  std::vector<int> vertex_vertex_offsets, vertex_vertices;  // CSR: one-ring neighbours

  explicit SurfaceTopology(const MatrixX3i& F, int nV);
  int edge_face_count(int e) const { return edge_face_offsets[e + 1] - edge_face_offsets[e]; }
  // The face across edge k of face f, or -1 on an open boundary or a non-manifold edge.
  int face_across(int f, int k) const;
};

// What is wrong with a mesh that can still be loaded; counts, so messages can say how much.
struct MeshReport {
  int vertices = 0, faces = 0;
  int degenerate_faces = 0;      // zero area or a repeated index
  int nonmanifold_edges = 0;     // edges with three or more faces
  int nonmanifold_vertices = 0;  // vertices whose faces form two or more fans
  int inconsistent_edges = 0;    // interior edges traversed the same way by both faces
  int components = 0;            // connected face components
  int loose_vertices = 0;        // vertices no face uses
  int boundary_edges = 0;        // open-boundary edges
  std::vector<int> nonmanifold_vertex_ids;
  std::vector<int> degenerate_face_ids;

  // What the artist should act on (or know will be left out of the stylization).
  std::vector<std::string> warnings() const;
  // Facts about the mesh that need no action: separate parts, loose vertices.
  std::vector<std::string> notes() const;
  bool manifold() const { return nonmanifold_edges == 0 && nonmanifold_vertices == 0; }
};

// "1 loose vertex", "2 loose vertices": a count with the noun it takes, for reports.
std::string counted(int n, const std::string& one, const std::string& many);

MeshReport analyze_mesh(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo);

// Per-face geometry, degenerate faces get a zero normal and zero area (never NaN).
struct FaceGeometry {
  MatrixX3d normal;      // #F unit normals (zero for degenerate faces)
  Eigen::VectorXd area;  // #F areas
  MatrixX3d centroid;    // #F centroids
};
FaceGeometry face_geometry(const MatrixX3d& V, const MatrixX3i& F);

// The share of a mesh's whole area below which a face, or a region, has no area to speak of (a
// sliver whose normal is rounding noise): it seeds no VSA region and gets no plane to stylize.
constexpr double kNoAreaShare = 1e-14;
// #V unit normals, each the area-weighted mean of its faces' (zero for an isolated vertex).
MatrixX3d vertex_normals(const MatrixX3d& V, const MatrixX3i& F);

// Length of the bounding-box diagonal (the scale every relative tolerance refers to).
double bounding_box_diagonal(const MatrixX3d& V);

// The angle between two vectors, in degrees (atan2: accurate near 0 and 180 too).
double angle_between(const Vec3& a, const Vec3& b);

}  // namespace lanteri
