// The readers of core/mesh/mesh_io: exact float64 values, every format variant, and a clean
// InputError (never a hang, a crash or half a mesh) for damaged files.
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "mesh/mesh.h"
#include "mesh/mesh_io.h"

namespace lanteri {
namespace {

std::string error_of(const std::string& data, const std::string& ext) {
  try {
    read_polygons(data, ext, "test");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

template <typename T>
void append(std::string& s, T x) {
  s.append(reinterpret_cast<const char*>(&x), sizeof x);
}

const char* kSquareObj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";

TEST(ReadPolygons, EveryFormatReadsTheSameSquare) {
  const std::string header =
      "element vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  std::string binary_ply = "ply\nformat binary_big_endian 1.0\n" + header;
  auto big = [&](auto x) {
    char b[sizeof x];
    std::memcpy(b, &x, sizeof x);
    for (size_t i = sizeof x; i-- > 0;) binary_ply += b[i];
  };
  for (double x : {0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.}) big(x);
  for (const auto& face : {std::array<int32_t, 3>{0, 1, 2}, std::array<int32_t, 3>{0, 2, 3}}) {
    binary_ply += char(3);
    for (int32_t v : face) big(v);
  }
  std::string stl(80, '\0');
  append(stl, uint32_t(2));
  const float tris[2][9] = {{0, 0, 0, 1, 0, 0, 1, 1, 0}, {0, 0, 0, 1, 1, 0, 0, 1, 0}};
  for (const auto& t : tris) {
    for (int k = 0; k < 3; ++k) append(stl, 0.0f);
    for (float x : t) append(stl, x);
    append(stl, uint16_t(0));
  }
  const std::pair<std::string, std::string> files[] = {
      {"obj", kSquareObj},
      {"obj", "  v 0 0 0\r\n\tv 1 0 0\r\nv 1 1 0\nv 0 1 0\n  f 1/1 2/2 3/3\nf -4 -2 -1\n"},
      {"off", "OFF\n# c\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"},
      {"ply",
       "ply\nformat ascii 1.0\n" + header + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"},
      {"ply", binary_ply},
      {"stl", stl},
  };
  for (const auto& [ext, data] : files) {
    SCOPED_TRACE(ext + ": " + data.substr(0, 30));
    const PolygonSoup soup = read_polygons(data, ext, "test");
    ASSERT_EQ(soup.vertex_count(), 4u);
    ASSERT_EQ(soup.polygon_count(), 2u);
    EXPECT_EQ(soup.xyz, (std::vector<double>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
    EXPECT_EQ(soup.polygon_vertices, (std::vector<int>{0, 1, 2, 0, 2, 3}));
  }
}

TEST(ReadPolygons, ReadsFloat64Exactly) {
  const PolygonSoup soup =
      read_polygons("v 10000000.123456789 1e-300 -0.1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "obj", "t");
  EXPECT_EQ(soup.xyz[0], 10000000.123456789);
  EXPECT_EQ(soup.xyz[1], 1e-300);
  EXPECT_EQ(soup.xyz[2], -0.1);
}

TEST(ReadPolygons, DamagedFilesGetOneSentence) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n0 0 0\n";
  const std::pair<std::string, std::string> cases[][1] = {
      {{"ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"}},
      {{"ply", ply}},
      {{"obj", std::string(kSquareObj) + "f 1 2 5\n"}},
      {{"obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"}},
      {{"obj", "v 0 0 0\nf 1 2\n"}},
      {{"off", "OFF\n3 1 0\n0 0 0\n1 0 0\n"}},
      {{"off", "OFF\n999999999 1 0\n0 0 0\n"}},
      {{"stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"}},
      {{"stl", std::string(80, ' ') + "\x05\0\0\0" + std::string(100, '\0')}},
  };
  const char* needles[] = {"end_header", "truncated", "vertex 5",  "NaN",      "three",
                           "truncated",  "damaged",   "truncated", "truncated"};
  for (size_t i = 0; i < std::size(cases); ++i) {
    const auto& [ext, data] = cases[i][0];
    SCOPED_TRACE(data.substr(0, 40));
    const std::string e = error_of(data, ext);
    EXPECT_NE(e.find(needles[i]), std::string::npos) << e;
  }
}

TEST(WriteFileAtomically, ReplacesWholeOrNotAtAll) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "lanteri_test_mesh_io";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string target = (dir / "out.txt").string();
  write_file_atomically(target, "first");
  write_file_atomically(target, "second");
  std::ifstream in(target);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "second");
  EXPECT_THROW(write_file_atomically((dir / "missing" / "x").string(), "x"), InputError);
  EXPECT_THROW(write_file_atomically(dir.string(), "x"), InputError);  // a folder
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1)
      << "no temporary file may be left behind";
  EXPECT_TRUE(same_file(target, (dir / "." / "out.txt").string()));
  EXPECT_FALSE(same_file(target, (dir / "other.txt").string()));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lanteri
