#include "checked_io.h"

#include <charconv>
#include <limits>

#include "mesh/mesh.h"
#include "mesh/mesh_io.h"

namespace lanteri::cli {

int64_t parse_whole_number(const std::string& flag, const std::string& text, int64_t lo,
                           int64_t hi) {
  int64_t x = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), x);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size())
    throw UsageError(flag + " needs a whole number, got '" + text + "'");
  if (x < lo || x > hi)
    throw UsageError(flag + " must be from " + std::to_string(lo) + " to " + std::to_string(hi) +
                     ", got " + text);
  return x;
}

int json_int(const nlohmann::json& x, const std::string& what, int64_t lo, int64_t hi) {
  bool ok = x.is_number_integer();
  int64_t v = 0;
  if (x.is_number_unsigned()) {
    const uint64_t u = x.get<uint64_t>();
    ok = u <= uint64_t(std::numeric_limits<int64_t>::max());
    v = ok ? int64_t(u) : 0;
  } else if (ok) {
    v = x.get<int64_t>();
  }
  if (!ok || v < lo || v > hi)
    throw InputError(what + " must be whole numbers from " + std::to_string(lo) + " to " +
                     std::to_string(hi) + ", got " + x.dump().substr(0, 40));
  return int(v);
}

void check_outputs(const NamedPaths& inputs, const NamedPaths& outputs) {
  for (size_t i = 0; i < outputs.size(); ++i) {
    const auto& [flag, path] = outputs[i];
    if (path.empty()) continue;
    for (const auto& [input_flag, input] : inputs)
      if (!input.empty() && same_file(path, input))
        throw UsageError(flag + " '" + path + "' is the " + input_flag +
                         " file: write the result to another file");
    for (size_t j = 0; j < i; ++j)
      if (!outputs[j].second.empty() && same_file(path, outputs[j].second))
        throw UsageError(flag + " and " + outputs[j].first + " both name '" + path +
                         "': give each output its own file");
  }
}

void write_text_file(const std::string& path, const std::string& text) {
  write_file_atomically(path, text);
}

}  // namespace lanteri::cli
