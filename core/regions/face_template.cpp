#include "regions/face_template.h"

#include <algorithm>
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
  t.vertex_planes =
      j.at("vertex_planes").get<std::vector<std::array<int, FaceTemplate::kNearPlanes>>>();
  t.vertex_plane_distances = j.at("vertex_plane_distances")
                                 .get<std::vector<std::array<float, FaceTemplate::kNearPlanes>>>();
  t.vertex_face_margin = j.at("vertex_face_margin").get<std::vector<float>>();
  t.twin.resize(t.planes.size());
  for (size_t p = 0; p < t.planes.size(); ++p) {
    std::string other = t.planes[p];  // "x_l" <-> "x_r"; a midline plane is its own twin
    const size_t n = other.size();
    if (n > 2 && other[n - 2] == '_' && (other[n - 1] == 'l' || other[n - 1] == 'r'))
      other[n - 1] = other[n - 1] == 'l' ? 'r' : 'l';
    const auto it = std::find(t.planes.begin(), t.planes.end(), other);
    t.twin[p] = it == t.planes.end() ? int(p) : int(it - t.planes.begin());
  }
  t.head_height = j.at("head_height").get<double>();
  return t;
}

}  // namespace

int template_plane_at(const FaceTemplate& t, int face, const Vec3& barycentric) {
  constexpr int N = FaceTemplate::kNearPlanes;
  double margin = 0, x = 0;
  for (int k = 0; k < 3; ++k) {
    const int v = t.F(face, k);
    margin += barycentric[k] * t.vertex_face_margin[size_t(v)];
    x += barycentric[k] * t.V(v, 0);
  }
  if (!(margin > 0)) return -1;
  // Each corner's planes are candidates; a corner that does not list one is at least as far from
  // it as from its own farthest listed plane.
  auto slot = [&](int corner, int plane) {  // where the corner lists the plane, or N
    const auto& planes = t.vertex_planes[size_t(t.F(face, corner))];
    return int(std::find(planes.begin(), planes.end(), plane) - planes.begin());
  };
  int best = -1;
  double best_distance = 0;
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < N; ++i) {
      const int plane = t.vertex_planes[size_t(t.F(face, c))][size_t(i)];
      if ((c > 0 && slot(0, plane) < N) || (c > 1 && slot(1, plane) < N))
        continue;  // an earlier corner's candidate, already weighed
      double d = 0;
      for (int k = 0; k < 3; ++k) {
        const auto& distances = t.vertex_plane_distances[size_t(t.F(face, k))];
        d += barycentric[k] * distances[size_t(std::min(slot(k, plane), N - 1))];
      }
      if (best < 0 || d < best_distance) best = plane, best_distance = d;
    }
  return x < 0 ? t.twin[size_t(best)] : best;  // the left planes' twins on the right
}

const FaceTemplate& face_template() {
  static const FaceTemplate t = parse_face_template();
  return t;
}

}  // namespace lanteri
