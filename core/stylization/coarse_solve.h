// The coarse solve (paper Section 4.2): Levenberg-Marquardt in Ceres over the anchor positions
// of the abstracted mesh. The problem is built once; weights live in a table the residuals read,
// and each solve warm-starts from the last solution.
#pragma once

#include <ceres/ceres.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "abstraction/abstraction.h"
#include "stylization/lanteri_constraints.h"

namespace lanteri {

// Global weights of the coarse energy (paper Section 5 defaults).
struct CoarseWeights {
  double exaggeration = 1.0;  // lambda_d, 0 <= lambda_d < 3
  double planarity = 1.0;     // lambda_f
  double area = 10.0;         // lambda_a
  double edge = 4.0;          // lambda_e
  double vertex = 60.0;       // lambda_v
  double normal = 1.0;        // lambda_n
  bool lanteri = true;        // Lanteri constraints on/off
  // Multiplies lambda_v in Eq. 11a-c. With the calibrated exaggeration (dihedral_gain) the
  // paper's x1 lets the nine measurements drift ~7 % at lambda_d = 2.3 on ICT heads. x60 kept a
  // 30k head within 0.6 %, but a 375k one drifted 1.19 % at 2.3 and 1.75 % at 2.9; x100 gives
  // 0.79 % and 1.17 % there and leaves the look as it was (the planes open by the same angles
  // within 0.2 degree, bench/bench_look.py). Not x120: on the 30k head at chord 0.1, x80 and
  // x120 tip lambda_d = 2.3 into another minimum (9 degrees, 3-7 flips; x60 and x100: 7.6-7.7).
  double lanteri_weight = 100.0;
};

// The exaggeration slider's calibration: the weight of E_style's dihedral term for a slider
// value lambda_d, gain * lambda_d / (1 - lambda_d / limit). The solve's response is linear in
// the weight, while the paper's Figure 7 reads lambda_d = 1 as a pleasing amount and 2.3 as
// "pushed too far": the curve makes 1 open adjacent planes by ~2 degrees on a head and 2.3 by
// ~5-6 (measured by bench/bench_look.py), and stays finite up to the slider's end (3).
constexpr double kDihedralGain = 3.0;
constexpr double kDihedralLimit = 4.5;
double dihedral_gain(double exaggeration);

// The dihedral term's pair stabilizer (coarse_energy.h): a pair's cosine drops by at most
// min(kPairDrop, kPairDropPerRest (1 - c0) + kPairDropFloor), c0 its rest cosine. A nearly
// coplanar pair has next to no crease to exaggerate, and a uniform bound let it open the most:
// the built-in bust's philtrum and upper lip, 6 degrees apart, opened to 48 at the `sculpted`
// look and boxed the lip (22 now); pairs about 35 degrees apart or more keep the uniform bound.
// A tighter bound (2 (1 - c0) + 0.03) let a jump to lambda_d 2.5 and the plain path to it end
// in minima 0.6 % of the bust apart (0.08 % now).
constexpr double kPairDrop = 0.6;
constexpr double kPairDropPerRest = 3.0;
constexpr double kPairDropFloor = 0.05;
// The turn stabilizer (coarse_energy.h, NormalResidual): its weight per region, in units of the
// sum of the region's pair weights.
constexpr double kTurnStabilizer = 4.0;

// The coarse mesh's fold guards (coarse_energy.h): no coarse triangle may keep less than
// kTriangleKept of its rest area (signed: a flip is negative), and no coarse edge shorter than
// kShortEdge mean coarse edges may have its ends move apart by more than kEdgeTurn of its length.
// The dihedral term spun specks of regions at ears and nostrils (a 375k head cut by its own VSA,
// at lambda_d 2.3: two coarse triangles flipped, a 1.4 mm edge turned 75 degrees), and the dense
// mesh, which follows the anchors, folded there with them: 147 flipped triangles before the
// unfolding (28 with the guards), whose relief then took most of the correction off the big
// regions around them. Longer edges are left free: guarding every edge held back the
// exaggeration itself (a 30k head's largest motion at lambda_d 2.3: 3.46 -> 2.84 % of the
// diagonal). The guards are hinges, zero until a limit is passed; the other terms sum to about
// the number of region pairs. At a weight of 1000 the warm solves stalled (their conjugate-
// gradient steps rejected one after another on the stiff hinges); 100 took 1.5-2.5x the steps
// of no guard, 30 about 1.2x. Where a warm plain update stops in a flat valley depends on the
// weight (the built-in head from lambda_d 1 to 2.5: 0.12 / 0.09 / 0.23 % of its size from a
// direct solve at 10 / 20 / 30, 0.15 % with no guard).
constexpr double kTriangleKept = 0.5;
constexpr double kEdgeTurn = 0.5;
constexpr double kShortEdge = 0.3;
constexpr double kFoldGuardWeight = 20.0;

// Per region, 1 for a region the solve can stylize safely, fading to 0 for a sliver or a speck
// (compactness 4 pi A / P^2 under 0.6, area under a fifth of the mean): their plane is barely
// fixed by their anchors, so their pair weights and their anchor correction scale by it.
std::vector<double> sliver_guard(const Abstraction& abstraction);

// What a solve did: iterations, time, and each term's final value (the paper's E terms).
struct SolveReport {
  int iterations = 0;
  double seconds = 0.0;
  bool converged = false;
  bool skipped = false;  // no solve was needed (lambda_d == 0 returns the rest state)
  std::map<std::string, double> terms;
  double total = 0.0;
};

// A Lanteri constraint as the solver takes it.
struct LanteriConstraint {
  LanteriKind kind;
  LandmarkBlend a, b;  // b unused for Absolute
};

class CoarseSolver {
 public:
  // corrected[r]: the anchors region r's transfer correction follows, region_anchors[r] first
  // (AnchorCorrection::anchors); empty: each region's own.
  CoarseSolver(const Abstraction& abstraction, std::vector<LanteriConstraint> constraints,
               std::vector<std::vector<int>> corrected = {});
  CoarseSolver(const CoarseSolver&) = delete;
  CoarseSolver& operator=(const CoarseSolver&) = delete;

  void set_weights(const CoarseWeights& w);
  const CoarseWeights& weights() const { return weights_; }
  // s_ij for region adjacency `pair` (index into graph.adjacency).
  void set_border_scale(int pair, double scale);
  // Per-region factor on lambda_f.
  void set_region_planarity(int region, double factor);
  // Planarization mu_r of each region, which the Lanteri constraints see through T(p) (Eq. 3).
  void set_planarization(const std::vector<double>& mu);
  bool has_lanteri_constraints() const { return !constraints_.empty(); }
  // The share of the anchor correction the transfer applies at each mesh vertex
  // (Stylizer::unfold), which the Lanteri constraints see through T(p) at their landmarks
  // (LandmarkBlend::support). Empty: all of it everywhere. Takes them and returns true where a
  // landmark's share moved further than tolerance from the one the solve has; otherwise keeps
  // the solve's (and the solution stays what it was) and returns false.
  bool set_correction_share(const std::vector<float>& per_vertex, double tolerance = 0.0);

  // Solves the current weights from the last solution. Re-solves the rest state first when a
  // weight that shapes it changed. `converge`: to the tight tolerance of a solve from rest, as
  // a warm re-solve within a first update needs (its result must not depend on where it stopped).
  // `max_iterations` caps a warm solve's Levenberg-Marquardt steps (a slider being dragged); a
  // solve the cap stops short reports converged = false.
  SolveReport solve(bool converge = false, int max_iterations = kSolveIterations);
  static constexpr int kSolveIterations = 200;
  // Value of each term at the current anchors.
  std::map<std::string, double> evaluate_terms();
  // The mean opening (degrees) lambda_d = 1 gives at the default weights without the Lanteri
  // constraints, solved from rest (a function of the abstraction alone); the solver then returns
  // to the rest state and the weights it had.
  double unit_opening();
  // A factor on every dihedral weight (and so on the stabilizers'): the slider's calibration
  // (Stylizer: calibrate_exaggeration).
  void set_exaggeration_scale(double scale);
  double exaggeration_scale() const { return exaggeration_scale_; }
  // Mean |change| (degrees) of the angle between adjacent active regions' planes, now vs rest.
  double mean_opening() const;
  // The solution (anchor positions, flattened), to warm-start a later solve from it.
  const std::vector<double>& state() const { return x_; }
  void set_state(const std::vector<double>& x);

  // Anchor positions: input, rest (lambda_d = 0) and current solution, #A by 3.
  MatrixX3d input_anchors() const;
  MatrixX3d rest_anchors() const;
  MatrixX3d current_anchors() const;
  // Region planes of the coarse mesh (Eq. 2 normals, triangle centroids) at rest and now.
  const std::vector<Vec3>& rest_normals() const { return rest_normal_; }
  const std::vector<Vec3>& rest_centroids() const { return rest_centroid_; }
  void current_planes(std::vector<Vec3>& normals, std::vector<Vec3>& centroids) const;
  std::vector<Vec3> current_normals() const;
  std::vector<Vec3> current_centroids() const;
  double mean_edge_length() const { return mean_edge_; }
  // L, the length scale of E_vertex, the planarity term and the absolute Lanteri constraints:
  // the mean coarse border length per pair of regions (see quadrature_weights()).
  double length_scale() const { return length_scale_; }
  // T_r for region r (Eq. 3, fitted to its anchors: region_transform.h), from the rest state to
  // the current solution, after planarizing by mu toward (plane_n, plane_c).
  Affine region_transform(int r, double mu, const Vec3& plane_n, const Vec3& plane_c) const;
  // What T_r (at mu = 0) leaves of each of region r's anchors' motion (#region anchors by 3):
  // the transfer's anchor correction interpolates it.
  MatrixX3d region_residuals(int r) const;
  int anchor_count() const { return int(x_.size() / 3); }
  // Regions the solve moves (others keep the identity transform).
  bool region_active(int r) const { return region_active_[size_t(r)] != 0; }
  int solved_anchor_count() const;

 private:
  void quadrature_weights();
  void fit_rest_anchors();
  void rest_cosines();
  void build();
  void add_fold_guards();  // part of build(): the hinges of kFoldGuardWeight
  void apply_weights(bool rest);
  void solve_rest();
  RegionShape shape_for(int region, std::map<int, int>& local, std::vector<double*>& blocks);
  // The region's plane at x; returns how far its anchor loop spans an area: about 1, about 0
  // when the anchors lie on one line.
  double plane_of(int region, const std::vector<double>& x, Vec3& n, Vec3& c) const;
  SolveReport run(bool rest, int max_iterations = kSolveIterations);
  double warm_radius_ = 0;  // the last warm solve's final trust-region radius (0: none yet)

  const Abstraction& abs_;
  std::vector<LanteriConstraint> constraints_;
  CoarseWeights weights_;
  double exaggeration_scale_ = 1.0;       // calibrate_exaggeration()
  std::vector<double> border_scale_;      // s_ij per adjacency
  std::vector<double> border_length_w_;   // w_ij per adjacency
  std::vector<double> region_planarity_;  // factor per region
  std::vector<char> region_active_;       // regions in the solve
  std::vector<double> region_mu_;         // planarization per region (Lanteri's T(p))
  // Per constraint, the correction share at its landmarks a and b (Lanteri's T(p)); sized once,
  // as the constraints' transforms point into it.
  std::vector<std::array<double, 2>> correction_share_;
  bool rest_dirty_ = true;
  bool first_solve_ = true, cold_ = true;  // the next solve starts from rest

  std::vector<double> input_x_, rest_x_, x_;  // 3A anchor coordinates
  std::vector<Vec3> rest_normal_, rest_centroid_;
  double mean_edge_ = 1.0, eps2_ = 0.0;
  // Quadrature: each anchor's share of the coarse border length (overall, and per region it
  // touches, in region_anchors order), so the regularization does not grow with the anchor count.
  double length_scale_ = 1.0;
  std::vector<double> anchor_length_;
  std::vector<std::vector<double>> region_anchor_length_;
  std::vector<std::vector<int>> corrected_;  // per region, see the constructor
  std::vector<AnchorFit> fits_;              // per region, from the rest anchors
  std::vector<double> rest_cosine_;  // n_i . n_j at rest, per adjacency (the stabilizer's c0)
  std::vector<double> stabilizer_;   // the pair stabilizer's beta, per adjacency
  std::vector<double> w_turn_;       // the turn stabilizer's weight, per region
  int fits_version_ = 0;             // bumped when fits_ or region_mu_ change

  // Weight table read by the residuals (stable addresses).
  std::vector<double> w_dihedral_, w_planarity_;
  double w_area_ = 0, w_edge_ = 0, w_vertex_ = 0, w_normal_ = 0, w_lanteri_ = 0;

  std::unique_ptr<ceres::Problem> problem_;
  std::map<std::string, std::vector<ceres::ResidualBlockId>> term_blocks_;
};

}  // namespace lanteri
