// Mesh files in and out: the readers of OBJ, PLY (ASCII and binary), STL (ASCII and binary) and
// OFF, and atomic, checked writes.
//
// The readers parse a buffer already in memory, in float64, and check every count a header
// declares against the bytes present and a memory budget before anything is reserved, so a
// hostile or damaged file is refused with one sentence instead of hanging, exhausting memory or
// loading half a mesh. Polygons are kept as the file lists them (fan-triangulated later by
// load_mesh), so vertex and face order always follow the file.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace lanteri {

// What a reader will hold in memory, whatever a file claims.
struct ReadLimits {
  size_t max_file_bytes = size_t(4) << 30;  // 4 GiB: a 375k scan is ~30 MB as ASCII OBJ
  size_t max_vertices = 50'000'000;
  size_t max_polygons = 100'000'000;
  size_t max_polygon_corners = 1'000'000;  // one polygon's vertex count
};

// Polygons as listed in a file: positions xyz (3 per vertex) and polygons in CSR form.
struct PolygonSoup {
  std::vector<double> xyz;              // #V * 3
  std::vector<size_t> polygon_offsets;  // #P + 1
  std::vector<int> polygon_vertices;    // 0-based vertex indices
  size_t vertex_count() const { return xyz.size() / 3; }
  size_t polygon_count() const { return polygon_offsets.size() - 1; }
};

// Parses `data` as the format `ext` names ("obj", "ply", "stl", "off"). `name` is the file name
// error messages quote. Throws InputError for anything it cannot read exactly.
PolygonSoup read_polygons(std::string_view data, const std::string& ext, const std::string& name,
                          const ReadLimits& limits = {});

// Reads a whole file, refusing one larger than the limit before reading it.
std::string read_file_bytes(const std::string& path, const ReadLimits& limits = {});

// Writes `bytes` to a temporary file beside `path`, checks every write, the flush to disk and the
// close, then renames it over `path`: a full disk or a kill mid-write leaves any previous file
// whole. Throws InputError (and removes the temporary file) when anything fails.
void write_file_atomically(const std::string& path, std::string_view bytes);

// True if the two paths name the same file (the same inode, or the same absolute path for files
// that do not exist yet).
bool same_file(const std::string& a, const std::string& b);

}  // namespace lanteri
