#include "mesh/builtin.h"

#include <cmath>
#include <map>
#include <vector>

namespace lanteri {
namespace {

double bump(const Vec3& p, const Vec3& centre, const Vec3& radii) {
  const Vec3 d = (p - centre).cwiseQuotient(radii);
  return std::exp(-d.squaredNorm());
}

}  // namespace

BuiltinHead builtin_head(int subdivisions) {
  // Icosphere.
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> P = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : P) p.normalize();
  std::vector<std::array<int, 3>> T = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      P.push_back((P[size_t(a)] + P[size_t(b)]).normalized());
      return mid[key] = int(P.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(T.size() * 4);
    for (const auto& f : T) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    T.swap(next);
  }
  // Shape the sphere into a head (x: subject's left, y: back, z: up; the face looks along -y).
  std::vector<Vec3> H(P.size());
  for (size_t i = 0; i < P.size(); ++i) {
    const Vec3 u = P[i];
    Vec3 p(7.4 * u.x(), 9.6 * u.y(), 11.5 * u.z());
    // Narrower jaw, fuller cranium.
    const double jaw = 1.0 - 0.22 * std::max(0.0, -u.z()) * std::max(0.0, -u.y());
    p.x() *= jaw;
    const double front = std::max(0.0, -u.y());
    // Flatten the face plane a little.
    p.y() += 2.2 * front * front;
    auto push_out = [&](double amount, const Vec3& c, const Vec3& r) {
      p.y() -= amount * bump(p, c, r);
    };
    push_out(2.6, {0, -8, 0.2}, {0.9, 3, 2.0});      // nose
    push_out(0.9, {0, -8, -1.6}, {1.5, 3, 0.6});     // nose tip / wings
    push_out(-1.6, {2.8, -7, 2.8}, {1.6, 3, 1.0});   // left eye socket
    push_out(-1.6, {-2.8, -7, 2.8}, {1.6, 3, 1.0});  // right eye socket
    push_out(0.8, {2.6, -7, 4.3}, {2.0, 3, 0.6});    // left brow
    push_out(0.8, {-2.6, -7, 4.3}, {2.0, 3, 0.6});   // right brow
    push_out(0.7, {4.2, -6, 0.3}, {1.5, 3, 1.2});    // left cheekbone
    push_out(0.7, {-4.2, -6, 0.3}, {1.5, 3, 1.2});   // right cheekbone
    push_out(0.6, {0, -7, -3.8}, {2.1, 3, 0.5});     // lips
    push_out(-0.4, {0, -7, -5.2}, {1.8, 3, 0.4});    // under the lip
    push_out(0.9, {0, -6.5, -7.2}, {2.0, 3, 1.2});   // chin
    const double ear =
        bump(p, {7.2, 0.5, 1.0}, {1.0, 1.4, 2.2}) + bump(p, {-7.2, 0.5, 1.0}, {1.0, 1.4, 2.2});
    p.x() += (p.x() > 0 ? 1.0 : -1.0) * 1.2 * ear;
    H[i] = p;
  }
  // Open the neck: drop faces whose centroid lies below the jaw at the back and bottom.
  std::vector<int> keep_face;
  for (size_t f = 0; f < T.size(); ++f) {
    const Vec3 c = (P[size_t(T[f][0])] + P[size_t(T[f][1])] + P[size_t(T[f][2])]) / 3.0;
    if (c.z() > -0.82) keep_face.push_back(int(f));
  }
  std::vector<int> remap(P.size(), -1);
  BuiltinHead out;
  int n = 0;
  for (int f : keep_face)
    for (int k : T[size_t(f)])
      if (remap[size_t(k)] < 0) remap[size_t(k)] = n++;
  out.V.resize(n, 3);
  for (size_t i = 0; i < P.size(); ++i)
    if (remap[i] >= 0) out.V.row(remap[i]) = H[i];
  out.F.resize(Eigen::Index(keep_face.size()), 3);
  for (size_t f = 0; f < keep_face.size(); ++f)
    for (int k = 0; k < 3; ++k)
      out.F(Eigen::Index(f), k) = remap[size_t(T[size_t(keep_face[f])][size_t(k)])];
  // Landmarks: the vertex nearest each feature point.
  const std::map<std::string, Vec3> targets = {{"inner_eye_corner_l", {1.4, -9, 2.8}},
                                               {"inner_eye_corner_r", {-1.4, -9, 2.8}},
                                               {"outer_eye_corner_l", {4.2, -9, 2.8}},
                                               {"outer_eye_corner_r", {-4.2, -9, 2.8}},
                                               {"brow_mid_l", {2.6, -9, 4.4}},
                                               {"brow_mid_r", {-2.6, -9, 4.4}},
                                               {"nose_bridge", {0, -9, 2.6}},
                                               {"nose_tip", {0, -12, -0.8}},
                                               {"nose_wing_l", {1.3, -10, -1.6}},
                                               {"nose_wing_r", {-1.3, -10, -1.6}},
                                               {"mouth_corner_l", {2.0, -9, -3.9}},
                                               {"mouth_corner_r", {-2.0, -9, -3.9}},
                                               {"chin_tip", {0, -9, -7.4}},
                                               {"ear_base_l", {8, 0.5, -0.5}},
                                               {"ear_base_r", {-8, 0.5, -0.5}}};
  for (const auto& [name, target] : targets) {
    int best = 0;
    double best_d = 1e300;
    // Nearest vertex in x and z among those facing the target's side (front or ear).
    for (int v = 0; v < n; ++v) {
      const Vec3 p = out.V.row(v);
      const double d = target.y() < -5
                           ? std::pow(p.x() - target.x(), 2) + std::pow(p.z() - target.z(), 2) +
                                 (p.y() > -3 ? 1e6 : 0)
                           : (p - target).squaredNorm();
      if (d < best_d) best_d = d, best = v;
    }
    out.landmarks[name] = best;
  }
  return out;
}

}  // namespace lanteri
