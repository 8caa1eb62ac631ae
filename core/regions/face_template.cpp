#include "regions/face_template.h"

#include <nlohmann/json.hpp>

namespace lanteri {

extern const char* const kFaceTemplateJson;

namespace {

FaceTemplate parse_face_template() {
  const auto j = nlohmann::json::parse(kFaceTemplateJson);
  FaceTemplate t;
  const auto& v = j.at("vertices");
  const auto& f = j.at("faces");
  t.V.resize(Eigen::Index(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) t.V(Eigen::Index(i), k) = v[i][size_t(k)].get<double>();
  t.F.resize(Eigen::Index(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i)
    for (int k = 0; k < 3; ++k) t.F(Eigen::Index(i), k) = f[i][size_t(k)].get<int>();
  t.labels = j.at("labels").get<std::vector<int>>();
  t.planes = j.at("planes").get<std::vector<std::string>>();
  for (const auto& [name, l] : j.at("landmarks").items()) {
    Landmark lm;
    lm.name = name;
    lm.face = l.at("face").get<int>();
    for (int k = 0; k < 3; ++k) lm.barycentric[k] = l.at("barycentric")[size_t(k)].get<double>();
    t.landmarks[name] = lm;
  }
  const double chin = landmark_position(t.V, t.F, t.landmarks.at("chin_tip")).z();
  t.head_height = t.V.col(2).maxCoeff() - chin;
  return t;
}

}  // namespace

const FaceTemplate& face_template() {
  static const FaceTemplate t = parse_face_template();
  return t;
}

}  // namespace lanteri
