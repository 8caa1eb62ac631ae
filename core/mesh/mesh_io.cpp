#include "mesh/mesh_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <unordered_map>

#include "mesh/mesh.h"

namespace lanteri {
namespace {

// ---------------------------------------------------------------------------------------------
// Text scanning

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Splits off the next whitespace-separated token of a line.
std::string_view next_token(std::string_view& s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  size_t n = 0;
  while (n < s.size() && !is_space(s[n])) ++n;
  const std::string_view token = s.substr(0, n);
  s.remove_prefix(n);
  return token;
}

// Lines of a text buffer, numbered from 1, without their line ends.
class Lines {
 public:
  explicit Lines(std::string_view data) : rest_(data) {}
  bool next(std::string_view& line) {
    if (rest_.empty()) return false;
    const size_t end = rest_.find('\n');
    line = rest_.substr(0, end);
    rest_.remove_prefix(end == std::string_view::npos ? rest_.size() : end + 1);
    ++number_;
    return true;
  }
  size_t number() const { return number_; }
  size_t bytes_left() const { return rest_.size(); }

 private:
  std::string_view rest_;
  size_t number_ = 0;
};

bool parse_double(std::string_view token, double& x) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto r = std::from_chars(token.data(), token.data() + token.size(), x);
  return r.ec == std::errc() && r.ptr == token.data() + token.size();
}

bool parse_int64(std::string_view token, int64_t& x) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto r = std::from_chars(token.data(), token.data() + token.size(), x);
  return r.ec == std::errc() && r.ptr == token.data() + token.size();
}

std::string quote(std::string_view s) {
  std::string q(s.substr(0, 40));
  for (char& c : q)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + q + (s.size() > 40 ? "...'" : "'");
}

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw InputError("'" + name + "': " + what);
}

[[noreturn]] void fail_line(const std::string& name, size_t line, const std::string& what) {
  fail(name, "line " + std::to_string(line) + ": " + what);
}

void check_count(const std::string& name, const char* what, uint64_t count, uint64_t limit) {
  if (count > limit)
    fail(name, "declares " + std::to_string(count) + " " + what + ", more than the " +
                   std::to_string(limit) +
                   " Lanteri reads: the file is damaged, or decimate the mesh");
}

// A count a header declares, against the bytes left: each element needs at least `min_bytes`.
void check_fits(const std::string& name, const std::string& what, uint64_t count,
                uint64_t min_bytes, uint64_t bytes_left) {
  if (min_bytes > 0 && count > bytes_left / min_bytes)
    fail(name, "declares " + std::to_string(count) + " " + what + " (at least " +
                   std::to_string(min_bytes) + " bytes each) but only " +
                   std::to_string(bytes_left) + " bytes follow: the file is truncated or damaged");
}

class SoupBuilder {
 public:
  SoupBuilder(const std::string& name, const ReadLimits& limits) : name_(name), limits_(limits) {
    soup_.polygon_offsets.push_back(0);
  }
  void add_vertex(double x, double y, double z) {
    if (soup_.vertex_count() >= limits_.max_vertices)
      check_count(name_, "vertices", soup_.vertex_count() + 1, limits_.max_vertices);
    soup_.xyz.insert(soup_.xyz.end(), {x, y, z});
  }
  void add_corner(int v) { soup_.polygon_vertices.push_back(v); }
  void end_polygon() {
    if (soup_.polygon_count() >= limits_.max_polygons)
      check_count(name_, "faces", soup_.polygon_count() + 1, limits_.max_polygons);
    soup_.polygon_offsets.push_back(soup_.polygon_vertices.size());
  }
  size_t corners_in_polygon() const {
    return soup_.polygon_vertices.size() - soup_.polygon_offsets.back();
  }
  PolygonSoup& soup() { return soup_; }

 private:
  const std::string& name_;
  const ReadLimits& limits_;
  PolygonSoup soup_;
};

// Every face index in range, or an error that names the first one out of range.
void check_indices(const std::string& name, const PolygonSoup& soup) {
  const int64_t n = int64_t(soup.vertex_count());
  for (size_t p = 0; p < soup.polygon_count(); ++p)
    for (size_t i = soup.polygon_offsets[p]; i < soup.polygon_offsets[p + 1]; ++i)
      if (soup.polygon_vertices[i] < 0 || soup.polygon_vertices[i] >= n)
        fail(name, "face " + std::to_string(p) + " uses vertex " +
                       std::to_string(soup.polygon_vertices[i]) +
                       " (counting from 0), but the file has " + std::to_string(n) +
                       " vertices: the face list is corrupt");
}

// ---------------------------------------------------------------------------------------------
// OBJ: `v x y z`, `f a b c ...` with `a`, `a/t`, `a//n` or `a/t/n`, negative = relative.

PolygonSoup read_obj(std::string_view data, const std::string& name, const ReadLimits& limits) {
  SoupBuilder out(name, limits);
  Lines lines(data);
  std::string_view line;
  int64_t largest = 0;
  size_t largest_line = 0;
  while (lines.next(line)) {
    std::string_view rest = line;
    const std::string_view key = next_token(rest);
    if (key == "v") {
      double p[3];
      for (double& x : p) {
        const std::string_view t = next_token(rest);
        if (t.empty())
          fail_line(name, lines.number(), "a vertex needs three coordinates (v x y z)");
        if (!parse_double(t, x)) fail_line(name, lines.number(), quote(t) + " is not a number");
        if (!std::isfinite(x))
          fail_line(name, lines.number(),
                    "vertex coordinate " + quote(t) + " is NaN or infinite: fix or delete it");
      }
      out.add_vertex(p[0], p[1], p[2]);
    } else if (key == "f" || key == "fo") {
      const int64_t defined = int64_t(out.soup().vertex_count());
      for (std::string_view t = next_token(rest); !t.empty(); t = next_token(rest)) {
        const std::string_view index = t.substr(0, t.find('/'));
        int64_t i = 0;
        if (!parse_int64(index, i) || i == 0)
          fail_line(name, lines.number(),
                    quote(t) + " is not a vertex index (they count from 1, or back from -1)");
        i = i < 0 ? defined + i : i - 1;
        if (i < 0 || i > int64_t(std::numeric_limits<int>::max()))
          fail_line(name, lines.number(),
                    "face refers to vertex " + std::string(index) + ", which does not exist");
        if (i >= largest) largest = i, largest_line = lines.number();
        if (out.corners_in_polygon() >= limits.max_polygon_corners)
          fail_line(name, lines.number(), "a face has more corners than Lanteri reads");
        out.add_corner(int(i));
      }
      if (out.corners_in_polygon() < 3)
        fail_line(name, lines.number(), "a face needs at least three vertices");
      out.end_polygon();
    }
    // Everything else (vt, vn, g, o, s, usemtl, mtllib, l, comments) carries no geometry.
  }
  if (out.soup().polygon_count() > 0 && largest >= int64_t(out.soup().vertex_count()))
    fail_line(name, largest_line,
              "face uses vertex " + std::to_string(largest + 1) + ", but the file has " +
                  std::to_string(out.soup().vertex_count()) +
                  " vertices: the face list is corrupt");
  return std::move(out.soup());
}

// ---------------------------------------------------------------------------------------------
// OFF: `[ST][C][N]OFF`, `nV nF nE`, vertex lines, then `n i1 .. in` face lines.

PolygonSoup read_off(std::string_view data, const std::string& name, const ReadLimits& limits) {
  SoupBuilder out(name, limits);
  Lines lines(data);
  std::string_view line;
  // Next line with content, comments removed.
  auto content = [&](std::string_view& l) {
    while (lines.next(l)) {
      l = trim(l.substr(0, l.find('#')));
      if (!l.empty()) return true;
    }
    return false;
  };
  if (!content(line)) fail(name, "the file is empty");
  std::string_view rest = line;
  const std::string_view header = next_token(rest);
  const size_t off_at = header.rfind("OFF");
  if (off_at == std::string_view::npos || off_at + 3 != header.size())
    fail(name, "an OFF file starts with OFF (got " + quote(header) + ")");
  if (header.find_first_of("4n") != std::string_view::npos)
    fail(name, "4D and n-dimensional OFF files are not supported: save it as 3D OFF, OBJ or PLY");
  if (trim(rest).rfind("BINARY", 0) == 0)
    fail(name, "binary OFF is not supported: save it as ASCII OFF, OBJ or PLY");
  if (trim(rest).empty() && !content(rest))
    fail(name, "the file ends before the vertex and face counts");
  int64_t counts[2];
  for (int64_t& c : counts) {
    const std::string_view t = next_token(rest);
    if (!parse_int64(t, c) || c < 0)
      fail_line(name, lines.number(), "expected the vertex and face counts, got " + quote(t));
  }
  check_count(name, "vertices", uint64_t(counts[0]), limits.max_vertices);
  check_count(name, "faces", uint64_t(counts[1]), limits.max_polygons);
  check_fits(name, "vertices", uint64_t(counts[0]), 6, lines.bytes_left());  // "0 0 0\n"
  check_fits(name, "faces", uint64_t(counts[1]), 2, lines.bytes_left());     // "0\n"
  for (int64_t v = 0; v < counts[0]; ++v) {
    if (!content(line))
      fail(name, "the file ends after " + std::to_string(v) + " of " + std::to_string(counts[0]) +
                     " vertices: it is truncated");
    double p[3];
    for (double& x : p) {
      const std::string_view t = next_token(line);
      if (!parse_double(t, x))
        fail_line(name, lines.number(), "expected a vertex coordinate, got " + quote(t));
    }
    out.add_vertex(p[0], p[1], p[2]);
  }
  for (int64_t f = 0; f < counts[1]; ++f) {
    if (!content(line))
      fail(name, "the file ends after " + std::to_string(f) + " of " + std::to_string(counts[1]) +
                     " faces: it is truncated");
    int64_t n = 0;
    if (!parse_int64(next_token(line), n) || n < 3)
      fail_line(name, lines.number(), "a face line starts with its vertex count, at least 3");
    if (uint64_t(n) > limits.max_polygon_corners)
      fail_line(name, lines.number(), "a face has more corners than Lanteri reads");
    for (int64_t k = 0; k < n; ++k) {
      int64_t i = 0;
      const std::string_view t = next_token(line);
      if (!parse_int64(t, i))
        fail_line(name, lines.number(),
                  "the face lists fewer vertex indices than its count, or " + quote(t));
      if (i < 0 || i >= counts[0])
        fail_line(name, lines.number(),
                  "face uses vertex " + std::to_string(i) +
                      " (counting from 0), but the file has " + std::to_string(counts[0]) +
                      " vertices");
      out.add_corner(int(i));
    }
    out.end_polygon();
  }
  return std::move(out.soup());
}

// ---------------------------------------------------------------------------------------------
// PLY: ASCII, binary little- and big-endian; any element and property types.

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

bool ply_type(std::string_view s, PlyType& t) {
  static const std::map<std::string_view, PlyType> types = {
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16},  {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  const auto it = types.find(s);
  if (it == types.end()) return false;
  t = it->second;
  return true;
}

size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8:
      return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
      return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 1;
}

struct PlyProperty {
  std::string name;
  bool list = false;
  PlyType count_type = PlyType::UInt8, type = PlyType::Float32;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { Ascii, BinaryLittle, BinaryBig };

struct PlyHeader {
  PlyFormat format = PlyFormat::Ascii;
  std::vector<PlyElement> elements;
  size_t body_offset = 0;
};

PlyHeader read_ply_header(std::string_view data, const std::string& name) {
  PlyHeader h;
  Lines lines(data);
  std::string_view line;
  if (!lines.next(line) || trim(line) != "ply") fail(name, "a PLY file starts with the line ply");
  bool format_seen = false, ended = false;
  while (lines.next(line)) {
    std::string_view rest = line;
    const std::string_view key = next_token(rest);
    if (key == "end_header") {
      ended = true;
      break;
    }
    if (key.empty() || key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      const std::string_view f = next_token(rest);
      if (f == "ascii")
        h.format = PlyFormat::Ascii;
      else if (f == "binary_little_endian")
        h.format = PlyFormat::BinaryLittle;
      else if (f == "binary_big_endian")
        h.format = PlyFormat::BinaryBig;
      else
        fail_line(name, lines.number(), "unknown PLY format " + quote(f));
      format_seen = true;
    } else if (key == "element") {
      PlyElement e;
      e.name = std::string(next_token(rest));
      int64_t count = -1;
      if (e.name.empty() || !parse_int64(next_token(rest), count) || count < 0)
        fail_line(name, lines.number(), "an element line is `element NAME COUNT`");
      e.count = uint64_t(count);
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) fail_line(name, lines.number(), "a property before any element");
      PlyProperty p;
      std::string_view t = next_token(rest);
      if (t == "list") {
        p.list = true;
        if (!ply_type(next_token(rest), p.count_type))
          fail_line(name, lines.number(), "unknown list count type");
        if (p.count_type == PlyType::Float32 || p.count_type == PlyType::Float64)
          fail_line(name, lines.number(), "a list count must be an integer type");
        t = next_token(rest);
      }
      if (!ply_type(t, p.type))
        fail_line(name, lines.number(), "unknown property type " + quote(t));
      p.name = std::string(next_token(rest));
      h.elements.back().properties.push_back(std::move(p));
    } else {
      fail_line(name, lines.number(), "unknown header line " + quote(line));
    }
  }
  if (!ended) fail(name, "the PLY header has no end_header line: the file is damaged or truncated");
  if (!format_seen) fail(name, "the PLY header has no format line");
  h.body_offset = data.size() - lines.bytes_left();
  return h;
}

// Reads the values of a PLY body one at a time, ASCII or binary.
class PlyValues {
 public:
  PlyValues(std::string_view body, PlyFormat format, const std::string& name)
      : rest_(body), format_(format), name_(name) {}

  double next(PlyType t, const char* where) {
    if (format_ == PlyFormat::Ascii) return next_ascii(where);
    const size_t n = ply_size(t);
    if (rest_.size() < n) truncated(where);
    unsigned char b[8];
    std::memcpy(b, rest_.data(), n);
    rest_.remove_prefix(n);
    if (format_ == PlyFormat::BinaryBig)
      for (size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    switch (t) {
      case PlyType::Int8:
        return double(int8_t(b[0]));
      case PlyType::UInt8:
        return double(b[0]);
      case PlyType::Int16:
        return double(load<int16_t>(b));
      case PlyType::UInt16:
        return double(load<uint16_t>(b));
      case PlyType::Int32:
        return double(load<int32_t>(b));
      case PlyType::UInt32:
        return double(load<uint32_t>(b));
      case PlyType::Float32:
        return double(load<float>(b));
      case PlyType::Float64:
        return load<double>(b);
    }
    return 0;
  }
  // Bytes (binary) or characters (ASCII) left: a bound on how many values can follow.
  size_t bytes_left() const { return rest_.size(); }
  bool ascii() const { return format_ == PlyFormat::Ascii; }

 private:
  template <typename T>
  static T load(const unsigned char* b) {
    T x;
    std::memcpy(&x, b, sizeof x);
    return x;
  }
  double next_ascii(const char* where) {
    size_t i = 0;
    while (i < rest_.size() && (is_space(rest_[i]) || rest_[i] == '\n')) ++i;
    size_t j = i;
    while (j < rest_.size() && !is_space(rest_[j]) && rest_[j] != '\n') ++j;
    if (i == j) truncated(where);
    double x = 0;
    const std::string_view token = rest_.substr(i, j - i);
    if (!parse_double(token, x)) fail(name_, quote(token) + " in " + where + " is not a number");
    rest_.remove_prefix(j);
    return x;
  }
  [[noreturn]] void truncated(const char* where) {
    fail(name_, std::string("the file ends inside ") + where + ": it is truncated");
  }
  std::string_view rest_;
  PlyFormat format_;
  const std::string& name_;
};

int ply_index(double x, const std::string& name) {
  if (!(x >= 0) || x > double(std::numeric_limits<int>::max()) || x != std::floor(x))
    fail(name, "a face uses vertex index " + std::to_string(x) + ": the face list is corrupt");
  return int(x);
}

PolygonSoup read_ply(std::string_view data, const std::string& name, const ReadLimits& limits) {
  const PlyHeader h = read_ply_header(data, name);
  SoupBuilder out(name, limits);
  PlyValues values(data.substr(h.body_offset), h.format, name);
  bool have_vertices = false;
  for (const PlyElement& e : h.elements) {
    // The smallest an item of this element can be, to bound the count before reading.
    uint64_t min_bytes = 0;
    for (const auto& p : e.properties)
      min_bytes += values.ascii() ? 2 : ply_size(p.list ? p.count_type : p.type);
    if (e.properties.empty()) continue;  // no data to read at all
    check_fits(name, e.name + " elements", e.count, min_bytes, values.bytes_left());
    const bool vertex = e.name == "vertex", face = e.name == "face";
    int xyz[3] = {-1, -1, -1}, indices = -1;
    for (size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      for (int c = 0; c < 3; ++c)
        if (vertex && !p.list && p.name == std::string(1, char('x' + c))) xyz[c] = int(k);
      if (face && p.list && (p.name == "vertex_indices" || p.name == "vertex_index"))
        indices = int(k);
    }
    if (vertex) {
      if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
        fail(name, "the vertex element has no x, y and z properties");
      check_count(name, "vertices", e.count, limits.max_vertices);
      have_vertices = true;
    }
    if (face) {
      if (indices < 0) fail(name, "the face element has no vertex_indices list");
      check_count(name, "faces", e.count, limits.max_polygons);
    }
    const std::string where = e.name + " element";
    for (uint64_t item = 0; item < e.count; ++item) {
      double p[3] = {0, 0, 0};
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const auto& prop = e.properties[k];
        if (!prop.list) {
          const double x = values.next(prop.type, where.c_str());
          for (int c = 0; c < 3; ++c)
            if (int(k) == xyz[c]) p[c] = x;
          continue;
        }
        const double n = values.next(prop.count_type, where.c_str());
        if (!(n >= 0) || n > double(limits.max_polygon_corners))
          fail(name, "a list in the " + where + " has " + std::to_string(n) + " items");
        const uint64_t items = uint64_t(n);
        check_fits(name, "list items", items, values.ascii() ? 2 : ply_size(prop.type),
                   values.bytes_left());
        const bool keep = face && int(k) == indices;
        if (keep && items < 3) fail(name, "a face has fewer than three vertices");
        for (uint64_t i = 0; i < items; ++i) {
          const double x = values.next(prop.type, where.c_str());
          if (keep) out.add_corner(ply_index(x, name));
        }
        if (keep) out.end_polygon();
      }
      if (vertex) out.add_vertex(p[0], p[1], p[2]);
    }
  }
  if (!have_vertices) fail(name, "the PLY file has no vertex element");
  check_indices(name, out.soup());
  return std::move(out.soup());
}

// ---------------------------------------------------------------------------------------------
// STL: binary (80-byte header, uint32 count, 50 bytes per triangle) or ASCII. Corners repeated
// per facet are merged where their coordinates are equal, in order of first appearance.

class CornerMerger {
 public:
  explicit CornerMerger(SoupBuilder& out) : out_(out) {}
  void add(double x, double y, double z) {
    const Key key{x + 0.0, y + 0.0, z + 0.0};  // + 0.0 makes -0 and 0 one corner
    auto [it, inserted] = index_.emplace(key, int(out_.soup().vertex_count()));
    if (inserted) out_.add_vertex(x, y, z);
    out_.add_corner(it->second);
  }

 private:
  struct Key {
    double x, y, z;
    bool operator==(const Key& o) const {
      return std::memcmp(this, &o, sizeof(Key)) == 0;  // NaNs equal to themselves
    }
  };
  struct Hash {
    size_t operator()(const Key& k) const {
      uint64_t h[3];
      std::memcpy(h, &k, sizeof h);
      return size_t(h[0] * 0x9E3779B97F4A7C15ull ^ (h[1] + 0x632BE59BD9B4E019ull) * 31 ^ h[2]);
    }
  };
  SoupBuilder& out_;
  std::unordered_map<Key, int, Hash> index_;
};

PolygonSoup read_binary_stl(std::string_view data, const std::string& name,
                            const ReadLimits& limits) {
  uint32_t count = 0;
  std::memcpy(&count, data.data() + 80, 4);
  const uint64_t needed = 84 + uint64_t(count) * 50;
  if (needed != data.size())
    fail(name, "binary STL declares " + std::to_string(count) + " triangles (" +
                   std::to_string(needed) + " bytes) but the file has " +
                   std::to_string(data.size()) + " bytes: it is truncated or damaged");
  check_count(name, "faces", count, limits.max_polygons);
  SoupBuilder out(name, limits);
  CornerMerger corners(out);
  for (uint32_t t = 0; t < count; ++t) {
    const char* facet = data.data() + 84 + size_t(t) * 50 + 12;  // skip the normal
    for (int k = 0; k < 3; ++k) {
      float p[3];
      std::memcpy(p, facet + 12 * k, 12);
      corners.add(p[0], p[1], p[2]);
    }
    out.end_polygon();
  }
  return std::move(out.soup());
}

PolygonSoup read_ascii_stl(std::string_view data, const std::string& name,
                           const ReadLimits& limits) {
  SoupBuilder out(name, limits);
  CornerMerger corners(out);
  Lines lines(data);
  std::string_view line;
  enum { Outside, InSolid, InFacet, InLoop } state = Outside;
  size_t facets = 0;
  auto expect = [&](bool ok, const std::string& what) {
    if (!ok) fail_line(name, lines.number(), what);
  };
  while (lines.next(line)) {
    std::string_view rest = line;
    const std::string_view key = next_token(rest);
    if (key.empty()) continue;
    if (state == Outside) {
      expect(key == "solid", "expected `solid`, got " + quote(key));
      state = InSolid;
    } else if (state == InSolid) {
      if (key == "endsolid") {
        state = Outside;
        continue;
      }
      expect(key == "facet", "expected `facet` or `endsolid`, got " + quote(key));
      state = InFacet;
    } else if (state == InFacet) {
      if (key == "outer") {
        expect(next_token(rest) == "loop", "expected `outer loop`");
        state = InLoop;
        continue;
      }
      expect(key == "endfacet", "expected `outer loop` or `endfacet`, got " + quote(key));
      expect(out.corners_in_polygon() >= 3, "a facet needs three vertices");
      out.end_polygon();
      ++facets;
      state = InSolid;
    } else {  // InLoop
      if (key == "endloop") {
        state = InFacet;
        continue;
      }
      expect(key == "vertex", "expected `vertex` or `endloop`, got " + quote(key));
      double p[3];
      for (double& x : p) {
        const std::string_view t = next_token(rest);
        expect(parse_double(t, x), "expected a vertex coordinate, got " + quote(t));
        expect(std::isfinite(x),
               "vertex coordinate " + quote(t) + " is NaN or infinite: fix or delete it");
      }
      expect(out.corners_in_polygon() < limits.max_polygon_corners, "a facet is too large");
      corners.add(p[0], p[1], p[2]);
    }
  }
  if (state != Outside)
    fail(name, "the file ends inside a solid after " + std::to_string(facets) +
                   " facets, without `endsolid`: it is truncated");
  return std::move(out.soup());
}

PolygonSoup read_stl(std::string_view data, const std::string& name, const ReadLimits& limits) {
  const std::string_view start = trim(data.substr(0, 512));
  const bool text =
      start.rfind("solid", 0) == 0 && data.substr(0, 1024).find('\0') == std::string_view::npos;
  if (data.size() >= 84) {
    uint32_t count = 0;
    std::memcpy(&count, data.data() + 80, 4);
    if (!text || 84 + uint64_t(count) * 50 == data.size())
      return read_binary_stl(data, name, limits);
  }
  if (!text)
    fail(name, "too short for a binary STL and not an ASCII one (which starts with solid)");
  return read_ascii_stl(data, name, limits);
}

}  // namespace

PolygonSoup read_polygons(std::string_view data, const std::string& ext, const std::string& name,
                          const ReadLimits& limits) {
  if (data.size() > limits.max_file_bytes)
    check_count(name, "bytes", data.size(), limits.max_file_bytes);
  if (ext == "obj") return read_obj(data, name, limits);
  if (ext == "off") return read_off(data, name, limits);
  if (ext == "ply") return read_ply(data, name, limits);
  if (ext == "stl") return read_stl(data, name, limits);
  throw InputError("'" + name + "' is not a mesh format Lanteri reads: use OBJ, PLY, STL or OFF");
}

std::string read_file_bytes(const std::string& path, const ReadLimits& limits) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError("cannot open '" + path + "': check the path and permissions" +
                     (std::filesystem::exists(path, ec) ? " (it is not a regular file)" : ""));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open '" + path + "': check the path and permissions");
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError("cannot read the size of '" + path + "': " + ec.message());
  if (size > limits.max_file_bytes)
    throw InputError("'" + path + "' is " + std::to_string(size) + " bytes, more than the " +
                     std::to_string(limits.max_file_bytes) + " Lanteri reads");
  std::string bytes(size_t(size), '\0');
  in.read(bytes.data(), std::streamsize(size));
  if (size_t(in.gcount()) != size)
    throw InputError("could not read all of '" + path + "': it changed while being read");
  return bytes;
}

void write_file_atomically(const std::string& path, std::string_view bytes) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (fs::exists(target, ec) && !fs::is_regular_file(target, ec))
    throw InputError("cannot write '" + path +
                     "': it is not a regular file (a folder or a device); name a file instead");
  std::string temp = (folder / ("." + target.filename().string() + ".lanteri-XXXXXX")).string();
  const int fd = mkstemp(temp.data());
  if (fd < 0)
    throw InputError("cannot write '" + path + "': " + std::strerror(errno) +
                     " (check the folder exists and is writable)");
  auto give_up = [&](const std::string& what, int error) {
    ::close(fd);
    ::unlink(temp.c_str());
    throw InputError(
        "writing '" + path + "' failed: " + what + ": " + std::strerror(error) +
        (error == ENOSPC || error == EFBIG || error == EDQUOT ? " (is the disk full?)" : "") +
        "; the previous file, if any, is unchanged");
  };
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) give_up("write", n < 0 ? errno : ENOSPC);
    done += size_t(n);
  }
  if (::fsync(fd) != 0 && errno != EINVAL) give_up("flush to disk", errno);
  // mkstemp makes the file 0600; give it the permissions a new file would get.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(temp.c_str());
    throw InputError("writing '" + path + "' failed: close: " + std::strerror(error));
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(temp.c_str());
    throw InputError("cannot write '" + path + "': " + std::strerror(error));
  }
}

bool same_file(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(fs::absolute(a), ec) == fs::weakly_canonical(fs::absolute(b), ec);
}

}  // namespace lanteri
