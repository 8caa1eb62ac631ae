#include "cli_common.h"

#include <algorithm>
#include <fstream>

#include "checked_io.h"

namespace lanteri::cli {

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open '" + path + "'");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw InputError("'" + path + "' is not valid JSON: " + e.what());
  }
}

std::vector<int> read_labels(const std::string& path, int faces) {
  const json j = read_json(path);
  const json& list = j.is_array() ? j : j.value("labels", json());
  if (!list.is_array())
    throw InputError("'" + path + "' has no \"labels\" list (one int per face)");
  std::vector<int> labels;
  labels.reserve(list.size());
  for (const auto& x : list) {
    labels.push_back(json_int(x, "'" + path + "': labels", -1, INT32_MAX));  // 2^32 never wraps
  }
  if (int(labels.size()) != faces)
    throw InputError("'" + path + "' has " + std::to_string(labels.size()) +
                     " labels but the mesh has " + std::to_string(faces) + " (triangulated) faces");
  return labels;
}

std::vector<std::string> read_region_names(const std::string& path) {
  const json j = read_json(path);
  if (!j.is_object() || !j.contains("region_names")) return {};
  const json& names = j["region_names"];
  if (!names.is_array())
    throw InputError("'" + path + "': \"region_names\" must be a list of plane names");
  std::vector<std::string> out;
  for (const auto& n : names) {
    if (!n.is_string())
      throw InputError("'" + path + "': \"region_names\" must be a list of plane names");
    out.push_back(n.get<std::string>());
  }
  // Files written before the names were per region held one per template plane: not these ids.
  if (!j.contains("regions") || !j["regions"].is_number_integer() ||
      j["regions"].get<long long>() != (long long)out.size())
    return {};
  return out;
}

std::map<std::string, Landmark> read_landmarks(const std::string& path, const MatrixX3d& V,
                                               const MatrixX3i& F) {
  const json j = read_json(path);
  if (!j.is_object()) throw InputError("'" + path + "' must map landmark names to [x, y, z]");
  std::map<std::string, Landmark> landmarks;
  for (const auto& [name, value] : j.items()) {
    const auto& known = landmark_names();
    if (std::find(known.begin(), known.end(), name) == known.end())
      throw InputError("unknown landmark '" + name + "' in '" + path + "'");
    const json& p = value.is_object() ? value.value("position", json()) : value;
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() ||
        !p[2].is_number())
      throw InputError("landmark '" + name + "' in '" + path +
                       "' must be [x, y, z] or {\"position\": [x, y, z]}");
    landmarks[name] = landmark_from_point(V, F, name, Vec3(p[0], p[1], p[2]));
  }
  return landmarks;
}

}  // namespace lanteri::cli
