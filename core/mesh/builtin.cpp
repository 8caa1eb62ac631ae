// The built-in bust: a signed-distance model of a head, made of anatomical primitives blended with
// smooth minima, sampled along rays through the vertices of a subdivided icosahedron.
//
// Proportions (cm) follow an average adult head: the eye corners, nose and mouth corners sit within
// about 5 mm of the 68 Multi-PIE landmarks of a neutral morphable head, and its midline profile
// and widths mostly within 5 mm too (up to 1.5 cm at the crown and the nape), before kScale below.
#include "mesh/builtin.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

namespace lanteri {
namespace {

// ---- Distance primitives -------------------------------------------------------------------

// Approximate signed distance to an axis-aligned ellipsoid of radii r centred at the origin.
double ellipsoid(const Vec3& q, const Vec3& r) {
  const double k0 = q.cwiseQuotient(r).norm();
  const double k1 = q.cwiseQuotient(r.cwiseProduct(r)).norm();
  return k1 > 1e-12 ? k0 * (k0 - 1.0) / k1 : -r.minCoeff();
}
double ellipsoid(const Vec3& p, const Vec3& c, const Vec3& r) { return ellipsoid(p - c, r); }

double sphere(const Vec3& p, const Vec3& c, double r) { return (p - c).norm() - r; }

// Distance to a capsule from a to b whose radius goes linearly from ra to rb.
double tapered_capsule(const Vec3& p, const Vec3& a, const Vec3& b, double ra, double rb) {
  const Vec3 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm() - (ra + t * (rb - ra));
}

// q turned by `angle` (radians) about the x axis: positive turns +y towards +z.
Vec3 pitch(const Vec3& q, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {q.x(), c * q.y() + s * q.z(), -s * q.y() + c * q.z()};
}
// q turned by `angle` about the z axis: positive turns +x towards +y.
Vec3 yaw(const Vec3& q, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * q.x() + s * q.y(), -s * q.x() + c * q.y(), q.z()};
}

// Polynomial smooth minimum: the union of two solids with a fillet of width about k.
double smooth_union(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}
// Solid a with solid b carved out, filleted over about k.
double smooth_subtract(double a, double b, double k) { return -smooth_union(-a, b, k); }

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// ---- The head, as distance fields of its parts ----------------------------------------------
// Coordinates: x towards the subject's left, y towards the back, z up; the face looks along -y.
// Paired parts are modelled on the left (x > 0) and mirrored by evaluating at |x|.

constexpr double kNeckCut = -11.0;  // the plane z = kNeckCut opens the bust at the neck
// The model is drawn at the size of an average adult head (22.7 cm from the crown to under the
// chin); the bust is that scaled to keep it, neck included, about 24 cm tall.
constexpr double kScale = 0.93;

// The union of the solid so far (distance d) with a part lying within `reach` of `centre`; the
// part is not evaluated where it is too far away to change d.
template <class Part>
double add(double d, const Vec3& p, const Vec3& centre, double reach, double k, Part part) {
  if ((p - centre).norm() - reach >= d + k) return d;
  return smooth_union(d, part(), k);
}
// The solid so far with a part carved out, skipped in the same way.
template <class Part>
double carve(double d, const Vec3& p, const Vec3& centre, double reach, double k, Part part) {
  if ((p - centre).norm() - reach >= k - d) return d;
  return smooth_subtract(d, part(), k);
}

// Braincase: a superellipsoid, squarer than an egg, fuller above its centre than below.
double cranium(const Vec3& p) {
  const Vec3 q = p - Vec3(0, -0.9, 4.0);
  const double a = std::abs(q.x()) / 7.85, b = std::abs(q.y()) / 9.6;
  const double c = std::abs(q.z()) / (q.z() > 0 ? 10.5 : 6.4);
  // The 2.5-norm of (a, b, c).
  const double f =
      std::pow(a * a * std::sqrt(a) + b * b * std::sqrt(b) + c * c * std::sqrt(c), 0.4);
  return f > 1e-9 ? q.norm() * (1.0 - 1.0 / f) : -7.0;
}

// The mandible: a rounded bar from the chin along the jaw line to the angle and up the ramus.
double jaw(const Vec3& p) {
  const Vec3 chin(0, -9.2, -7.0), side(3.0, -7.5, -6.8), angle(5.0, -2.4, -5.0),
      ramus(5.9, -1.8, 0.5);
  double d = tapered_capsule(p, chin, side, 0.85, 0.75);
  d = smooth_union(d, tapered_capsule(p, side, angle, 0.75, 0.8), 0.2);
  d = smooth_union(d, tapered_capsule(p, angle, ramus, 0.85, 1.0), 1.0);
  d = smooth_union(d, ellipsoid(p, {0, -9.9, -6.0}, {2.6, 1.35, 1.7}), 1.2);  // chin
  d = smooth_union(d, ellipsoid(p, {0, -4.5, -4.8}, {5.0, 5.5, 2.8}), 2.0);   // mouth floor
  return d;
}

// The neck: an elliptic cylinder leaning slightly forward, ending under the skull.
double neck(const Vec3& p) {
  const double axis_y = 0.8 + 0.2 * (kNeckCut - p.z());
  const Eigen::Vector2d q(p.x() / 5.1, (p.y() - axis_y) / 5.5);
  return std::max((q.norm() - 1.0) * 5.1, p.z() + 1.0);
}

// Brow ridge, cheekbones, cheeks and the muzzle over the teeth.
double face_masses(const Vec3& p, double d) {
  d = add(d, p, {3.0, -9.0, 5.1}, 3.2, 0.9, [&] {
    double brow = ellipsoid(p, {1.9, -9.45, 5.15}, {1.9, 1.2, 0.8});
    brow =
        smooth_union(brow, ellipsoid(yaw(p - Vec3(4.3, -8.45, 5.05), 0.55), {1.8, 1.1, 0.75}), 0.8);
    return smooth_union(brow, ellipsoid(p, {0, -9.75, 4.9}, {1.2, 1.0, 0.85}), 0.8);  // glabella
  });
  d = add(d, p, {5.0, -7.3, 2.0}, 2.0, 1.0, [&] {  // cheekbone
    return ellipsoid(yaw(p - Vec3(5.0, -7.3, 2.0), 0.5), {1.9, 1.7, 1.05});
  });
  d = add(d, p, {4.2, -5.5, -1.5}, 3.5, 2.0, [&] {
    return ellipsoid(p, {4.2, -5.5, -1.5}, {2.4, 3.5, 2.8});
  });  // cheek
  d = add(d, p, {0, -7.0, -2.6}, 4.95, 1.2, [&] {
    return ellipsoid(p, {0, -7.0, -2.6}, {4.2, 4.95, 3.2});
  });  // muzzle
  d = add(d, p, {2.7, -7.6, -0.1}, 2.75, 1.0, [&] {
    return ellipsoid(p, {2.7, -7.6, -0.1}, {2.1, 2.75, 2.1});
  });  // maxilla, beside the nose
  return d;
}

// The eye socket carved under the brow, and the eyeball with its lids set in it.
double eye(const Vec3& p, double d) {
  const Vec3 socket(3.2, -10.3, 3.25);
  d = carve(d, p, socket, 2.0, 0.7, [&] { return ellipsoid(p, socket, {2.2, 1.45, 1.2}); });
  const Vec3 centre(3.2, -8.0, 3.4);
  const double ball_radius = 1.25;
  return add(d, p, centre, 1.12 * ball_radius + 0.25, 0.3, [&] {
    // The ball, a little wider than tall where the lids wrap it. Lids: a shell over it outside
    // an almond-shaped opening (angles about the centre).
    const Vec3 q = (p - centre).cwiseQuotient(Vec3(1.12, 1.0, 1.0));
    const double r = std::max(q.norm(), 1e-9);
    const double across = std::atan2(q.x(), -q.y()) / 1.1;  // -1 inner .. 1 outer corner
    const double up = std::asin(std::clamp(q.z() / r, -1.0, 1.0));
    const double half_open = 0.45 * std::max(0.0, 1.0 - across * across);
    const double centre_line = 0.03 + 0.05 * across;  // the outer corner sits higher
    const double open = smoothstep(-0.1, 0.25, half_open - std::abs(up - centre_line));
    return r - (ball_radius + 0.2 * (1.0 - open));
  });
}

// Nose: the bridge, the tip, the wings with their nostrils.
double nose(const Vec3& p, double d) {
  const Vec3 centre(0, -11.2, 1.3);
  d = add(d, p, centre, 3.6, 1.5, [&] {  // bridge
    return tapered_capsule(p, {0, -10.0, 3.9}, {0, -12.05, 0.75}, 0.6, 0.85);
  });
  return add(d, p, centre, 3.6, 0.8, [&] {
    double n = sphere(p, {0, -12.15, 0.35}, 0.9);  // tip
    n = smooth_union(n, ellipsoid(pitch(p - Vec3(0, -10.9, -0.2), 0.5), {1.3, 1.1, 0.75}),
                     0.6);                                                         // base
    n = smooth_union(n, ellipsoid(p, {1.2, -10.65, -0.3}, {0.6, 1.0, 0.6}), 0.7);  // wing
    n = smooth_subtract(n, ellipsoid(p, {0.55, -11.5, -0.95}, {0.26, 0.42, 0.14}), 0.2);
    return n;
  });
}

// Lips, the line between them, the groove under the lower lip, the philtrum.
double mouth(const Vec3& p, double d) {
  const Vec3 centre(0, -10.8, -3.4);
  if ((p - centre).norm() > 4.5 - d) return d;
  // The lips follow the curve of the teeth: bend them back with distance from the midline.
  const Vec3 b(p.x(), p.y() - 0.17 * p.x() * p.x(), p.z());
  const double upper = ellipsoid(b, {0, -11.3, -2.85}, {2.3, 0.85, 0.5});
  const double lower = ellipsoid(b, {0, -11.1, -3.85}, {2.05, 0.8, 0.55});
  d = smooth_union(d, smooth_union(upper, lower, 0.2), 0.3);
  // The line between the lips: a slot with a rounded floor, shallower towards the corners.
  const double slot_y = std::clamp(b.y(), -12.75, -11.6 - 0.5 * b.x() * b.x() / 4.4);
  const double slot_r = 0.15 * (1 - b.x() * b.x() / 4.4);  // closes 2.1 cm out
  const double slot = std::hypot(b.y() - slot_y, b.z() + 3.33) - slot_r;
  d = smooth_subtract(d, slot, 0.18);
  d = smooth_subtract(d, ellipsoid(p, {0, -11.8, -5.0}, {1.6, 0.5, 0.35}), 0.5);  // under lip
  d = smooth_subtract(d, ellipsoid(p, {0, -12.1, -1.9}, {0.3, 0.3, 0.55}), 0.3);  // philtrum
  return d;
}

// The outer ear: a shell turned to face a little forward, with a rim (helix), a bowl (concha), a
// lobe and the tragus before the bowl.
double ear(const Vec3& p, double d) {
  const Vec3 centre(7.9, 0.5, 0.9);
  return add(d, p, centre, 3.6, 0.9, [&] {
    const Vec3 q = pitch(yaw(p - centre, -0.35), -0.25);  // faces forward, the top leans back
    double e = ellipsoid(q, {0.7, 1.75, 3.05});
    const Eigen::Vector2d rim(q.y() / 1.45, q.z() / 2.75);
    const double along_rim = (rim.norm() - 1.0) * 1.45;
    e = smooth_union(e, std::hypot(along_rim, q.x() - 0.5) - 0.3, 0.25);                 // helix
    e = smooth_subtract(e, ellipsoid(q, {0.95, -0.25, -0.45}, {0.65, 0.85, 1.1}), 0.3);  // concha
    e = smooth_subtract(e, ellipsoid(q, {0.95, 0.35, 1.35}, {0.4, 0.65, 0.9}), 0.25);    // fossa
    e = smooth_union(e, ellipsoid(q, {-0.1, -0.2, -2.4}, {0.6, 0.85, 0.75}), 0.5);       // lobe
    e = smooth_union(e, ellipsoid(q, {-0.8, -0.1, -2.0}, {0.9, 0.9, 0.9}), 0.5);         // attached
    e = smooth_union(e, ellipsoid(q, {0.3, -1.35, -0.4}, {0.35, 0.35, 0.45}), 0.3);      // tragus
    return e;
  });
}

// Signed distance to the whole bust (negative inside), cut flat at the neck.
double head_distance(const Vec3& point) {
  const Vec3 p(std::abs(point.x()), point.y(), point.z());
  double d = smooth_union(cranium(p), jaw(p), 2.0);
  d = smooth_union(d, neck(p), 2.5);
  d = face_masses(p, d);
  d = eye(p, d);
  d = nose(p, d);
  d = mouth(p, d);
  d = ear(p, d);
  return std::max(d, kNeckCut - p.z());
}

// ---- Sampling the distance field -----------------------------------------------------------

// A subdivided icosahedron that remembers how it was made: each vertex after the first twelve is
// the midpoint of two earlier ones, and each vertex has a mirror image across x = 0.
struct Icosphere {
  std::vector<Vec3> P;                     // unit directions
  std::vector<std::array<int, 3>> T;       // outward-oriented triangles
  std::vector<std::array<int, 2>> parent;  // the two vertices a midpoint halves, -1 for the first
  std::vector<int> mirror;                 // the vertex at (-x, y, z)
  std::vector<int> level_end;              // vertices [level_end[l-1], level_end[l]) are level l
};

Icosphere icosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  Icosphere s;
  s.P = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : s.P) p.normalize();
  s.T = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
         {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
         {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  s.parent.assign(12, {-1, -1});
  s.mirror = {1, 0, 3, 2, 4, 5, 6, 7, 10, 11, 8, 9};
  s.level_end = {12};
  const size_t final_vertices = 10 * (size_t(1) << (2 * subdivisions)) + 2;
  s.P.reserve(final_vertices);
  s.parent.reserve(final_vertices);
  s.mirror.reserve(final_vertices);
  for (int level = 0; level < subdivisions; ++level) {
    std::unordered_map<uint64_t, int> mid;
    mid.reserve(s.T.size() * 2);
    auto key = [](int a, int b) {
      return (uint64_t(std::min(a, b)) << 32) | uint64_t(std::max(a, b));
    };
    auto midpoint = [&](int a, int b) {
      const auto [it, added] = mid.emplace(key(a, b), int(s.P.size()));
      if (added) {
        s.P.push_back((s.P[size_t(a)] + s.P[size_t(b)]).normalized());
        s.parent.push_back({a, b});
      }
      return it->second;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(s.T.size() * 4);
    for (const auto& f : s.T) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    s.T.swap(next);
    for (size_t i = s.mirror.size(); i < s.P.size(); ++i) {
      const auto [a, b] = s.parent[i];
      s.mirror.push_back(mid.at(key(s.mirror[size_t(a)], s.mirror[size_t(b)])));
    }
    s.level_end.push_back(int(s.P.size()));
  }
  return s;
}

// Directions crowded towards the face (-y), where the detail is: u pulled towards -y.
Vec3 face_weighted(const Vec3& u) { return (u + Vec3(0, -0.3, 0.15)).normalized(); }

// Where the ray for direction u starts: a point on a vertical segment inside the head, lower for
// rays that point down, so the neck is sampled across rather than along. Rays from such a segment
// never cross, so the sampled surface cannot fold.
Vec3 ray_origin(const Vec3& u) { return {0, -0.5, -2.5 + (u.z() > 0 ? 3.0 : 6.9) * u.z()}; }

constexpr double kHitTolerance = 1e-4;  // cm

// Illinois regula falsi on a bracket t_in (inside, f_in <= 0) .. t_out (outside, f_out > 0).
double solve_bracket(const Vec3& o, const Vec3& u, double t_in, double f_in, double t_out,
                     double f_out) {
  int side = 0;
  for (int i = 0; i < 60 && t_out - t_in > kHitTolerance; ++i) {
    const double t = t_in + (t_out - t_in) * f_in / (f_in - f_out);
    const double f = head_distance(o + t * u);
    if (std::abs(f) < 1e-7) return t;
    if (f > 0) {
      t_out = t, f_out = f;
      if (side == 1) f_in *= 0.5;
      side = 1;
    } else {
      t_in = t, f_in = f;
      if (side == -1) f_out *= 0.5;
      side = -1;
    }
  }
  return t_in + (t_out - t_in) * f_in / (f_in - f_out);
}

// The outermost crossing of the ray o + t u with the surface, marching in from far outside.
double outermost_hit(const Vec3& o, const Vec3& u) {
  double t_out = 20.0, f_out = head_distance(o + t_out * u);
  while (f_out <= 0) t_out += 10.0, f_out = head_distance(o + t_out * u);
  double t = t_out, f = f_out;
  while (f > 0 && t > 0) {
    t = std::max(0.0, t - std::max(f, 1e-3));
    f = head_distance(o + t * u);
    if (f > 0) t_out = t, f_out = f;
  }
  return solve_bracket(o, u, t, f, t_out, f_out);
}

// Round the ears, where the surface overhangs the rays.
bool near_ear(const Vec3& p) { return std::abs(p.x()) > 5.5 && p.z() > -5.0 && p.z() < 5.5; }

// Beside the nose, where rays graze its sides.
bool near_nose(const Vec3& p) {
  return std::abs(p.x()) < 2.5 && p.y() < -9.0 && p.z() > -1.6 && p.z() < 4.5;
}

// Whether the solid has no part further out along the ray than t. Only round the ears and the
// nose can a ray cross the surface more than once, so only there is a close look needed.
bool nothing_beyond(const Vec3& o, const Vec3& u, double t) {
  const int probes = near_ear(o + t * u) || near_nose(o + t * u) ? 8 : 1;
  for (int k = 1; k <= probes; ++k)
    if (head_distance(o + (t + 2.4 * k / probes) * u) <= 0) return false;
  return true;
}

// The crossing near `guess` (secant steps, bracketed), or the outermost one if that fails or
// finds a crossing with the solid still beyond it.
double hit_near(const Vec3& o, const Vec3& u, double guess) {
  double t0 = guess, f0 = head_distance(o + t0 * u);
  double t1 = t0 - f0, f1 = head_distance(o + t1 * u);
  for (int i = 0; i < 8; ++i) {
    if ((f0 > 0) != (f1 > 0)) {
      const double t =
          f0 > 0 ? solve_bracket(o, u, t1, f1, t0, f0) : solve_bracket(o, u, t0, f0, t1, f1);
      return nothing_beyond(o, u, t) ? t : outermost_hit(o, u);
    }
    const double step = f1 == f0 ? -f1 : -f1 * (t1 - t0) / (f1 - f0);
    t0 = t1, f0 = f1;
    t1 = t1 + std::clamp(step, -1.0, 1.0);
    f1 = head_distance(o + t1 * u);
  }
  return outermost_hit(o, u);
}

// The surface point on each direction's ray: the first levels marched from outside, each later
// midpoint started from its parents' distances; the left half mirrored onto the right.
std::vector<Vec3> sample_surface(const Icosphere& s) {
  std::vector<double> t(s.P.size(), 0.0);
  std::vector<Vec3> H(s.P.size());
  auto solve = [&](size_t i, bool march) {
    const Vec3 u = face_weighted(s.P[i]);
    const Vec3 o = ray_origin(u);
    const auto [a, b] = s.parent[i];
    t[i] = march ? outermost_hit(o, u) : hit_near(o, u, 0.5 * (t[size_t(a)] + t[size_t(b)]));
    H[i] = o + t[i] * u;
  };
  int begin = 0;
  for (size_t level = 0; level < s.level_end.size(); ++level) {
    const int end = s.level_end[level];
    const bool march = level < 3;
    for (int i = begin; i < end; ++i)
      if (s.P[size_t(i)].x() >= 0) solve(size_t(i), march);
    for (int i = begin; i < end; ++i)
      if (s.P[size_t(i)].x() < 0) {
        const size_t m = size_t(s.mirror[size_t(i)]);
        t[size_t(i)] = t[m];
        H[size_t(i)] = Vec3(-H[m].x(), H[m].y(), H[m].z());
      }
    begin = end;
  }
  return H;
}

// ---- Evening out the sampling ---------------------------------------------------------------
// A ray that grazes the surface (the sides of the nose, under the brow) leaves long thin
// triangles. Those vertices slide towards their neighbours' centroid along the surface and are
// pulled back onto it, a few times over.

Vec3 surface_gradient(const Vec3& p) {
  const double h = 1e-3;
  const Vec3 dx(h, 0, 0), dy(0, h, 0), dz(0, 0, h);
  return Vec3(head_distance(p + dx) - head_distance(p - dx),
              head_distance(p + dy) - head_distance(p - dy),
              head_distance(p + dz) - head_distance(p - dz)) /
         (2 * h);
}

// Vertex one-rings of a closed triangle mesh as CSR arrays: for vertex v, each face around it as
// the pair of its other two vertices in order (so v, next[k], after[k] is the face).
struct Rings {
  std::vector<int> offsets, next, after;
};
Rings vertex_rings(const std::vector<std::array<int, 3>>& T, size_t n) {
  std::vector<std::vector<std::array<int, 2>>> ring(n);
  for (const auto& t : T)
    for (size_t k = 0; k < 3; ++k) ring[size_t(t[k])].push_back({t[(k + 1) % 3], t[(k + 2) % 3]});
  Rings r;
  r.offsets.push_back(0);
  for (const auto& faces : ring) {
    for (const auto& [b, c] : faces) r.next.push_back(b), r.after.push_back(c);
    r.offsets.push_back(int(r.next.size()));
  }
  return r;
}

// Whether moving vertex i to p keeps every face around it facing along `normal` and turning by
// less than 60 degrees.
bool keeps_faces_turned(const Rings& rings, const std::vector<Vec3>& H, size_t i, const Vec3& p,
                        const Vec3& normal) {
  for (int k = rings.offsets[i]; k < rings.offsets[i + 1]; ++k) {
    const Vec3 b = H[size_t(rings.next[size_t(k)])], c = H[size_t(rings.after[size_t(k)])];
    const Vec3 moved = (b - p).cross(c - p).normalized();
    if (moved.dot(normal) < 0.2 || moved.dot((b - H[i]).cross(c - H[i]).normalized()) < 0.5)
      return false;
  }
  return true;
}

std::vector<Vec3> vertex_normals(const std::vector<Vec3>& H,
                                 const std::vector<std::array<int, 3>>& T) {
  std::vector<Vec3> n(H.size(), Vec3::Zero());
  for (const auto& t : T) {
    const Vec3 a = H[size_t(t[0])], b = H[size_t(t[1])], c = H[size_t(t[2])];
    const Vec3 area_normal = (b - a).cross(c - a);
    for (int k : t) n[size_t(k)] += area_normal;
  }
  for (auto& v : n) v.normalize();
  return n;
}

// The vertices (left half and midline) whose ray meets the surface at a glancing angle, and
// their neighbours two rings out; none near the neck's cut or round the ears, whose backs are
// left as the rays found them.
std::vector<int> grazing_vertices(const Icosphere& s, const std::vector<Vec3>& H,
                                  const Rings& rings) {
  const std::vector<Vec3> n = vertex_normals(H, s.T);
  std::vector<char> flag(H.size(), 0);
  for (size_t i = 0; i < H.size(); ++i) flag[i] = std::abs(n[i].dot(face_weighted(s.P[i]))) < 0.4;
  for (int ring = 0; ring < 2; ++ring) {
    std::vector<char> grown = flag;
    for (size_t i = 0; i < H.size(); ++i)
      if (flag[i])
        for (int k = rings.offsets[i]; k < rings.offsets[i + 1]; ++k)
          grown[size_t(rings.next[size_t(k)])] = 1;
    flag.swap(grown);
  }
  std::vector<int> out;
  for (size_t i = 0; i < H.size(); ++i)
    if (flag[i] && s.P[i].x() >= 0 && H[i].z() > kNeckCut + 1.0 && !near_ear(H[i]))
      out.push_back(int(i));
  return out;
}

void even_out_grazing(const Icosphere& s, std::vector<Vec3>& H) {
  const Rings rings = vertex_rings(s.T, H.size());
  const std::vector<int> moving = grazing_vertices(s, H, rings);
  std::vector<Vec3> next(moving.size());
  for (int iteration = 0; iteration < 6; ++iteration) {
    for (size_t m = 0; m < moving.size(); ++m) {
      const size_t i = size_t(moving[m]);
      Vec3 centroid = Vec3::Zero();
      double edge = 0;
      const int begin = rings.offsets[i], end = rings.offsets[i + 1];
      for (int k = begin; k < end; ++k) {
        const Vec3& q = H[size_t(rings.next[size_t(k)])];
        centroid += q;
        edge = std::max(edge, (q - H[i]).norm());
      }
      centroid /= double(end - begin);
      const Vec3 g = surface_gradient(H[i]);
      const Vec3 normal = g.normalized();
      Vec3 p = H[i] + 0.5 * (centroid - H[i] - (centroid - H[i]).dot(normal) * normal);
      if (s.P[i].x() == 0) p.x() = 0;  // the midline stays on it
      for (int step = 0; step < 2; ++step) p -= head_distance(p) * g / g.squaredNorm();
      const bool settled = std::abs(head_distance(p)) < 1e-3 && (p - H[i]).norm() < 0.5 * edge &&
                           keeps_faces_turned(rings, H, i, p, normal);
      next[m] = settled ? p : H[i];
    }
    for (size_t m = 0; m < moving.size(); ++m) {
      const size_t i = size_t(moving[m]), j = size_t(s.mirror[i]);
      H[i] = next[m];
      H[j] = Vec3(-H[i].x(), H[i].y(), H[i].z());
    }
  }
}

// ---- Opening the neck ----------------------------------------------------------------------

// On the cut plane, or so near its edge that the ray found the corner.
bool on_cut(const Vec3& p) { return p.z() < kNeckCut + 1e-3; }

// Where the wall of the neck meets the cut: out from the axis along the horizontal through p.
Vec3 neck_rim(const Vec3& p) {
  const Vec3 axis(0, -0.5, kNeckCut);  // under the rays' segment
  Vec3 dir = p - axis;
  dir.z() = 0;
  dir.normalize();
  double lo = 0, hi = 12;
  for (int it = 0; it < 32; ++it) {
    const double mid = 0.5 * (lo + hi);
    (head_distance(axis + mid * dir + Vec3(0, 0, 1e-4)) < 0 ? lo : hi) = mid;
  }
  return axis + lo * dir;
}

// Drops the triangles lying on the flat cut, moves the vertices of the opening out onto the
// neck's rim, and renumbers the rest.
BuiltinHead open_neck(const std::vector<Vec3>& H, const std::vector<std::array<int, 3>>& T) {
  std::vector<int> kept;
  std::vector<char> opening(H.size(), 0);  // vertex of a dropped triangle
  for (size_t f = 0; f < T.size(); ++f) {
    const auto& t = T[f];
    if (on_cut(H[size_t(t[0])]) && on_cut(H[size_t(t[1])]) && on_cut(H[size_t(t[2])]))
      for (int k : t) opening[size_t(k)] = 1;
    else
      kept.push_back(int(f));
  }
  std::vector<int> remap(H.size(), -1);
  int n = 0;
  for (int f : kept)
    for (int k : T[size_t(f)])
      if (remap[size_t(k)] < 0) remap[size_t(k)] = n++;
  BuiltinHead out;
  out.V.resize(n, 3);
  for (size_t i = 0; i < H.size(); ++i)
    if (remap[i] >= 0) out.V.row(remap[i]) = opening[i] ? neck_rim(H[i]) : H[i];
  out.F.resize(Eigen::Index(kept.size()), 3);
  for (size_t f = 0; f < kept.size(); ++f)
    for (int k = 0; k < 3; ++k)
      out.F(Eigen::Index(f), k) = remap[size_t(T[size_t(kept[f])][size_t(k)])];
  return out;
}

// ---- Landmarks -----------------------------------------------------------------------------

int nearest_vertex(const MatrixX3d& V, const Vec3& target) {
  Eigen::Index best = 0;
  (V.rowwise() - target.transpose()).rowwise().squaredNorm().minCoeff(&best);
  return int(best);
}

// Among the face's midline vertices (x = 0, y < -6) in the height band z0..z1: the foremost, or
// with `level_with` set, the one nearest that height.
int midline_vertex(const MatrixX3d& V, double z0, double z1, double level_with = NAN) {
  int best = -1;
  auto score = [&](int v) {
    return std::isnan(level_with) ? V(v, 1) : std::abs(V(v, 2) - level_with);
  };
  for (int v = 0; v < int(V.rows()); ++v) {
    if (V(v, 0) != 0.0 || V(v, 2) < z0 || V(v, 2) > z1 || V(v, 1) > -6.0) continue;
    if (best < 0 || score(v) < score(best)) best = v;
  }
  return best >= 0 ? best : nearest_vertex(V, {0, -11, 0.5 * (z0 + z1)});
}

// The fifteen landmarks: paired ones at the vertex nearest their place on the left, mirrored;
// the midline ones by their anatomical definition.
void place_landmarks(BuiltinHead& h) {
  const std::map<std::string, Vec3> left = {
      {"inner_eye_corner", {1.95, -9.3, 3.3}}, {"outer_eye_corner", {4.5, -8.7, 3.45}},
      {"brow_mid", {3.2, -10.0, 5.4}},         {"nose_wing", {1.85, -11.0, -0.35}},
      {"mouth_corner", {2.4, -10.7, -3.35}},   {"ear_base", {8.2, -0.8, -0.4}}};
  for (const auto& [name, target] : left) {
    const int l = nearest_vertex(h.V, target);
    h.landmarks[name + "_l"] = l;
    h.landmarks[name + "_r"] = nearest_vertex(h.V, Vec3(-h.V(l, 0), h.V(l, 1), h.V(l, 2)));
  }
  h.landmarks["nose_bridge"] = midline_vertex(h.V, 3.0, 4.6, 3.8);  // nasion, above the eyes
  h.landmarks["nose_tip"] = midline_vertex(h.V, -2.0, 3.0);         // pronasale: foremost
  h.landmarks["chin_tip"] = midline_vertex(h.V, -8.0, -5.8);        // pogonion: foremost
}

}  // namespace

BuiltinHead builtin_head(int subdivisions) {
  if (subdivisions < kBuiltinHeadMinSubdivisions || subdivisions > kBuiltinHeadMaxSubdivisions)
    throw InputError("the built-in head takes subdivisions from " +
                     std::to_string(kBuiltinHeadMinSubdivisions) + " to " +
                     std::to_string(kBuiltinHeadMaxSubdivisions) + " (got " +
                     std::to_string(subdivisions) + ")");
  const Icosphere sphere = icosphere(subdivisions);
  std::vector<Vec3> surface = sample_surface(sphere);
  even_out_grazing(sphere, surface);
  BuiltinHead h = open_neck(surface, sphere.T);
  place_landmarks(h);
  h.V *= kScale;
  return h;
}

}  // namespace lanteri
