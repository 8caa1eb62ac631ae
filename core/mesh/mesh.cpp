#include "mesh/mesh.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>

#include "mesh/mesh_io.h"

namespace lanteri {
namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

std::string lower_extension(const std::string& path) {
  auto dot = path.find_last_of('.');
  if (dot == std::string::npos) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext;
}

}  // namespace

TriangleMesh load_mesh(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext != "obj" && ext != "ply" && ext != "stl" && ext != "off")
    throw InputError("'" + path + "' is not a mesh format Lanteri reads: use OBJ, PLY, STL or OFF");
  const PolygonSoup soup = read_polygons(read_file_bytes(path), ext, path);
  TriangleMesh out;
  out.V = Eigen::Map<const MatrixX3d>(soup.xyz.data(), Eigen::Index(soup.vertex_count()), 3);
  size_t triangles = 0;
  for (size_t p = 0; p < soup.polygon_count(); ++p)
    triangles += soup.polygon_offsets[p + 1] - soup.polygon_offsets[p] - 2;
  out.F.resize(static_cast<Eigen::Index>(triangles), 3);
  out.source_polygon.reserve(triangles);
  Eigen::Index t = 0;
  for (size_t p = 0; p < soup.polygon_count(); ++p) {
    const int* poly = soup.polygon_vertices.data() + soup.polygon_offsets[p];
    const size_t n = soup.polygon_offsets[p + 1] - soup.polygon_offsets[p];
    for (size_t k = 1; k + 1 < n; ++k) {
      out.F.row(t++) << poly[0], poly[k], poly[k + 1];
      out.source_polygon.push_back(static_cast<int>(p));
    }
  }
  out.polygon_count = static_cast<int>(soup.polygon_count());
  check_arrays(out.V, out.F);
  return out;
}

namespace {

template <typename T>
void append(std::string& out, const T& x) {
  out.append(reinterpret_cast<const char*>(&x), sizeof x);
}

// Shortest text that reads back as the same double.
void append_number(std::string& out, double x) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, x);
  out.append(buffer, r.ptr);
}

std::string encode_obj(const MatrixX3d& V, const MatrixX3i& F) {
  std::string out;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    out += 'v';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_number(out, V(i, k));
    }
    out += '\n';
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    out += "f " + std::to_string(F(f, 0) + 1) + ' ' + std::to_string(F(f, 1) + 1) + ' ' +
           std::to_string(F(f, 2) + 1) + '\n';
  return out;
}

std::string encode_ply(const MatrixX3d& V, const MatrixX3i& F,
                       const std::vector<int>* face_region) {
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by lanteri\n"
         << "element vertex " << V.rows()
         << "\nproperty float x\nproperty float y\nproperty float z\n"
         << "element face " << F.rows() << "\nproperty list uchar int vertex_indices\n";
  if (face_region) header << "property int region\n";
  header << "end_header\n";
  std::string out = header.str();
  out.reserve(out.size() + size_t(V.rows()) * 12 + size_t(F.rows()) * (face_region ? 17 : 13));
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k) append(out, static_cast<float>(V(i, k)));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    append(out, uint8_t(3));
    for (int k = 0; k < 3; ++k) append(out, int32_t(F(f, k)));
    if (face_region) append(out, int32_t((*face_region)[static_cast<size_t>(f)]));
  }
  return out;
}

}  // namespace

void save_mesh(const std::string& path, const MatrixX3d& V, const MatrixX3i& F,
               const std::vector<int>* face_region) {
  const std::string ext = lower_extension(path);
  if (face_region && face_region->size() != static_cast<size_t>(F.rows()))
    throw InputError("internal: one region label per face is needed to write '" + path + "'");
  if (ext == "obj")
    write_file_atomically(path, encode_obj(V, F));
  else if (ext == "ply")
    write_file_atomically(path, encode_ply(V, F, face_region));
  else
    throw InputError("output '" + path + "' must end in .ply or .obj");
}

void check_arrays(const MatrixX3d& V, const MatrixX3i& F) {
  if (V.rows() == 0 || F.rows() == 0)
    throw InputError("the mesh is empty (" + std::to_string(V.rows()) + " vertices, " +
                     std::to_string(F.rows()) + " faces): select a mesh object with faces");
  if (!V.allFinite()) {
    Eigen::Index bad = 0;
    for (Eigen::Index i = 0; i < V.rows(); ++i)
      if (!V.row(i).allFinite()) ++bad;
    throw InputError(std::to_string(bad) +
                     " vertices have NaN or infinite coordinates: fix or delete them first");
  }
  const int nV = static_cast<int>(V.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= nV)
        throw InputError("face " + std::to_string(f) + " uses vertex " + std::to_string(F(f, k)) +
                         ", but the mesh has " + std::to_string(nV) +
                         " vertices (indices start at 0): the face list is corrupt");
}

void check_working_range(const MatrixX3d& V) {
  constexpr double kSmallest = 1e-6, kLargest = 1e6, kFarthest = 100;
  const double size = bounding_box_diagonal(V);
  auto number = [](double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", x);
    return std::string(text);
  };
  if (!(size >= kSmallest) || !(size <= kLargest))
    throw InputError("the mesh is " + number(size) +
                     " units across; Lanteri stylizes meshes 1e-06 to 1e+06 units across: scale "
                     "it first (e.g. to mm or cm)");
  const double distance = V.cwiseAbs().maxCoeff();
  if (distance > kFarthest * size)
    throw InputError("the mesh is " + number(size) + " units across but sits " + number(distance) +
                     " units from the origin, where the stylization loses precision: move it to "
                     "the origin first (in Blender: Set Origin, then clear its location)");
}

SurfaceTopology::SurfaceTopology(const MatrixX3i& F, int nV_) : nV(nV_), nF(int(F.rows())) {
  // Sort the 3F half-edges by their undirected key; runs of equal keys are edges. Sorting
  // (key, half-edge) pairs in place keeps the comparisons in cache.
  const size_t nH = size_t(nF) * 3;
  std::vector<std::pair<uint64_t, uint32_t>> halfedges(nH);
  for (int f = 0; f < nF; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = uint32_t(F(f, k)), b = uint32_t(F(f, (k + 1) % 3));
      halfedges[size_t(f) * 3 + k] = {(uint64_t(std::min(a, b)) << 32) | std::max(a, b),
                                      uint32_t(f * 3 + k)};
    }
  std::sort(halfedges.begin(), halfedges.end());
  face_edges.assign(size_t(nF), {-1, -1, -1});
  edge_face_offsets.reserve(nH / 2 + 2);
  edge_faces.reserve(nH);
  for (size_t i = 0; i < nH;) {
    size_t j = i;
    const int e = int(edges.size());
    const uint64_t key = halfedges[i].first;
    edges.push_back({int(key >> 32), int(key & 0xffffffffu)});
    edge_face_offsets.push_back(int(edge_faces.size()));
    while (j < nH && halfedges[j].first == key) {
      const uint32_t h = halfedges[j].second;
      face_edges[h / 3][h % 3] = e;
      edge_faces.push_back(int(h / 3));
      ++j;
    }
    i = j;
  }
  edge_face_offsets.push_back(int(edge_faces.size()));

  // Vertex -> faces.
  vertex_face_offsets.assign(size_t(nV) + 1, 0);
  for (int f = 0; f < nF; ++f)
    for (int k = 0; k < 3; ++k) ++vertex_face_offsets[size_t(F(f, k)) + 1];
  std::partial_sum(vertex_face_offsets.begin(), vertex_face_offsets.end(),
                   vertex_face_offsets.begin());
  vertex_faces.resize(nH);
  std::vector<int> cursor(vertex_face_offsets.begin(), vertex_face_offsets.end() - 1);
  for (int f = 0; f < nF; ++f)
    for (int k = 0; k < 3; ++k) vertex_faces[size_t(cursor[size_t(F(f, k))]++)] = f;

  // Vertex -> vertices from the edge list.
  vertex_vertex_offsets.assign(size_t(nV) + 1, 0);
  for (const auto& e : edges)
    if (e[0] != e[1]) {
      ++vertex_vertex_offsets[size_t(e[0]) + 1];
      ++vertex_vertex_offsets[size_t(e[1]) + 1];
    }
  std::partial_sum(vertex_vertex_offsets.begin(), vertex_vertex_offsets.end(),
                   vertex_vertex_offsets.begin());
  vertex_vertices.resize(size_t(vertex_vertex_offsets.back()));
  cursor.assign(vertex_vertex_offsets.begin(), vertex_vertex_offsets.end() - 1);
  for (const auto& e : edges)
    if (e[0] != e[1]) {
      vertex_vertices[size_t(cursor[size_t(e[0])]++)] = e[1];
      vertex_vertices[size_t(cursor[size_t(e[1])]++)] = e[0];
    }
}

int SurfaceTopology::face_across(int f, int k) const {
  const int e = face_edges[size_t(f)][size_t(k)];
  if (edge_face_count(e) != 2) return -1;
  const int a = edge_faces[size_t(edge_face_offsets[size_t(e)])];
  const int b = edge_faces[size_t(edge_face_offsets[size_t(e)]) + 1];
  return a == f ? b : a;
}

MatrixX3d vertex_normals(const MatrixX3d& V, const MatrixX3i& F) {
  MatrixX3d N = MatrixX3d::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Vec3 n = (b - a).cross(c - a);  // area-weighted
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n;
  }
  for (Eigen::Index v = 0; v < N.rows(); ++v) {
    const double l = N.row(v).norm();
    if (l > 0) N.row(v) /= l;
  }
  return N;
}

FaceGeometry face_geometry(const MatrixX3d& V, const MatrixX3i& F) {
  FaceGeometry g;
  const Eigen::Index nF = F.rows();
  g.normal.resize(nF, 3);
  g.area.resize(nF);
  g.centroid.resize(nF, 3);
  for (Eigen::Index f = 0; f < nF; ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Vec3 n = (b - a).cross(c - a);
    const double len = n.norm();
    g.area(f) = 0.5 * len;
    g.normal.row(f) = len > 0 && std::isfinite(len) ? Vec3(n / len) : Vec3::Zero();
    g.centroid.row(f) = (a + b + c) / 3.0;
  }
  return g;
}

double bounding_box_diagonal(const MatrixX3d& V) {
  if (V.rows() == 0) return 0.0;
  return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
}

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

MeshReport analyze_mesh(const MatrixX3d& V, const MatrixX3i& F, const SurfaceTopology& topo) {
  MeshReport r;
  r.vertices = int(V.rows());
  r.faces = int(F.rows());
  const double diag = bounding_box_diagonal(V);
  const double area_eps = 1e-14 * diag * diag;
  for (int f = 0; f < r.faces; ++f) {
    const bool repeated = F(f, 0) == F(f, 1) || F(f, 1) == F(f, 2) || F(f, 0) == F(f, 2);
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    if (repeated || 0.5 * (b - a).cross(c - a).norm() <= area_eps) {
      ++r.degenerate_faces;
      if (r.degenerate_face_ids.size() < 16) r.degenerate_face_ids.push_back(f);
    }
  }
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    const int n = topo.edge_face_count(int(e));
    if (n > 2) ++r.nonmanifold_edges;
    if (n == 1) ++r.boundary_edges;
    if (n == 2) {
      // Consistent orientation: the two faces traverse the edge in opposite directions.
      const int f0 = topo.edge_faces[size_t(topo.edge_face_offsets[e])];
      const int f1 = topo.edge_faces[size_t(topo.edge_face_offsets[e]) + 1];
      auto forward = [&](int f) {
        for (int k = 0; k < 3; ++k)
          if (topo.face_edges[size_t(f)][size_t(k)] == int(e)) return F(f, k) == topo.edges[e][0];
        return false;
      };
      if (forward(f0) == forward(f1)) ++r.inconsistent_edges;
    }
  }
  // Components over faces, joined through every shared edge.
  UnionFind faces(r.faces);
  for (size_t e = 0; e < topo.edges.size(); ++e)
    for (int i = topo.edge_face_offsets[e] + 1; i < topo.edge_face_offsets[e + 1]; ++i)
      faces.unite(topo.edge_faces[size_t(topo.edge_face_offsets[e])], topo.edge_faces[size_t(i)]);
  for (int f = 0; f < r.faces; ++f)
    if (faces.find(f) == f) ++r.components;
  // Fans around each vertex: faces joined across manifold edges that contain the vertex.
  std::vector<int> local;
  for (int v = 0; v < r.vertices; ++v) {
    const int begin = topo.vertex_face_offsets[size_t(v)];
    const int end = topo.vertex_face_offsets[size_t(v) + 1];
    if (begin == end) {
      ++r.loose_vertices;
      continue;
    }
    local.assign(topo.vertex_faces.begin() + begin, topo.vertex_faces.begin() + end);
    UnionFind fans(end - begin);
    for (int i = 0; i < end - begin; ++i)
      for (int k = 0; k < 3; ++k) {
        const int g = topo.face_across(local[size_t(i)], k);
        if (g < 0) continue;
        const auto& e = topo.edges[size_t(topo.face_edges[size_t(local[size_t(i)])][size_t(k)])];
        if (e[0] != v && e[1] != v) continue;
        auto it = std::find(local.begin(), local.end(), g);
        if (it != local.end()) fans.unite(i, int(it - local.begin()));
      }
    int count = 0;
    for (int i = 0; i < end - begin; ++i)
      if (fans.find(i) == i) ++count;
    if (count > 1) {
      ++r.nonmanifold_vertices;
      r.nonmanifold_vertex_ids.push_back(v);
    }
  }
  return r;
}

std::string counted(int n, const std::string& one, const std::string& many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

std::vector<std::string> MeshReport::warnings() const {
  std::vector<std::string> w;
  auto add = [&](int n, const std::string& one, const std::string& many, const std::string& what) {
    if (n > 0) w.push_back(counted(n, one, many) + what);
  };
  add(degenerate_faces, "degenerate face", "degenerate faces",
      " (zero area); they get no normal and no weight");
  add(nonmanifold_edges, "non-manifold edge", "non-manifold edges",
      " (three or more faces); stylized regions must not touch them");
  add(nonmanifold_vertices, "non-manifold vertex", "non-manifold vertices",
      " (faces meeting at a single point); stylized regions must not touch them");
  add(inconsistent_edges, "edge where face orientation flips", "edges where face orientation flips",
      "; recalculate normals outside first");
  return w;
}

std::vector<std::string> MeshReport::notes() const {
  // A scan's stray fragments (a loose piece of hair, an eyelash) are no problem: regions are
  // connected patches, so each part gets planes of its own or stays outside.
  std::vector<std::string> n;
  if (components > 1)
    n.push_back(std::to_string(components) +
                " separate parts (loose pieces): no plane spans two of them");
  if (loose_vertices > 0)
    n.push_back(counted(loose_vertices, "loose vertex", "loose vertices") +
                " used by no face (not moved)");
  return n;
}

}  // namespace lanteri
