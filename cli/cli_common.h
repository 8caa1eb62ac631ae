// What the `lanteri` commands share: usage errors, and reading the JSON files they take.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "mesh/mesh.h"
#if __has_include("mesh/landmarks.h")
#include "mesh/landmarks.h"
#endif
#include "stylization/lanteri_constraints.h"

namespace lanteri::cli {

using json = nlohmann::json;

constexpr int kUsage = 2, kInput = 3, kInternal = 4;  // exit codes

// A mistake on the command line (exit code 2); InputError is a bad file (exit code 3).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

json read_json(const std::string& path);

// Region labels: {"labels": [...]} (as `segment --labels-out` writes) or a bare list, one per
// (triangulated) face.
std::vector<int> read_labels(const std::string& path, int faces);
// The "region_names" of a labels file `lanteri segment --method template` wrote (one per region
// of its labels), or none (also when they do not number its "regions").
std::vector<std::string> read_region_names(const std::string& path);

// Landmarks in mesh coordinates, {"nose_tip": [x, y, z], ...} or {"nose_tip": {"position":
// [x, y, z], ...}, ...}, each snapped to the closest point of the surface V, F.
std::map<std::string, Landmark> read_landmarks(const std::string& path, const MatrixX3d& V,
                                               const MatrixX3i& F);

// `lanteri measure`: argv[1] is "measure". Returns the exit code; throws UsageError/InputError.
int run_measure(int argc, char** argv);

}  // namespace lanteri::cli
