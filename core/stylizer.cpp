#include "stylizer.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace lanteri {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Skinning weights at a landmark: its vertex's, or its face's vertices' blended barycentrically.
LandmarkBlend blend_at(const Landmark& l, const Eigen::Ref<const MatrixX3d>& V, const MatrixX3i& F,
                       const BlendWeights& w, const AnchorCorrection& correction, int K) {
  LandmarkBlend b;
  b.point = landmark_position(V, F, l);
  std::map<int, double> acc;
  auto add = [&](int v, double f) {
    for (int s = 0; s < BlendWeights::kSlots; ++s) {
      const size_t at = size_t(v) * BlendWeights::kSlots + size_t(s);
      if (w.weight[at] > 0 && w.region[at] < K) acc[w.region[at]] += f * w.weight_of(at);
    }
  };
  if (l.vertex >= 0)
    b.support = {{l.vertex, 1.0}};
  else
    for (int k = 0; k < 3; ++k) b.support.push_back({F(l.face, k), l.barycentric[k]});
  for (const auto& [v, f] : b.support) add(v, f);
  for (const auto& [region, x] : acc) {
    const int r = region;  // a lambda may not capture a structured binding (C++17)
    b.regions.push_back(r);
    b.weights.push_back(x);
    // The anchor correction's weights at the landmark, as the transfer will apply them.
    std::vector<double> kappa;
    auto add_kappa = [&](int v, double f) {
      const std::vector<double> k = correction.weights(v, r);
      if (kappa.empty()) kappa.assign(k.size(), 0.0);
      for (size_t a = 0; a < k.size() && a < kappa.size(); ++a) kappa[a] += f * k[a];
    };
    for (const auto& [v, f] : b.support) add_kappa(v, f);
    b.kappa.push_back(std::move(kappa));
  }
  return b;
}

// A measurement between two landmarks at one point has no length to keep (and its relative
// change would be 0/0).
void check_landmarks_apart(const std::vector<LanteriMeasure>& measures,
                           const std::map<std::string, Landmark>& landmarks,
                           const Eigen::Ref<const MatrixX3d>& V, const MatrixX3i& F) {
  const double tiny = 1e-9 * bounding_box_diagonal(V);
  for (const auto& m : measures)
    if (!m.b.empty() &&
        (landmark_position(V, F, landmarks.at(m.a)) - landmark_position(V, F, landmarks.at(m.b)))
                .norm() <= tiny)
      throw InputError("landmarks " + m.a + " and " + m.b +
                       " sit at the same point: place each landmark where it belongs, or leave "
                       "one out");
}

// Calls fn(r) for each region r < K with a blend weight at vertex v.
template <typename Fn>
void for_each_blend_region(const BlendWeights& w, int v, int K, Fn&& fn) {
  const size_t at = size_t(v) * BlendWeights::kSlots;
  for (int s = 0; s < BlendWeights::kSlots; ++s) {
    const int r = w.region[at + size_t(s)];
    if (w.weight[at + size_t(s)] > 0 && r < K) fn(r);
  }
}

// The faces unfold() watches: their corners are all at least 1 degree. Needles (a scan's noisy
// centroid splits) flip under any smooth deformation that shears them, whatever the correction
// does. Triangles that face against the surface (over 90 degrees from the mean normal at their
// corners: a scan's noise) are watched too, since 2026-12-25: a flip turns them the surface's
// way, but it is a flip all the same, and bench/bench_look.py's table showed 3 of them on the
// 375k head at lambda_d 2.9, 1 on its own VSA cut at 2.3 and 3 on the face template's planes at
// 2.9 (none now). They cost the 375k head's updates 5-12 % (about 7 % more faces to check and
// relieve; two Stylizers on one head, their updates interleaved), nothing measurable at 30k but
// planarization (1.13x).
std::vector<std::array<int, 3>> watched_faces(const Eigen::Ref<const MatrixX3d>& V,
                                              const MatrixX3i& F) {
  const double min_cos = std::cos(179.0 * M_PI / 180.0), max_cos = std::cos(1.0 * M_PI / 180.0);
  std::vector<std::array<int, 3>> out;
  out.reserve(size_t(F.rows()));
  for (int f = 0; f < int(F.rows()); ++f) {
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      const Vec3 a = V.row(F(f, (k + 1) % 3)) - V.row(F(f, k));
      const Vec3 b = V.row(F(f, (k + 2) % 3)) - V.row(F(f, k));
      const double n = a.norm() * b.norm();
      const double c = n > 0 ? a.dot(b) / n : 1.0;
      ok = c < max_cos && c > min_cos;
    }
    if (!ok) continue;
    // Each face starts at its smallest vertex (a rotation keeps its orientation), and the faces
    // go in that vertex's order, so a check reads the first corner's positions in memory order.
    std::array<int, 3> face{F(f, 0), F(f, 1), F(f, 2)};
    std::rotate(face.begin(), std::min_element(face.begin(), face.end()), face.end());
    out.push_back(face);
  }
  std::sort(out.begin(), out.end());
  out.shrink_to_fit();
  return out;
}

}  // namespace

Stylizer::Stylizer(const Eigen::Ref<const MatrixX3d>& V, const Eigen::Ref<const MatrixX3i>& F,
                   const std::vector<int>& labels, const std::map<std::string, Landmark>& landmarks,
                   const AbstractionOptions& abstraction_options,
                   const PyramidOptions& pyramid_options, const Progress& progress)
    : F_(F), landmarks_(landmarks) {
  // Each stage's share of the whole, from its time at 375k vertices.
  const ProgressStage checking(progress, 0.0, 0.09, "checking the mesh");
  const ProgressStage anchoring(progress, 0.09, 0.12, "placing the anchors");
  const ProgressStage weighting(progress, 0.12, 0.63, "diffusing the skinning weights");
  const ProgressStage correcting(progress, 0.63, 0.92, "solving the anchor correction");
  const ProgressStage smoothing(progress, 0.92, 0.99, "solving the smoothing field");
  const ProgressStage solving(progress, 0.99, 1.0, "setting up the solver");
  checking.report(0);
  auto t0 = Clock::now();
  check_arrays(V, F_);
  check_working_range(V);
  if (int(labels.size()) != int(F_.rows()))
    throw InputError("got " + std::to_string(labels.size()) + " region labels for " +
                     std::to_string(F_.rows()) + " faces: give one label per (triangulated) face");
  int max_label = -1;
  for (int l : labels) max_label = std::max(max_label, l);
  if (max_label >= 65000)
    throw InputError("region label " + std::to_string(max_label) +
                     " is too large: number regions 0..K-1 with K below 65000");
  topo_ = std::make_unique<SurfaceTopology>(F_, int(V.rows()));
  const MeshReport report = analyze_mesh(V, F_, *topo_);
  // The stylized area must be manifold: no non-manifold edge or vertex may touch a region.
  int bad_edges = 0, bad_vertices = 0;
  for (size_t e = 0; e < topo_->edges.size(); ++e)
    if (topo_->edge_face_count(int(e)) > 2)
      for (int i = topo_->edge_face_offsets[e]; i < topo_->edge_face_offsets[e + 1]; ++i)
        if (labels[size_t(topo_->edge_faces[size_t(i)])] >= 0) {
          ++bad_edges;
          break;
        }
  for (int v : report.nonmanifold_vertex_ids)
    for (int i = topo_->vertex_face_offsets[size_t(v)];
         i < topo_->vertex_face_offsets[size_t(v) + 1]; ++i)
      if (labels[size_t(topo_->vertex_faces[size_t(i)])] >= 0) {
        ++bad_vertices;
        break;
      }
  if (bad_edges || bad_vertices) {
    const std::string edges =
        bad_edges ? counted(bad_edges, "non-manifold edge", "non-manifold edges") : "";
    const std::string vertices =
        bad_vertices ? counted(bad_vertices, "non-manifold vertex", "non-manifold vertices") : "";
    // Blender's Non Manifold selection takes the open boundary too by default: every edge of a
    // scan's cut and eye openings, 863 vertices of a 100k scan whose one bowtie vertex it finds
    // with Multiple Faces and Vertices alone.
    throw InputError("the area to stylize is not manifold (" + edges +
                     (edges.empty() || vertices.empty() ? "" : ", ") + vertices +
                     "): delete or split those faces first (in Blender's Edit Mode: Select > "
                     "Select All by Trait > Non Manifold, with only Multiple Faces and Vertices "
                     "ticked), or label them -1");
  }
  warnings_ = report.warnings();
  notes_ = report.notes();
  setup_seconds["topology"] = since(t0);

  anchoring.report(0);
  t0 = Clock::now();
  abstraction_ =
      std::make_unique<Abstraction>(build_abstraction(V, F_, *topo_, labels, abstraction_options));
  warnings_.insert(warnings_.end(), abstraction_->warnings.begin(), abstraction_->warnings.end());
  setup_seconds["abstraction"] = since(t0);
  const int K = abstraction_->graph.region_count;
  input_label_ = region_sources(abstraction_->graph, labels);
  region_names_.assign(size_t(K), "");
  // The weight pyramid diffuses every region's weight tens of rings outwards: thousands of tiny
  // patches (random labels) would take minutes and gigabytes, so they are refused up front.
  constexpr int kMaxStylizedRegions = 2000;
  if (K > kMaxStylizedRegions)
    throw InputError("the labels make " + std::to_string(K) +
                     " regions once split into connected patches; the Stylizer handles at most " +
                     std::to_string(kMaxStylizedRegions) +
                     " (the paper uses 24 to 32): segment again, or merge the small patches");

  t0 = Clock::now();
  pyramid_ = std::make_unique<SkinningPyramid>(V, F_, *topo_, abstraction_->graph.labels, K,
                                               pyramid_options, weighting);
  setup_seconds["pyramid"] = since(t0);
  t0 = Clock::now();
  correction_ =
      std::make_unique<AnchorCorrection>(V, F_, *topo_, *abstraction_, *pyramid_, correcting);
  setup_seconds["anchor_correction"] = since(t0);
  t0 = Clock::now();
  smoothing_ = std::make_unique<SmoothingField>(V, F_, *topo_, abstraction_->graph, smoothing);
  setup_seconds["smoothing_field"] = since(t0);

  solving.report(0);
  t0 = Clock::now();
  border_smoothing_.assign(smoothing_->borders().size(), std::nan(""));
  region_planarize_.assign(size_t(K), std::nan(""));
  field_.assign(size_t(V.rows()), float(params_.smoothing));
  std::vector<double> values(smoothing_->borders().size(), params_.smoothing);
  smoothing_->set_all(values, field_);
  pyramid_->interpolate(field_, blend_weights_);
  weights_dirty_ = false;

  // Lanteri constraints from the landmarks present, through the weights at the default smoothing.
  measures_ = lanteri_measures(landmarks_);
  check_landmarks_apart(measures_, landmarks_, V, F_);
  std::vector<LanteriConstraint> constraints;
  for (const auto& m : measures_) {
    LanteriConstraint c;
    c.kind = m.kind;
    c.a = blend_at(landmarks_.at(m.a), V, F_, blend_weights_, *correction_, K);
    if (!m.b.empty()) c.b = blend_at(landmarks_.at(m.b), V, F_, blend_weights_, *correction_, K);
    constraints.push_back(std::move(c));
  }
  std::vector<std::vector<int>> corrected(static_cast<size_t>(K));
  for (int r = 0; r < K; ++r) corrected[size_t(r)] = correction_->anchors(r);
  solver_ =
      std::make_unique<CoarseSolver>(*abstraction_, std::move(constraints), std::move(corrected));
  calibrate_exaggeration(V, labels, abstraction_options);
  transforms_.assign(size_t(K) + 1, Affine{});
  residuals_.resize(size_t(K));
  share_.assign(size_t(V.rows()), 1.0f);
  for (int r = 0; r < K; ++r)
    residuals_[size_t(r)].setZero(Eigen::Index(correction_->anchors(r).size()), 3);
  out_.resize(V.rows(), 3);
  setup_seconds["solver"] = since(t0);
  // The adjacency and the faces are only needed to set up (updates read the pyramid and the
  // field); the measurements keep just the faces their landmarks sit on.
  topo_.reset();
  {
    MatrixX3i landmark_faces(Eigen::Index(landmarks_.size()), 3);
    Eigen::Index k = 0;
    measure_landmarks_ = landmarks_;
    for (const auto& [name, l] : landmarks_) landmark_rest_[name] = landmark_position(V, F_, l);
    for (auto& [name, l] : measure_landmarks_)
      if (l.face >= 0) {
        landmark_faces.row(k) = F_.row(l.face);
        l.face = int(k++);
      }
    faces_ = watched_faces(V, F_);  // for unfold()
    F_ = landmark_faces.topRows(k);
    for (const auto& [name, l] : measure_landmarks_)
      if (l.face >= 0)
        for (int c = 0; c < 3; ++c) landmark_vertices_.push_back(F_(l.face, c));
      else if (l.vertex >= 0)
        landmark_vertices_.push_back(l.vertex);
  }
  // Positions in float: the output is float32, so double input adds nothing to it.
  V_ = V.cast<float>();
  relief_ = std::make_unique<FoldRelief>(V_, float(first_fold_reach()));
  diagonal_ = bounding_box_diagonal(V);
  // Give the set-up's scratch memory back to the system, so what stays is what updates use.
  malloc_trim(0);
  solving.report(1);
}

void Stylizer::calibrate_exaggeration(const Eigen::Ref<const MatrixX3d>& V,
                                      const std::vector<int>& labels,
                                      const AbstractionOptions& options) {
  const AbstractionOptions reference_options;
  if (options.chord_tolerance == reference_options.chord_tolerance) return;
  const Abstraction reference = build_abstraction(V, F_, *topo_, labels, reference_options);
  const double want = CoarseSolver(reference, {}).unit_opening();
  const double got = solver_->unit_opening();
  if (want > kNothingOpens && got > kNothingOpens)
    solver_->set_exaggeration_scale(std::clamp(want / got, 1.0 / 3.0, 3.0));
}

void Stylizer::set_params(const StyleParams& p) {
  validate(p);
  const auto& a = params_.coarse;
  const auto& b = p.coarse;
  if (a.exaggeration != b.exaggeration || a.planarity != b.planarity || a.area != b.area ||
      a.edge != b.edge || a.vertex != b.vertex || a.normal != b.normal || a.lanteri != b.lanteri ||
      a.lanteri_weight != b.lanteri_weight)
    solve_dirty_ = true;
  if (p.planarize != params_.planarize) {
    transforms_dirty_ = true;
    // The Lanteri constraints measure through T(p), planarization included (Eq. 3, 11).
    if (p.coarse.lanteri && solver_->has_lanteri_constraints()) solve_dirty_ = true;
  }
  if (p.smoothing != params_.smoothing) {
    weights_dirty_ = true;
    many_borders_dirty_ = true;
  }
  params_ = p;
}

void Stylizer::set_border(int i, int j, double exaggeration_scale, double smoothing) {
  validate_border(exaggeration_scale, smoothing);
  const int b = smoothing_->border_index(i, j);
  if (b < 0 && !std::isnan(smoothing))
    throw InputError("regions " + std::to_string(i) + " and " + std::to_string(j) +
                     " do not share a border to smooth");
  if (!std::isnan(exaggeration_scale)) {
    const int pair = adjacency_pair(i, j);
    if (pair < 0)
      throw InputError("regions " + std::to_string(i) + " and " + std::to_string(j) +
                       " do not share a border");
    solver_->set_border_scale(pair, exaggeration_scale);
    solve_dirty_ = true;
  }
  if (b < 0) return;
  const double old = border_smoothing_[size_t(b)];
  if ((std::isnan(old) && std::isnan(smoothing)) || old == smoothing) return;
  border_smoothing_[size_t(b)] = smoothing;
  if (weights_dirty_ && dirty_border_ != b) many_borders_dirty_ = true;
  weights_dirty_ = true;
  dirty_border_ = b;
}

void Stylizer::set_region(int r, double planarize) {
  validate_region(planarize);
  if (r < 0 || r >= int(region_planarize_.size()))
    throw InputError("there is no region " + std::to_string(r));
  region_planarize_[size_t(r)] = planarize;
  transforms_dirty_ = true;
  if (params_.coarse.lanteri && solver_->has_lanteri_constraints()) solve_dirty_ = true;
}

int Stylizer::adjacency_pair(int i, int j) const {
  const auto& adj = abstraction_->graph.adjacency;
  for (size_t p = 0; p < adj.size(); ++p)
    if ((adj[p].i == i && adj[p].j == j) || (adj[p].i == j && adj[p].j == i)) return int(p);
  return -1;
}

bool Stylizer::fits(const BorderLook& b) const {
  if (!b.plane_i.empty()) return !named_borders(b).empty();
  return (!b.exaggeration || adjacency_pair(b.i, b.j) >= 0) &&
         (!b.smoothing || smoothing_->border_index(b.i, b.j) >= 0);
}

void Stylizer::set_region_names(const std::vector<std::string>& names) {
  for (size_t r = 0; r < region_names_.size(); ++r) {
    const int l = input_label_[r];
    region_names_[r] = l >= 0 && size_t(l) < names.size() ? names[size_t(l)] : "";
  }
}

std::vector<int> Stylizer::named_regions(const std::string& plane) const {
  std::vector<int> out;
  for (size_t r = 0; r < region_names_.size(); ++r)
    if (!plane.empty() && region_names_[r] == plane) out.push_back(int(r));
  return out;
}

std::vector<std::pair<int, int>> Stylizer::named_borders(const BorderLook& b) const {
  std::vector<std::pair<int, int>> out;
  for (int i : named_regions(b.plane_i))
    for (int j : named_regions(b.plane_j)) {
      BorderLook pair = b;
      pair.plane_i.clear();
      pair.i = i;
      pair.j = j;
      if (fits(pair)) out.emplace_back(i, j);
    }
  return out;
}

int Stylizer::apply_look(const Look& look, bool skip_missing) {
  // Check everything before changing anything.
  validate(look.globals);
  for (const auto& b : look.borders) {
    validate_border(b.exaggeration.value_or(NAN), b.smoothing.value_or(NAN));
    if (b.plane_i.empty() != b.plane_j.empty())
      throw InputError("a border of the look names one plane (\"" + b.plane_i + b.plane_j +
                       "\") and not the other: name both, as \"regions\": [\"brow_l\", "
                       "\"upper_eye_socket_l\"]");
  }
  for (const auto& r : look.regions) validate_region(r.planarize.value_or(NAN));
  const int regions = int(region_planarize_.size());
  int skipped = 0;
  for (const auto& b : look.borders)
    if (!fits(b)) {
      if (!skip_missing && b.plane_i.empty())
        throw InputError("the look sets border " + std::to_string(b.i) + "-" + std::to_string(b.j) +
                         ", which this mesh's regions do not have");
      ++skipped;
    }
  auto has_region = [&](const RegionLook& r) {
    return r.plane.empty() ? r.region >= 0 && r.region < regions : !named_regions(r.plane).empty();
  };
  for (const auto& r : look.regions)
    if (!has_region(r)) {
      if (!skip_missing && r.plane.empty())
        throw InputError("the look sets region " + std::to_string(r.region) +
                         ", but this mesh has " + std::to_string(regions) + " regions");
      ++skipped;
    }
  // Borders and regions the look does not list follow the globals again.
  for (int p = 0; p < int(abstraction_->graph.adjacency.size()); ++p)
    solver_->set_border_scale(p, 1.0);
  std::fill(border_smoothing_.begin(), border_smoothing_.end(), NAN);
  std::fill(region_planarize_.begin(), region_planarize_.end(), NAN);
  solve_dirty_ = weights_dirty_ = transforms_dirty_ = many_borders_dirty_ = true;
  set_params(look.globals);
  for (const auto& b : look.borders) {
    if (!fits(b)) continue;
    const double exaggeration = b.exaggeration.value_or(NAN), smoothing = b.smoothing.value_or(NAN);
    if (b.plane_i.empty())
      set_border(b.i, b.j, exaggeration, smoothing);
    else
      for (const auto& [i, j] : named_borders(b)) set_border(i, j, exaggeration, smoothing);
  }
  for (const auto& r : look.regions) {
    if (!has_region(r)) continue;
    if (r.plane.empty())
      set_region(r.region, r.planarize.value_or(NAN));
    else
      for (int region : named_regions(r.plane)) set_region(region, r.planarize.value_or(NAN));
  }
  return skipped;
}

std::vector<double> Stylizer::planarization() const {
  std::vector<double> mu(region_planarize_.size());
  for (size_t r = 0; r < mu.size(); ++r)
    mu[r] = std::clamp(std::isnan(region_planarize_[r]) ? params_.planarize : region_planarize_[r],
                       0.0, 1.0);
  return mu;
}

void Stylizer::refresh_transforms() {
  const int K = abstraction_->graph.region_count;
  const std::vector<double> mu = planarization();
  const std::vector<Vec3> normals = solver_->current_normals();
  for (int r = 0; r < K; ++r) {
    // Regions outside the solve (closed parts, degenerate regions) stay as they are.
    if (!solver_->region_active(r)) {
      transforms_[size_t(r)] = Affine{};
      residuals_[size_t(r)].setZero();
      continue;
    }
    transforms_[size_t(r)] = solver_->region_transform(
        r, mu[size_t(r)], abstraction_->plane_normal.row(r), abstraction_->plane_centroid.row(r));
    // Planarization flattens the bend as it flattens the scan: mu of each residual's height over
    // the region's current plane goes, so mu = 1 still gives flat planes.
    const Vec3 n = normals[size_t(r)];
    MatrixX3d residuals = solver_->region_residuals(r);
    residuals -= mu[size_t(r)] * (residuals * n) * n.transpose();
    residuals_[size_t(r)] = residuals.cast<float>();
  }
  transforms_[size_t(K)] = Affine{};
}

Eigen::Vector3d Stylizer::blended(int v, bool corrected) const {
  constexpr int S = BlendWeights::kSlots;
  const uint16_t* reg = blend_weights_.region.data() + size_t(v) * S;
  const uint16_t* q = blend_weights_.weight.data() + size_t(v) * S;
  const int K = abstraction_->graph.region_count;
  const Eigen::Vector3d x = V_.row(v).cast<double>();
  const double share = share_[size_t(v)];
  Eigen::Vector3d y = Eigen::Vector3d::Zero();
  for (int s = 0; s < S; ++s) {
    if (q[s] == 0) continue;
    const int r = reg[s];
    // In double, not BlendWeights::weight_of's float: the slots' integers sum to exactly kScale,
    // so the weights sum to 1 within 1e-16 and lambda_d = 0 gives the scan back bit for bit.
    const double w = double(q[s]) / SparseWeights::kScale;
    y += w * transforms_[size_t(r)](x);
    if (corrected && r < K && share > 0)
      correction_->add(v, r, residuals_[size_t(r)].data(), w * share, y);
  }
  return y;
}

void Stylizer::blend(const std::vector<int>* only) {
  const int nV = int(V_.rows());
  if (!only) {
#pragma omp parallel for schedule(static)
    for (int v = 0; v < nV; ++v) out_.row(v) = blended(v).cast<float>();
    return;
  }
  moved_.assign(size_t(nV), 0);
  const int n = int(only->size());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) {
    const int v = (*only)[size_t(i)];
    out_.row(v) = blended(v).cast<float>();
    moved_[size_t(v)] = 1;
  }
}

double Stylizer::unfolding_share(int f) const {
  const auto& v = faces_[size_t(f)];
  const Eigen::Vector3f rest = (V_.row(v[1]) - V_.row(v[0])).cross(V_.row(v[2]) - V_.row(v[0]));
  auto facing = [&](const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
    return rest.dot((b - a).cross(c - a));
  };
  const Eigen::Vector3f a1 = out_.row(v[0]), b1 = out_.row(v[1]), c1 = out_.row(v[2]);
  const float rest_area = rest.squaredNorm();  // the rest's signed area (doubled, squared)
  const float now = facing(a1, b1, c1);
  if (now >= float(kKeptArea) * rest_area) return 1.0;
  const Eigen::Vector3f a0 = blended(v[0], false).cast<float>();
  const Eigen::Vector3f b0 = blended(v[1], false).cast<float>();
  const Eigen::Vector3f c0 = blended(v[2], false).cast<float>();
  const float alone = facing(a0, b0, c0);
  if (alone <= 0) return -1.0;
  const float target = float(kKeptArea) * std::min(rest_area, alone);
  if (now >= target) return 1.0;
  // The face's signed area is quadratic in the share t, above the target at 0 and below it at 1:
  // one crossing between, found by bisection.
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 20; ++i) {
    const float t = float(0.5 * (lo + hi));
    (facing(a0 + t * (a1 - a0), b0 + t * (b1 - b0), c0 + t * (c1 - c0)) >= target ? lo : hi) = t;
  }
  return lo;
}

std::vector<std::pair<int, double>> Stylizer::folded_faces(bool moved_only) {
  const int nF = int(faces_.size());
  std::vector<std::pair<int, double>> folded;  // face, share at which it unfolds
#pragma omp parallel for schedule(static)
  for (int f = 0; f < nF; ++f) {
    const auto& v = faces_[size_t(f)];
    if (moved_only && !moved_[size_t(v[0])] && !moved_[size_t(v[1])] && !moved_[size_t(v[2])])
      continue;
    const double t = unfolding_share(f);
    if (t >= 1 || (t < 0 && !(kept_area(f) < 0))) continue;
#pragma omp critical(lanteri_unfold)
    (t < 0 ? waiting_.push_back(f) : folded.push_back({f, t}));
  }
  std::sort(folded.begin(), folded.end());  // in face order: the same output on every run
  return folded;
}

float Stylizer::kept_area(int f) const {
  const auto& v = faces_[size_t(f)];
  const Eigen::Vector3f rest = (V_.row(v[1]) - V_.row(v[0])).cross(V_.row(v[2]) - V_.row(v[0]));
  const Eigen::Vector3f now =
      (out_.row(v[1]) - out_.row(v[0])).cross(out_.row(v[2]) - out_.row(v[0]));
  return rest.dot(now) / std::max(rest.squaredNorm(), 1e-30f);
}

std::vector<Fold> Stylizer::folds_of(const std::vector<std::pair<int, double>>& folded) const {
  std::vector<Fold> folds;
  for (const auto& [f, t] : folded) {
    const auto& v = faces_[size_t(f)];
    Fold fold;
    fold.centre = (V_.row(v[0]) + V_.row(v[1]) + V_.row(v[2])) / 3.0f;
    for (int k = 0; k < 3; ++k) {
      fold.radius = std::max(fold.radius, (V_.row(v[k]) - fold.centre.transpose()).norm());
      for_each_blend_region(blend_weights_, v[k], abstraction_->graph.region_count,
                            [&](int r) { fold.regions.push_back(uint16_t(r)); });
    }
    fold.share = float(t);
    fold.corners = v;
    folds.push_back(std::move(fold));
  }
  return folds;
}

std::vector<int> Stylizer::unfold(bool moved_only) {
  // The anchor correction follows the coarse solution where it bends a region; where the coarse
  // anchors crowd (an eyelid, a nostril) it can fold a few dense triangles over. Each folded
  // triangle's output is linear in the share of the correction it gets, so the share at which it
  // keeps kKeptArea of its area is found on that line; around it the share drops to that (none
  // under kFloor), fading back within fold_reach() (transfer/fold_relief.h). A triangle the blend
  // of the region transforms flips by itself is not the correction's doing, and lowering it would
  // not mend it: it waits for patch_folds(). After a pass, only the faces it moved can fold.
  constexpr double kFloor = 0.05;
  const auto folded = folded_faces(moved_only);
  if (folded.empty()) return {};
  relieved_ = true;
  return relief_->relieve(V_, blend_weights_, abstraction_->graph.region_count, folds_of(folded),
                          float(fold_reach()), float(kFloor), share_);
}

bool Stylizer::patch_folds(bool moved_only, bool checked) {
  // What still folds after the reliefs (their rims, on a dense scan), and what the blend alone
  // flips, takes a harmonic patch (FoldRelief::patch), twice as wide after the first pass: of the
  // anchor correction where that folds (the displacement from the blend alone), of the displacement
  // from the scan where the blend alone flips. checked: the output is as the last check read it, so
  // only the waiting faces. The folds wait for the next pass's check too, which a patch that could
  // not reach them would not make.
  auto correction = checked ? std::vector<std::pair<int, double>>{} : folded_faces(moved_only);
  std::vector<std::pair<int, double>> alone;
  for (int f : waiting_) {
    const double t = unfolding_share(f);
    if (t >= 0 && t < 1)
      correction.push_back({f, t});
    else if (t < 0 && kept_area(f) < 0)
      alone.push_back({f, 0.0});
  }
  waiting_.clear();
  if (correction.empty() && alone.empty()) return false;
  const double reach = kPatchReach * first_fold_reach() * (timings_.patch_passes ? 2.0 : 1.0);
  moved_.assign(size_t(V_.rows()), 0);
  for (auto* folded : {&correction, &alone}) {
    std::sort(folded->begin(), folded->end());
    folded->erase(std::unique(folded->begin(), folded->end(),
                              [](const auto& a, const auto& b) { return a.first == b.first; }),
                  folded->end());
    std::vector<Fold> folds = folds_of(*folded);
    for (size_t i = 0; i < folds.size(); ++i)
      folds[i].depth =
          std::clamp(1.0f - kept_area((*folded)[i].first) / float(kKeptArea), 0.0f, 1.0f);
    std::function<Eigen::RowVector3f(int)> transforms_alone;
    if (folded == &correction)
      transforms_alone = [&](int v) { return Eigen::RowVector3f(blended(v, false).cast<float>()); };
    for (int v : relief_->patch(V_, faces_, folds, float(reach), landmark_vertices_, out_,
                                transforms_alone))
      moved_[size_t(v)] = 1;
    for (const auto& [f, t] : *folded) waiting_.push_back(f);
  }
  return true;
}

double Stylizer::fold_reach() const {
  return (timings_.unfold_passes ? 2.0 : 1.0) * first_fold_reach();
}

void Stylizer::settle_correction(bool cold, bool interactive) {
  // Lower the correction around the folds (at most kLocalPasses passes), then patch the output
  // where it still folds (at most kPatchPasses; the last is not checked again). The Lanteri
  // constraints see the correction at their landmarks, so with them on, each of the first
  // kSolves passes that lowers it there is followed by a warm re-solve and a whole blend, which
  // the next check then reads. Other passes redo only the vertices whose share they lowered, and
  // their check only the faces those moved; a plain update re-solves once more before the patches
  // if they lowered it at a landmark. A re-solve is only for a landmark's share that moved further
  // than kSettledShareTolerance from the one the solve took (a drag's frame: kShareTolerance, and
  // kSolves re-solves at most). The patches leave the landmarks' vertices be (but where a
  // landmark's own triangle folds), so they need no solve. (Most reliefs stay clear of the
  // landmarks: on the 375k head an update re-solved once per update when every fold scaled its
  // regions' whole correction.)
  constexpr int kSolves = 2;
  const bool resolve = params_.coarse.lanteri && solver_->has_lanteri_constraints();
  const bool warm = interactive && !cold;  // a drag's frame: see kShareTolerance
  const double tolerance = warm ? kShareTolerance : kSettledShareTolerance;
  auto solve_again = [&] {
    if (!warm && timings_.resolves == 0 && !scaled_state_.empty())
      solver_->set_state(scaled_state_);
    const int iterations = last_solved_ ? last_solve_.iterations : 0;
    last_solve_ = solve_coarse(cold, interactive);
    scaled_state_ = solver_->state();
    last_solve_.iterations += iterations;
    last_solved_ = true;
    ++timings_.resolves;
    refresh_transforms();
    blend();
  };
  bool moved_only = false, checked = false;
  waiting_.clear();
  while (timings_.unfold_passes < kLocalPasses) {
    const std::vector<int> moved = unfold(moved_only);
    if (moved.empty()) {
      // Nothing (more) folds. A drag's frame solved with the last frame's shares, which may be
      // lower at a landmark than this frame's reliefs left them.
      if (warm && resolve && timings_.resolves < kSolves &&
          solver_->set_correction_share(share_, tolerance)) {
        solve_again();
        moved_only = false;
        continue;
      }
      checked = true;
      break;
    }
    ++timings_.unfold_passes;
    // A relief that leaves the landmarks' shares as the solve took them (in a drag's frame,
    // within kShareTolerance) leaves the solve as it was. A drag's frame re-solves at most
    // kSolves times in all (its finish redoes them).
    if (resolve && timings_.resolves < kSolves &&
        solver_->set_correction_share(share_, tolerance)) {
      solve_again();
      moved_only = false;
    } else {
      blend(&moved);
      moved_only = true;
    }
  }
  // The passes after the last re-solve may have lowered the correction at a landmark: a plain
  // update solves once more with the shares as they ended (where one moved further than
  // kSettledShareTolerance), so that the Lanteri constraints hold the output that is shown (the
  // 375k head at lambda_d 2.9, after 2.3, with the fold guards at weight 30: 1.74 -> 0.69 %). A
  // drag's frame leaves that to its finish. (Only after a pass that did not re-solve: a re-solve
  // took the shares as its pass left them.)
  if (resolve && !interactive && moved_only && solver_->set_correction_share(share_, tolerance)) {
    solve_again();
    moved_only = checked = false;
  }
  // Then the output is patched where it still folds (the last patch is not checked again).
  for (; timings_.patch_passes < kPatchPasses; ++timings_.patch_passes) {
    if (!patch_folds(moved_only, checked)) break;  // nothing folds
    moved_only = true;
    checked = false;
  }
  // (A drag's frame leaves its last solve in scaled_state_, where the next frame starts.)
  if (!warm && timings_.resolves == 0) scaled_state_.clear();  // no scaled solve to start from
}

SolveReport Stylizer::solve_coarse(bool converge, bool interactive) {
  const bool capped = interactive && !converge;
  SolveReport report =
      solver_->solve(converge, capped ? kInteractiveIterations : CoarseSolver::kSolveIterations);
  if (capped && !report.converged && !report.skipped) settled_ = false;
  return report;
}

const MatrixX3f& Stylizer::update(bool interactive) {
  const auto t_start = Clock::now();
  timings_ = {};
  last_solved_ = false;
  last_domains_ = 0;
  bool changed = false;
  // Finish what a drag's capped solves left short, to the tolerance of a solve from rest: a warm
  // solve from the last capped step could stop in a flat valley (the built-in head at lambda_d
  // 2.5: 0.05 % above the plain path's energy, its anchors 0.53 % of the diagonal away).
  const bool finishing = !interactive && !settled_;
  if (finishing) solve_dirty_ = true;
  // The first solve (a one-shot result, the CLI's) and a drag's finish converge fully.
  const bool cold = whole_state_.empty() || finishing;
  // A drag's frame keeps the correction's shares at the landmarks where the last update left
  // them, and starts from its solution (kShareTolerance).
  const bool warm = interactive && !cold;
  if (solve_dirty_ && relieved_) {
    // A new solve starts from the whole correction; unfold() lowers it where it folds. A change
    // of the transfer alone (smoothing; planarization without the Lanteri constraints) keeps the
    // shares and lowers them further where new folds come: starting it again would re-solve
    // wherever a fold near a landmark moved (a smoothing update 2 -> 50 ms on the 30k head), but
    // a smoothing drag back to its start then ends with less correction than it began with.
    std::fill(share_.begin(), share_.end(), 1.0f);
    relieved_ = false;
  }
  if (solve_dirty_) {
    auto t0 = Clock::now();
    if (!warm) solver_->set_correction_share({});
    solver_->set_weights(params_.coarse);
    solver_->set_planarization(planarization());
    const std::vector<double>& start =
        warm && !scaled_state_.empty() ? scaled_state_ : whole_state_;
    if (!start.empty()) solver_->set_state(start);
    settled_ = true;  // a new minimum to reach: a capped solve below says if it stopped short
    last_solve_ = solve_coarse(finishing, interactive);
    (warm ? scaled_state_ : whole_state_) = solver_->state();
    solve_dirty_ = false;
    transforms_dirty_ = true;
    last_solved_ = true;
    timings_.solve = since(t0);
  }
  if (weights_dirty_) {
    auto t0 = Clock::now();
    std::vector<double> values(border_smoothing_.size());
    for (size_t b = 0; b < values.size(); ++b)
      values[b] = std::isnan(border_smoothing_[b]) ? params_.smoothing : border_smoothing_[b];
    if (!many_borders_dirty_ && dirty_border_ >= 0) {
      const auto vertices =
          smoothing_->update_border(dirty_border_, values, field_, &last_domains_);
      pyramid_->interpolate(field_, vertices, blend_weights_);
    } else {
      smoothing_->set_all(values, field_);
      pyramid_->interpolate(field_, blend_weights_);
      last_domains_ = abstraction_->graph.region_count + 1;
    }
    weights_dirty_ = many_borders_dirty_ = false;
    dirty_border_ = -1;
    changed = true;
    timings_.weights = since(t0);
  }
  if (transforms_dirty_) {
    refresh_transforms();
    transforms_dirty_ = false;
    changed = true;
  }
  if (changed) {
    auto t0 = Clock::now();
    blend();
    settle_correction(cold, interactive);
    timings_.blend = since(t0);
  }
  timings_.total = since(t_start);
  return out_;
}

void Stylizer::check_positions(const MatrixX3d& P) const {
  if (P.rows() != V_.rows())
    throw InputError("got " + std::to_string(P.rows()) + " positions for a mesh of " +
                     std::to_string(V_.rows()) + " vertices");
}

std::vector<double> Stylizer::measure(const MatrixX3d& P) const {
  check_positions(P);
  std::vector<double> out;
  for (const auto& m : measures_) {
    const Vec3 a = landmark_position(P, F_, measure_landmarks_.at(m.a));
    if (m.kind == LanteriKind::Absolute) {
      out.push_back((a - landmark_rest_.at(m.a)).norm());
      continue;
    }
    const Vec3 b = landmark_position(P, F_, measure_landmarks_.at(m.b));
    out.push_back((a - b).norm());
  }
  return out;
}

std::vector<double> Stylizer::measure_changes(const MatrixX3d& P) const {
  check_positions(P);
  std::vector<double> out;
  double scale = 0;
  int n = 0;
  for (const auto& m : measures_)
    if (m.kind != LanteriKind::Absolute) {
      scale += (landmark_rest_.at(m.a) - landmark_rest_.at(m.b)).norm();
      ++n;
    }
  scale = n ? scale / n : diagonal_;
  for (const auto& m : measures_) {
    const Vec3 a0 = landmark_rest_.at(m.a);
    const Vec3 a1 = landmark_position(P, F_, measure_landmarks_.at(m.a));
    if (m.kind == LanteriKind::Absolute) {
      out.push_back((a1 - a0).norm() / scale);
      continue;
    }
    const Vec3 b0 = landmark_rest_.at(m.b);
    const Vec3 b1 = landmark_position(P, F_, measure_landmarks_.at(m.b));
    if (m.kind == LanteriKind::RelativePosition)
      out.push_back(((a1 - b1) - (a0 - b0)).norm() / (a0 - b0).norm());
    else
      out.push_back(std::abs((a1 - b1).norm() - (a0 - b0).norm()) / (a0 - b0).norm());
  }
  return out;
}

size_t Stylizer::bytes() const {
  const size_t nV = size_t(V_.rows());
  return pyramid_->bytes() + smoothing_->bytes() + correction_->bytes() + relief_->bytes() +
         faces_.size() * 12 + nV * 4 /*share*/ + field_.size() * 4 +
         blend_weights_.region.size() * 2 + blend_weights_.weight.size() * 2 + nV * 12 /*out*/ +
         nV * 12 /*V as float*/ + nV /*moved*/;
}

MatrixX3d stylize(const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& labels,
                  const StyleParams& params, const std::map<std::string, Landmark>& landmarks) {
  Stylizer s(V, F, labels, landmarks);
  s.set_params(params);
  return s.update().cast<double>();
}

}  // namespace lanteri
