// libFuzzer target for one mesh reader variant (chosen at compile time): the input follows a
// fixed prefix that pins the format, so the fuzzer spends its time inside that reader.
#include <cstddef>
#include <cstdint>
#include <string>

#include "mesh/mesh.h"
#include "mesh/mesh_io.h"

namespace {
#if defined(LANTERI_FUZZ_OBJ)
const std::string kExt = "obj", kPrefix;
#elif defined(LANTERI_FUZZ_PLY_ASCII)
const std::string kExt = "ply", kPrefix = "ply\nformat ascii 1.0\n";
#elif defined(LANTERI_FUZZ_PLY_BINARY)
const std::string kExt = "ply", kPrefix = "ply\nformat binary_little_endian 1.0\n";
#elif defined(LANTERI_FUZZ_STL_ASCII)
const std::string kExt = "stl", kPrefix = "solid ";
#elif defined(LANTERI_FUZZ_STL_BINARY)
const std::string kExt = "stl", kPrefix(80, '\0');
#elif defined(LANTERI_FUZZ_OFF)
const std::string kExt = "off", kPrefix;
#endif
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes = kPrefix;
  bytes.append(reinterpret_cast<const char*>(data), size);
  try {
    const lanteri::PolygonSoup soup = lanteri::read_polygons(bytes, kExt, "fuzz");
    // What a reader returns must be consistent, whatever it was given.
    const size_t n = soup.vertex_count();
    if (soup.polygon_offsets.back() != soup.polygon_vertices.size()) __builtin_trap();
    for (int v : soup.polygon_vertices)
      if (v < 0 || size_t(v) >= n) __builtin_trap();
    for (size_t p = 0; p < soup.polygon_count(); ++p)
      if (soup.polygon_offsets[p + 1] < soup.polygon_offsets[p] + 3) __builtin_trap();
  } catch (const lanteri::InputError&) {
  }
  return 0;
}
