// What every segmentation method returns: one region label per face.
#pragma once

#include <string>
#include <vector>

#include "progress.h"

namespace lanteri {

struct Segmentation {
  std::vector<int> labels;                // #F region per face, -1 = outside
  std::vector<std::string> region_names;  // #K names of the regions (empty: unnamed)
};

}  // namespace lanteri
