// The interactive stylizer: set up once from a mesh, its region labels and optional landmarks,
// then update() many times as the artist moves sliders (paper Sections 4.2-4.4). After
// geometry-central's pattern: `stylize()` is the one-off call, `Stylizer` caches the set-up.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "abstraction/abstraction.h"
#include "look.h"
#include "stylization/coarse_solve.h"
#include "stylization/lanteri_constraints.h"
#include "transfer/anchor_correction.h"
#include "transfer/fold_relief.h"
#include "transfer/skinning_pyramid.h"
#include "transfer/smoothing_field.h"

namespace lanteri {

using MatrixX3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct UpdateTimings {
  double solve = 0, weights = 0, blend = 0, total = 0;  // seconds
  int unfold_passes = 0;  // times the correction was lowered around folds (Stylizer::unfold)
  int patch_passes = 0;   // then, the passes that patched the output around its folds
  int resolves = 0;       // re-solves after reliefs that moved the correction at a landmark
};

class Stylizer {
 public:
  // V  #V by 3, F  #F by 3, labels  #F region per face (-1 = outside). The set-up reports each
  // stage to `progress`, several times within the long ones, and throws Cancelled (within a
  // 0.7 s at 375k vertices) when it says stop.
  Stylizer(const Eigen::Ref<const MatrixX3d>& V, const Eigen::Ref<const MatrixX3i>& F,
           const std::vector<int>& labels, const std::map<std::string, Landmark>& landmarks = {},
           const AbstractionOptions& abstraction_options = {},
           const PyramidOptions& pyramid_options = {}, const Progress& progress = {});

  // Throws InputError (and changes nothing) for a value outside its range (look.h's table).
  void set_params(const StyleParams& p);
  const StyleParams& params() const { return params_; }
  // Per-border controls for regions i, j (j may be kOutside for smoothing): exaggeration scale
  // s_ij (NaN leaves it) and smoothing (NaN = follow the global value).
  void set_border(int i, int j, double exaggeration_scale, double smoothing);
  // Per-region planarization mu_r (NaN = follow the global value).
  void set_region(int r, double planarize);
  // Sets every control from a look: globals, then its borders and regions; borders and regions
  // it does not list go back to following the globals. Everything is checked first, so a look
  // that does not fit throws InputError and changes nothing. With skip_missing, entries naming
  // a border or region this mesh lacks (a look from another scan) are skipped and counted.
  // Entries naming face-template planes (look.h) apply to the borders and regions of those
  // names (set_region_names); on a mesh without them they are skipped and counted, whatever
  // skip_missing says, so one look serves scans the template segmented and others alike.
  int apply_look(const Look& look, bool skip_missing = false);
  // Plane names of the input labels (names[l] for label l; "" or past the end: unnamed), as
  // fit_template returns them; each region takes the name of the label it came from.
  void set_region_names(const std::vector<std::string>& names);
  const std::vector<std::string>& region_names() const { return region_names_; }

  // Full-resolution positions in the input's vertex order. The buffer is owned by the Stylizer
  // and rewritten by the next update(). `interactive`, while a slider is being dragged: each
  // warm solve stops after kInteractiveIterations steps, so the result may stop short of the
  // minimum (settled() says so); the next update() that is not interactive finishes it.
  const MatrixX3f& update(bool interactive = false);
  // False when the last update's solve stopped at the interactive cap short of its minimum.
  bool settled() const { return settled_; }
  // Levenberg-Marquardt steps per solve while dragging: a Flatten drag at 30k took 38-42 ms an
  // update to converge (25-29 steps at the median, re-solves included); capped at 3, 13-14 ms,
  // and from one update to the next the warm starts carry the solve on toward the minimum.
  static constexpr int kInteractiveIterations = 3;

  const Abstraction& abstraction() const { return *abstraction_; }
  const CoarseSolver& solver() const { return *solver_; }
  const SolveReport& last_solve() const { return last_solve_; }
  const UpdateTimings& last_timings() const { return timings_; }
  int last_smoothing_domains() const { return last_domains_; }  // regions re-evaluated
  bool last_update_solved() const { return last_solved_; }
  const SkinningPyramid& pyramid() const { return *pyramid_; }
  const std::vector<float>& smoothing_field() const { return field_; }
  const std::vector<LanteriMeasure>& measures() const { return measures_; }
  const std::map<std::string, Landmark>& landmarks() const { return landmarks_; }
  // The measurements' values on a set of positions: distances, or positions' offsets (3 values).
  std::vector<double> measure(const MatrixX3d& positions) const;
  // Relative change of each measurement from the input: |d' - d| / d for distances and offsets,
  // displacement / (mean measured distance) for absolute positions.
  std::vector<double> measure_changes(const MatrixX3d& positions) const;
  const std::vector<Affine>& transforms() const { return transforms_; }  // K + 1 (outside last)
  size_t bytes() const;                                                  // memory held for updates
  const std::vector<std::string>& warnings() const { return warnings_; }
  const std::vector<std::string>& notes() const { return notes_; }  // the mesh report's
  std::map<std::string, double> setup_seconds;

 private:
  // The slider's calibration across anchor counts: the coarse planes' response to lambda_d grows
  // with the anchors a border gets (at lambda_d 1, 3.0 degrees at chord tolerance 0.1 against 2.2
  // at 0.2 on a 30k head, bench/bench_look.py). At another chord tolerance than the default, the
  // dihedral weights are scaled by the ratio of the mean openings lambda_d = 1 gives (default
  // weights, no Lanteri constraints) on the default abstraction of the same regions and on this
  // one, so that the slider means what it means at the default. The segmentation itself is not
  // calibrated out: a face template's small planes open more than VSA's large ones, as they must
  // to show.
  void calibrate_exaggeration(const Eigen::Ref<const MatrixX3d>& V, const std::vector<int>& labels,
                              const AbstractionOptions& options);
  static constexpr double kNothingOpens = 1e-6;  // degrees: no calibration below it
  void refresh_transforms();
  int adjacency_pair(int i, int j) const;  // index into graph.adjacency, or -1
  bool fits(const BorderLook& b) const;    // the border exists for each value it sets
  // The regions named `plane`, and the region pairs (i, j) adjacent between two named planes.
  std::vector<int> named_regions(const std::string& plane) const;
  std::vector<std::pair<int, int>> named_borders(const BorderLook& b) const;
  std::vector<double> planarization() const;  // mu_r per region (override or global)
  void check_positions(const MatrixX3d& P) const;
  void blend(const std::vector<int>* only = nullptr);  // only: these vertices
  // v's output: the blend of T_r plus (if corrected) the anchor correction times share_[v].
  Eigen::Vector3d blended(int v, bool corrected = true) const;
  // The share of its current correction at which faces_[f] keeps kKeptArea of its area (of the
  // rest's, or of what the blend of the region transforms alone leaves it where that is less): 1
  // if it keeps that now, -1 if the blend alone folds it.
  double unfolding_share(int f) const;
  // faces_[f]'s signed output area over its rest area (under 0: it flipped)
  float kept_area(int f) const;
  // The faces that keep less than kKeptArea of their area, with their unfolding_share(), in face
  // order; those the blend alone flips go to waiting_ (moved_only: only faces with a vertex the
  // last incremental blend or patch moved).
  std::vector<std::pair<int, double>> folded_faces(bool moved_only);
  std::vector<Fold> folds_of(const std::vector<std::pair<int, double>>& folded) const;
  // A face is relieved before it folds, and by a share that grows from nothing as it shrinks
  // past a fifth of its area: the relief is continuous in the solution, so a drag and a direct
  // solve relieve alike. Relieving to 0.8 of the share at which a face unfolds (as before) jumped
  // from nothing to 0.8 as a face crossed zero area: a finished drag ended 0.57 % of the
  // diagonal from a direct solve on a 30k head, 0.04 % now (tests/python/test_stylizer.py).
  static constexpr double kKeptArea = 0.2;
  // Lowers the correction's share around the folded faces and returns the vertices it lowered.
  std::vector<int> unfold(bool moved_only);
  // How far around a fold the share of the correction drops: kFoldReach coarse edge lengths at
  // the first pass, twice that at the next ones. A narrow drop can fold its own rim: on a 30k
  // head at chord 0.1, 0.15 / 0.3 edge lengths at every pass left 106 / 8 flips at lambda_d 2.9,
  // 0.3 then 0.6 none; a reach of 1 put the anchors' 90th-percentile error at 55 % (20 % here).
  // Doubling at every pass grew it to half the head by the fifth, and unfolding lost its
  // locality (a 30k head at planarize 0.5 took five passes, the last ones a single triangle's).
  static constexpr double kFoldReach = 0.3;
  // After kLocalPasses reliefs, what still folds is patched: on the 375k head at lambda_d 2.9
  // (ears, eyelids) local reliefs kept finding new folds at their rims (692, 273, 51, 54, 44, 24
  // over six passes, 5 flipped faces left).
  static constexpr int kLocalPasses = 3;
  double fold_reach() const;  // this pass's
  // Patches the output where it still folds (FoldRelief::patch), marks the vertices it moved in
  // moved_, and returns whether anything folded (checked: the output is as the last check found
  // it, so only the waiting_ faces are read).
  bool patch_folds(bool moved_only, bool checked);
  // A patch reaches kPatchReach first fold reaches past its fold at the first of at most
  // kPatchPasses passes, twice as far at the next ones. Four times as far at the third pass
  // smoothed a fully planarized 30k head's planes (flatness 1.48 -> 2.10 mm; 1.69 now), and
  // two passes left 280 flips on another under planar-study (47 now).
  static constexpr double kPatchReach = 0.25;
  static constexpr int kPatchPasses = 3;
  // The first pass's reach, also the relief grid's cell.
  double first_fold_reach() const { return kFoldReach * solver_->mean_edge_length(); }
  // Unfold passes, then patches; with the Lanteri constraints on, a pass that changes the
  // correction at a landmark is followed by a re-solve and a whole blend (at most two). cold (the
  // first update, a one-shot result such as the CLI's, and a drag's finish): a re-solve converges
  // as fully as the first solve; interactive: it is capped like the update's own solve.
  void settle_correction(bool cold, bool interactive);
  // One solve, capped at kInteractiveIterations when interactive; clears settled_ when the cap
  // stopped it short.
  SolveReport solve_coarse(bool converge, bool interactive);
  std::vector<float> share_;  // per vertex, the share of the correction since the last solve
  bool relieved_ = false;     // some share_ is under 1
  std::vector<char> moved_;   // per vertex: redone by the last incremental blend or patch
  std::vector<int> waiting_;  // faces the blend alone flips, for the next patch
  // The vertices the landmarks sit on: a patch leaves them where the transfer puts them, which
  // is where the Lanteri constraints measure them.
  std::vector<int> landmark_vertices_;
  // Warm starts: the last solution with the whole correction (where each update's solve starts
  // from) and the last one with the scaled correction (where its re-solve starts from, and a
  // drag's frame its solve). Starting both from the last result had each update undo the last
  // one's scaling, then redo it.
  std::vector<double> whole_state_, scaled_state_;
  // A drag's frame solves with the correction's shares at the landmarks as the last update
  // ended them (the solver keeps them), and re-solves after a relief only where it moves a
  // landmark's share further than this from them. From one slider step to the next they move
  // little (the 375k head's: 0.002-0.055 an exaggeration step, under 0.006 a planarization
  // step), so most frames no longer re-solve; before (until 2026-12-25) each frame solved with
  // the whole correction and its reliefs scaled it back, re-solving about twice a frame on the
  // 375k head. A share 0.02 off moves a landmark by 2 % of the correction there: the Lanteri
  // measurements while dragging are as they were (the README's Speed). Plain updates and a
  // drag's finish still take the whole correction: from the last shares, plain planarization
  // steps on a 30k head ended 0.85 % of the diagonal from a solve from rest (0.16 % this way),
  // and a finished Flatten drag 0.75 % (0.0002 %).
  static constexpr double kShareTolerance = 0.02;
  // A plain update (and a drag's finish) re-solves after a relief where a landmark's share moved
  // further than this from the one its solve took: a share 0.005 off moves a landmark by half a
  // percent of the correction there. After the first relief's re-solve, the next ones (at most
  // two more) moved the landmarks' shares by 0.0004-0.003 on the 375k head at lambda_d near 1,
  // and re-solved for that alone (its plain update re-solved 28 times in 12 updates; 12 now).
  static constexpr double kSettledShareTolerance = 0.005;

  MatrixX3f V_;  // input positions (float, like the output)
  double diagonal_ = 1.0;
  MatrixX3i F_;  // all faces during set-up; afterwards only those landmarks sit on
  std::vector<std::array<int, 3>> faces_;  // the faces unfold() watches (watched_faces)
  std::unique_ptr<SurfaceTopology> topo_;
  std::unique_ptr<Abstraction> abstraction_;
  std::unique_ptr<SkinningPyramid> pyramid_;
  std::unique_ptr<SmoothingField> smoothing_;
  std::unique_ptr<CoarseSolver> solver_;
  std::unique_ptr<AnchorCorrection> correction_;
  std::unique_ptr<FoldRelief> relief_;
  std::map<std::string, Landmark> landmarks_;
  std::map<std::string, Landmark> measure_landmarks_;  // faces renumbered into F_
  std::map<std::string, Vec3> landmark_rest_;          // landmark positions on the input
  std::vector<LanteriMeasure> measures_;
  std::vector<std::string> warnings_, notes_;

  StyleParams params_;
  std::vector<double> border_smoothing_;   // per smoothing border, NaN = global
  std::vector<double> region_planarize_;   // per region, NaN = global
  std::vector<int> input_label_;           // per region, the input label it came from
  std::vector<std::string> region_names_;  // per region, its plane name ("" unnamed)
  bool solve_dirty_ = true, weights_dirty_ = true, transforms_dirty_ = true;
  int dirty_border_ = -1;  // the one border whose smoothing changed, or -1 for all
  bool many_borders_dirty_ = false;

  std::vector<float> field_;
  BlendWeights blend_weights_;
  std::vector<Affine> transforms_;
  std::vector<Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>> residuals_;  // per region
  MatrixX3f out_;
  SolveReport last_solve_;
  UpdateTimings timings_;
  int last_domains_ = 0;
  bool last_solved_ = false;
  bool settled_ = true;
};

// One-off: stylize with the given parameters and return the positions.
MatrixX3d stylize(const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& labels,
                  const StyleParams& params, const std::map<std::string, Landmark>& landmarks = {});

}  // namespace lanteri
