#include "stylization/lanteri_constraints.h"

namespace lanteri {

std::string LanteriMeasure::label() const {
  switch (kind) {
    case LanteriKind::Absolute:
      return a + " (position)";
    case LanteriKind::RelativePosition:
      return a + " -> " + b + " (offset)";
    default:
      return a + " - " + b + " (distance)";
  }
}

std::vector<LanteriMeasure> lanteri_measures(const std::map<std::string, Landmark>& landmarks) {
  // Appendix A, Table 2: seven passages, nine measurements. Measurements to the ears or sternum
  // become absolute positions, since only the face moves.
  static const std::vector<LanteriMeasure> all = {
      {LanteriKind::RelativeDistance, "mouth_corner_l", "mouth_corner_r"},
      {LanteriKind::RelativeDistance, "nose_bridge", "nose_tip"},
      {LanteriKind::Absolute, "chin_tip", ""},
      {LanteriKind::Absolute, "nose_tip", ""},
      {LanteriKind::RelativeDistance, "chin_tip", "brow_mid_l"},
      {LanteriKind::RelativeDistance, "chin_tip", "brow_mid_r"},
      {LanteriKind::RelativeDistance, "mouth_corner_l", "nose_wing_l"},
      {LanteriKind::RelativeDistance, "mouth_corner_r", "nose_wing_r"},
      {LanteriKind::RelativeDistance, "inner_eye_corner_l", "inner_eye_corner_r"},
  };
  std::vector<LanteriMeasure> present;
  for (const auto& m : all)
    if (landmarks.count(m.a) && (m.b.empty() || landmarks.count(m.b))) present.push_back(m);
  return present;
}

}  // namespace lanteri
