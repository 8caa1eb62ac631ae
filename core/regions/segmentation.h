// What every segmentation method returns: one region label per face.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace lanteri {

struct Segmentation {
  std::vector<int> labels;                // #F region per face, -1 = outside
  std::vector<std::string> region_names;  // #K names of the regions (empty: unnamed)
};

// Reports how far a long computation is (0..1) and what it is doing; returning false cancels
// it, and the computation then throws Cancelled.
using Progress = std::function<bool(double fraction, const std::string& stage)>;

class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace lanteri
