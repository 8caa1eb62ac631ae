// mesh/mesh.h: loading, saving, validation, topology and per-face geometry.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>

#include "mesh/mesh.h"
#include "test_meshes.h"

namespace lanteri {
namespace {

namespace fs = std::filesystem;
using test::NamedMesh;

// A fresh directory per test, removed afterwards.
class MeshFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("lanteri_test_mesh_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// A quad (0 1 2 3) and a pentagon (1 4 5 6 2) that share the edge 1-2, consistently oriented.
const double kPolyV[7][3] = {{0, 0, 0}, {1, 0, 0},   {1, 1, 0},    {0, 1, 0},
                             {2, 0, 0}, {3, 0.5, 0}, {2.5, 1.5, 0}};

std::string polygon_vertices(const char* prefix) {
  std::string s;
  for (const auto& v : kPolyV)
    s += std::string(prefix) + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " +
         std::to_string(v[2]) + "\n";
  return s;
}

// Fan triangulation in input order, and the polygon each triangle came from.
void expect_quad_and_pentagon(const TriangleMesh& m) {
  ASSERT_EQ(m.V.rows(), 7);
  for (int i = 0; i < 7; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(m.V(i, k), kPolyV[i][k], 1e-6) << "vertex " << i;
  ASSERT_EQ(m.F.rows(), 5);
  const int expected[5][3] = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 6}, {1, 6, 2}};
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(m.F(f, k), expected[f][k]) << "face " << f;
  EXPECT_EQ(m.source_polygon, (std::vector<int>{0, 0, 1, 1, 1}));
  EXPECT_EQ(m.polygon_count, 2);
}

TEST_F(MeshFiles, LoadsObjPolygonsAsFansInInputOrder) {
  const auto p = write(
      "poly.obj", "# quad and pentagon\n" + polygon_vertices("v ") + "f 1 2 3 4\nf 2 5 6 7 3\n");
  expect_quad_and_pentagon(load_mesh(p));
}

TEST_F(MeshFiles, LoadsOffPolygonsAsFansInInputOrder) {
  const auto p =
      write("poly.off", "OFF\n7 2 0\n" + polygon_vertices("") + "4 0 1 2 3\n5 1 4 5 6 2\n");
  expect_quad_and_pentagon(load_mesh(p));
}

TEST_F(MeshFiles, LoadsPlyPolygonsAsFansInInputOrder) {
  const auto p = write("poly.ply",
                       "ply\nformat ascii 1.0\nelement vertex 7\nproperty float x\n"
                       "property float y\nproperty float z\nelement face 2\n"
                       "property list uchar int vertex_indices\nend_header\n" +
                           polygon_vertices("") + "4 0 1 2 3\n5 1 4 5 6 2\n");
  expect_quad_and_pentagon(load_mesh(p));
}

TEST_F(MeshFiles, LoadsAsciiStlWithSharedCornersMerged) {
  const auto p = write("square.stl",
                       "solid square\n"
                       " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
                       "   vertex 1 1 0\n  endloop\n endfacet\n"
                       " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 1 0\n"
                       "   vertex 0 1 0\n  endloop\n endfacet\n"
                       "endsolid square\n");
  const TriangleMesh m = load_mesh(p);
  ASSERT_EQ(m.F.rows(), 2);
  EXPECT_EQ(m.V.rows(), 4) << "STL repeats corners per facet; shared corners must be merged";
  const double corners[2][3][3] = {{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}},
                                   {{0, 0, 0}, {1, 1, 0}, {0, 1, 0}}};
  for (int f = 0; f < 2; ++f)
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(m.V(m.F(f, k), c), corners[f][k][c], 1e-6);
  EXPECT_EQ(m.source_polygon, (std::vector<int>{0, 1}));
  EXPECT_EQ(m.polygon_count, 2);
}

// Saves and reloads each corpus mesh, including non-manifold ones a halfedge kernel would refuse.
TEST_F(MeshFiles, SaveThenLoadRoundTripsPlyAndObj) {
  std::vector<NamedMesh> corpus = test::small_corpus();
  corpus.push_back(test::three_on_edge());
  corpus.push_back(test::bowtie());
  corpus.push_back({"builtin_head(4)", test::head(4).V, test::head(4).F});
  for (const auto& m : corpus)
    for (const std::string ext : {"ply", "obj"}) {
      SCOPED_TRACE(m.name + "." + ext);
      const std::string p = path(m.name + "." + ext);
      std::vector<int> region(size_t(m.F.rows()));
      for (size_t f = 0; f < region.size(); ++f) region[f] = int(f % 3);
      save_mesh(p, m.V, m.F, ext == "ply" ? &region : nullptr);
      const TriangleMesh back = load_mesh(p);
      ASSERT_EQ(back.V.rows(), m.V.rows());
      ASSERT_EQ(back.F.rows(), m.F.rows());
      EXPECT_TRUE(back.F == m.F) << "faces must come back exactly as written";
      // PLY stores float32, OBJ 9 significant digits.
      const double tol = 1e-6 * std::max(1.0, m.V.cwiseAbs().maxCoeff());
      EXPECT_LE((back.V - m.V).cwiseAbs().maxCoeff(), tol);
      EXPECT_EQ(back.polygon_count, int(m.F.rows()));
    }
}

TEST_F(MeshFiles, MissingFileWrongExtensionAndBadContentThrowInputError) {
  auto expect_input_error = [](const std::string& p, const std::string& needle) {
    try {
      load_mesh(p);
      ADD_FAILURE() << "no InputError for " << p;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
          << "message '" << e.what() << "' should mention '" << needle << "'";
    }
  };
  expect_input_error(path("does_not_exist.obj"), "does_not_exist.obj");
  expect_input_error(write("mesh.txt", "v 0 0 0\n"), "OBJ");
  expect_input_error(write("empty.obj", ""), "");
  expect_input_error(write("garbage.ply", "this is not a ply file\n"), "");
  EXPECT_THROW(save_mesh(path("out.stl"), test::cube().V, test::cube().F), InputError);
}

// ---------------------------------------------------------------------------------------------
// check_arrays

std::string input_error_message(const MatrixX3d& V, const MatrixX3i& F) {
  try {
    check_arrays(V, F);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CheckArrays, AcceptsEveryCorpusMesh) {
  for (const auto& m : test::small_corpus()) EXPECT_NO_THROW(check_arrays(m.V, m.F)) << m.name;
  EXPECT_NO_THROW(check_arrays(test::head(4).V, test::head(4).F));
}

TEST(CheckArrays, RejectsEmptyOutOfRangeNegativeNanAndInf) {
  for (const auto& m : test::small_corpus()) {
    SCOPED_TRACE(m.name);
    const int nV = int(m.V.rows());
    EXPECT_NE(input_error_message(MatrixX3d(0, 3), m.F).find("empty"), std::string::npos);
    EXPECT_NE(input_error_message(m.V, MatrixX3i(0, 3)).find("empty"), std::string::npos);

    MatrixX3i F = m.F;
    F(1, 2) = nV;  // one past the end
    EXPECT_NE(input_error_message(m.V, F).find("face 1 uses vertex " + std::to_string(nV)),
              std::string::npos)
        << input_error_message(m.V, F);
    F = m.F;
    F(0, 1) = -1;
    EXPECT_NE(input_error_message(m.V, F).find("vertex -1"), std::string::npos)
        << input_error_message(m.V, F);

    MatrixX3d V = m.V;
    V(2, 1) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_NE(input_error_message(V, m.F).find("1 vertices have NaN or infinite"),
              std::string::npos)
        << input_error_message(V, m.F);
    V(3, 0) = std::numeric_limits<double>::infinity();
    EXPECT_NE(input_error_message(V, m.F).find("2 vertices have NaN or infinite"),
              std::string::npos)
        << input_error_message(V, m.F);
    V = m.V;
    V(0, 2) = -std::numeric_limits<double>::infinity();
    EXPECT_THROW(check_arrays(V, m.F), InputError);
  }
}

// ---------------------------------------------------------------------------------------------
// analyze_mesh

MeshReport analyze(const NamedMesh& m) {
  SurfaceTopology topo(m.F, int(m.V.rows()));
  return analyze_mesh(m.V, m.F, topo);
}

TEST(AnalyzeMesh, CleanClosedMeshesReportNothing) {
  for (const auto& m : {test::tetrahedron(), test::cube()}) {
    SCOPED_TRACE(m.name);
    const MeshReport r = analyze(m);
    EXPECT_EQ(r.vertices, m.V.rows());
    EXPECT_EQ(r.faces, m.F.rows());
    EXPECT_EQ(r.degenerate_faces, 0);
    EXPECT_EQ(r.nonmanifold_edges, 0);
    EXPECT_EQ(r.nonmanifold_vertices, 0);
    EXPECT_EQ(r.inconsistent_edges, 0);
    EXPECT_EQ(r.components, 1);
    EXPECT_EQ(r.loose_vertices, 0);
    EXPECT_EQ(r.boundary_edges, 0);
    EXPECT_TRUE(r.manifold());
    EXPECT_TRUE(r.warnings().empty());
  }
}

TEST(AnalyzeMesh, GridHasItsPerimeterAsBoundary) {
  for (int n : {1, 4, 7}) {
    const MeshReport r = analyze(test::grid(n));
    EXPECT_EQ(r.boundary_edges, 4 * n) << n;
    EXPECT_EQ(r.components, 1);
    EXPECT_EQ(r.inconsistent_edges, 0);
    EXPECT_TRUE(r.manifold());
  }
}

TEST(AnalyzeMesh, CountsDegenerateFaces) {
  NamedMesh m = test::grid(3);
  const int nV = int(m.V.rows());
  // Append a repeated-index face and a zero-area (collinear) face over new vertices.
  m.V.conservativeResize(nV + 3, 3);
  m.V.row(nV) = Vec3(10, 0, 0);
  m.V.row(nV + 1) = Vec3(11, 0, 0);
  m.V.row(nV + 2) = Vec3(12, 0, 0);
  const int nF = int(m.F.rows());
  m.F.conservativeResize(nF + 2, 3);
  m.F.row(nF) << 0, 0, 1;
  m.F.row(nF + 1) << nV, nV + 1, nV + 2;
  const MeshReport r = analyze(m);
  EXPECT_EQ(r.degenerate_faces, 2);
  EXPECT_EQ(r.degenerate_face_ids, (std::vector<int>{nF, nF + 1}));
  EXPECT_EQ(r.loose_vertices, 0);
  EXPECT_FALSE(r.warnings().empty());

  // face_geometry: zero normal and zero area, never NaN, for both.
  const FaceGeometry g = face_geometry(m.V, m.F);
  EXPECT_TRUE(g.normal.allFinite());
  EXPECT_TRUE(g.area.allFinite());
  for (int f : {nF, nF + 1}) {
    EXPECT_EQ(g.normal.row(f).norm(), 0.0) << f;
    EXPECT_NEAR(g.area(f), 0.0, 1e-15) << f;
  }
  // Zero-length everything: all three corners at one point.
  MatrixX3d V = MatrixX3d::Zero(3, 3);
  const FaceGeometry z = face_geometry(V, test::faces({{0, 1, 2}}));
  EXPECT_TRUE(z.normal.allFinite());
  EXPECT_EQ(z.normal.row(0).norm(), 0.0);
}

TEST(AnalyzeMesh, CountsNonManifoldEdge) {
  const MeshReport r = analyze(test::three_on_edge());
  EXPECT_EQ(r.nonmanifold_edges, 1);
  EXPECT_EQ(r.boundary_edges, 6);
  EXPECT_EQ(r.components, 1);
  EXPECT_FALSE(r.manifold());
}

TEST(AnalyzeMesh, CountsBowtieVertex) {
  const MeshReport r = analyze(test::bowtie());
  EXPECT_EQ(r.nonmanifold_vertices, 1);
  EXPECT_EQ(r.nonmanifold_vertex_ids, (std::vector<int>{0}));
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_EQ(r.components, 2) << "faces that share only a vertex are separate parts";
  EXPECT_EQ(r.boundary_edges, 6);
  EXPECT_FALSE(r.manifold());
  // One of a kind is told in the singular (the CLI prints these as they are).
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_EQ(r.warnings()[0].rfind("1 non-manifold vertex (faces meeting at a single point)", 0), 0u)
      << r.warnings()[0];
}

TEST(AnalyzeMesh, CountsComponentsAndLooseVertices) {
  NamedMesh m = test::two_triangles();
  m.V.conservativeResize(m.V.rows() + 2, 3);
  m.V.bottomRows(2).setConstant(5.0);
  const MeshReport r = analyze(m);
  EXPECT_EQ(r.components, 2);
  EXPECT_EQ(r.loose_vertices, 2);
  EXPECT_EQ(r.boundary_edges, 6);
  EXPECT_EQ(r.nonmanifold_vertices, 0);
  // Loose parts and vertices need no action: they are notes, not warnings.
  EXPECT_TRUE(r.warnings().empty()) << r.warnings().front();
  const std::vector<std::string> notes = r.notes();
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("2 separate parts"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find("2 loose vertices"), std::string::npos) << notes[1];
  m.V.conservativeResize(m.V.rows() - 1, 3);
  EXPECT_EQ(analyze(m).notes()[1], "1 loose vertex used by no face (not moved)");
}

TEST(AnalyzeMesh, CountsInconsistentOrientation) {
  for (const auto& base : test::small_corpus()) {
    SCOPED_TRACE(base.name);
    NamedMesh m = base;
    // Flip face 0: each of its interior edges becomes inconsistent.
    std::swap(m.F(0, 1), m.F(0, 2));
    SurfaceTopology topo(m.F, int(m.V.rows()));
    int interior = 0;
    for (int k = 0; k < 3; ++k)
      interior += topo.edge_face_count(topo.face_edges[0][size_t(k)]) == 2;
    const MeshReport r = analyze_mesh(m.V, m.F, topo);
    EXPECT_GT(interior, 0);
    EXPECT_EQ(r.inconsistent_edges, interior);
    EXPECT_EQ(analyze(base).inconsistent_edges, 0);
  }
}

// ---------------------------------------------------------------------------------------------
// SurfaceTopology

// Invariants of the CSR arrays that hold for any mesh.
void expect_topology_invariants(const MatrixX3i& F, int nV) {
  const SurfaceTopology t(F, nV);
  const int nF = int(F.rows());
  const int nE = int(t.edges.size());
  ASSERT_EQ(t.nF, nF);
  ASSERT_EQ(t.nV, nV);
  ASSERT_EQ(int(t.edge_face_offsets.size()), nE + 1);
  EXPECT_EQ(int(t.edge_faces.size()), 3 * nF);
  ASSERT_EQ(int(t.vertex_face_offsets.size()), nV + 1);
  EXPECT_EQ(int(t.vertex_faces.size()), 3 * nF);
  ASSERT_EQ(int(t.vertex_vertex_offsets.size()), nV + 1);
  EXPECT_EQ(int(t.vertex_vertices.size()), 2 * nE);
  std::set<std::array<int, 2>> unique(t.edges.begin(), t.edges.end());
  EXPECT_EQ(int(unique.size()), nE) << "edges must be unique";
  for (int f = 0; f < nF; ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      const auto& e = t.edges[size_t(t.face_edges[size_t(f)][size_t(k)])];
      EXPECT_EQ(e[0], std::min(a, b));
      EXPECT_EQ(e[1], std::max(a, b));
      // The edge lists f, and f's vertices list f.
      const int ei = t.face_edges[size_t(f)][size_t(k)];
      EXPECT_NE(std::find(t.edge_faces.begin() + t.edge_face_offsets[size_t(ei)],
                          t.edge_faces.begin() + t.edge_face_offsets[size_t(ei) + 1], f),
                t.edge_faces.begin() + t.edge_face_offsets[size_t(ei) + 1]);
      EXPECT_NE(std::find(t.vertex_faces.begin() + t.vertex_face_offsets[size_t(a)],
                          t.vertex_faces.begin() + t.vertex_face_offsets[size_t(a) + 1], f),
                t.vertex_faces.begin() + t.vertex_face_offsets[size_t(a) + 1]);
      // The one-ring of a holds b.
      EXPECT_NE(std::find(t.vertex_vertices.begin() + t.vertex_vertex_offsets[size_t(a)],
                          t.vertex_vertices.begin() + t.vertex_vertex_offsets[size_t(a) + 1], b),
                t.vertex_vertices.begin() + t.vertex_vertex_offsets[size_t(a) + 1]);
      // face_across is symmetric on manifold edges.
      const int g = t.face_across(f, k);
      if (t.edge_face_count(ei) == 2) {
        ASSERT_GE(g, 0);
        bool back = false;
        for (int j = 0; j < 3; ++j) back |= t.face_across(g, j) == f;
        EXPECT_TRUE(back);
      } else {
        EXPECT_EQ(g, -1);
      }
    }
}

TEST(SurfaceTopology, CsrInvariantsOnCorpus) {
  for (const auto& m :
       {test::tetrahedron(), test::cube(), test::grid(5), test::two_triangles(), test::bowtie(),
        test::three_on_edge(), NamedMesh{"head", test::head(4).V, test::head(4).F}}) {
    SCOPED_TRACE(m.name);
    expect_topology_invariants(m.F, int(m.V.rows()));
  }
}

TEST(SurfaceTopology, EulerCharacteristic) {
  struct Case {
    NamedMesh m;
    int chi;
  };
  for (const auto& c : {Case{test::tetrahedron(), 2}, Case{test::cube(), 2}, Case{test::grid(6), 1},
                        Case{test::two_triangles(), 2}}) {
    const SurfaceTopology t(c.m.F, int(c.m.V.rows()));
    EXPECT_EQ(int(c.m.V.rows()) - int(t.edges.size()) + int(c.m.F.rows()), c.chi) << c.m.name;
  }
}

// The builtin head: a sphere cut open at the neck, so a disc: manifold, every edge has one or
// two faces, one boundary loop, chi = 2 - 2g - b = 1.
TEST(SurfaceTopology, BuiltinHeadIsADisc) {
  for (int sub : {3, 4}) {
    SCOPED_TRACE("builtin_head(" + std::to_string(sub) + ")");
    const BuiltinHead& h = test::head(sub);
    const int nV = int(h.V.rows());
    const SurfaceTopology t(h.F, nV);
    int boundary = 0;
    std::vector<int> boundary_degree(size_t(nV), 0);
    std::vector<std::vector<int>> boundary_nbr(static_cast<size_t>(nV));
    for (size_t e = 0; e < t.edges.size(); ++e) {
      const int n = t.edge_face_count(int(e));
      EXPECT_TRUE(n == 1 || n == 2) << "edge " << e << " has " << n << " faces";
      if (n == 1) {
        ++boundary;
        for (int s = 0; s < 2; ++s) {
          ++boundary_degree[size_t(t.edges[e][size_t(s)])];
          boundary_nbr[size_t(t.edges[e][size_t(s)])].push_back(t.edges[e][size_t(1 - s)]);
        }
      }
    }
    EXPECT_GT(boundary, 0);
    // Boundary loops: every boundary vertex has degree 2; count the cycles.
    int loops = 0;
    std::vector<char> seen(size_t(nV), 0);
    for (int v = 0; v < nV; ++v) {
      if (boundary_degree[size_t(v)] == 0) continue;
      EXPECT_EQ(boundary_degree[size_t(v)], 2) << "boundary vertex " << v;
      if (seen[size_t(v)]) continue;
      ++loops;
      std::vector<int> stack{v};
      seen[size_t(v)] = 1;
      while (!stack.empty()) {
        const int u = stack.back();
        stack.pop_back();
        for (int w : boundary_nbr[size_t(u)])
          if (!seen[size_t(w)]) seen[size_t(w)] = 1, stack.push_back(w);
      }
    }
    EXPECT_EQ(loops, 1);
    const int chi = nV - int(t.edges.size()) + int(h.F.rows());
    EXPECT_EQ(chi, 2 - loops);
    const MeshReport r = analyze_mesh(h.V, h.F, t);
    EXPECT_TRUE(r.manifold());
    EXPECT_EQ(r.components, 1);
    EXPECT_EQ(r.degenerate_faces, 0);
    EXPECT_EQ(r.inconsistent_edges, 0);
    EXPECT_EQ(r.loose_vertices, 0);
    EXPECT_EQ(r.boundary_edges, boundary);
  }
  EXPECT_NEAR(double(test::head(4).V.rows()), 2500, 500);
}

TEST(FaceGeometry, UnitNormalsAreasAndCentroidsOnCorpus) {
  for (const auto& m : test::small_corpus()) {
    SCOPED_TRACE(m.name);
    const FaceGeometry g = face_geometry(m.V, m.F);
    for (int f = 0; f < m.F.rows(); ++f) {
      EXPECT_NEAR(g.normal.row(f).norm(), 1.0, 1e-12);
      const Vec3 a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
      EXPECT_NEAR(g.area(f), 0.5 * (b - a).cross(c - a).norm(), 1e-12);
      EXPECT_LE((g.centroid.row(f).transpose() - (a + b + c) / 3).norm(), 1e-12);
    }
  }
  // Closed, outward meshes: the area-weighted normals cancel; the cube's total area is 6.
  const NamedMesh c = test::cube();
  const FaceGeometry g = face_geometry(c.V, c.F);
  EXPECT_NEAR(g.area.sum(), 6.0, 1e-12);
  Vec3 sum = Vec3::Zero();
  for (int f = 0; f < c.F.rows(); ++f) sum += g.area(f) * g.normal.row(f).transpose();
  EXPECT_LE(sum.norm(), 1e-12);
  EXPECT_NEAR(bounding_box_diagonal(c.V), std::sqrt(3.0), 1e-12);
}

}  // namespace
}  // namespace lanteri
