// A look: every control the artist has, as one value the CLI, Python and the add-on share
// (`--params` / `--save-params` files, Save Look / Load Look, presets). This file is the one home
// of each control's name, range, label and tooltip; defaults come from `StyleParams{}`.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stylization/coarse_solve.h"

namespace lanteri {

// Every global control. Per-border and per-region values live in the Stylizer (set_border /
// set_region) and in a Look.
struct StyleParams {
  CoarseWeights coarse;    // lambda_d (exaggeration), lambda_f, regularization, Lanteri
  double planarize = 0.0;  // mu in [0, 1]: 1 flattens each region onto its plane
  double smoothing = 1.0;  // s: blend width across borders, 1 = default (~2% of the head size)
};

// One control: how it is spelled, its default, its allowed range and what an artist reads.
struct Control {
  std::string name;     // as looks, Python and the CLI spell it: "exaggeration"
  std::string symbol;   // the paper's symbol: "λd"
  std::string label;    // the add-on's label: "Exaggeration"
  std::string tooltip;  // one sentence in artist's words, ending in the symbol
  bool is_bool = false;
  double default_value = 0.0;  // for a bool, 0 or 1
  double min = 0.0, max = 0.0;
  bool max_open = false;  // the range is [min, max) rather than [min, max]

  bool allows(double x) const { return x >= min && (max_open ? x < max : x <= max); }
  std::string range_text() const;  // "[0, 3)"
};

// The global controls in display order: exaggeration, planarity, area, edge, vertex, normal,
// lanteri_weight, planarize, smoothing, lanteri.
const std::vector<Control>& global_controls();
// Per-border controls (exaggeration = the scale s_ij, smoothing) and per-region (planarize).
const std::vector<Control>& border_controls();
const std::vector<Control>& region_controls();

// A global control by name, or nullptr.
const Control* find_global_control(const std::string& name);

// The global controls by name. set_style_param returns false for an unknown name and does not
// check the range (validate() does).
bool set_style_param(StyleParams& p, const std::string& name, double value);
double style_param(const StyleParams& p, const std::string& name);
std::map<std::string, double> style_param_values(const StyleParams& p);  // numbers only

// Throws InputError naming the control, the value, the range and the label for a value that is
// not finite or out of range ("exaggeration must be in [0, 3), got 7 (Exaggeration slider)").
void validate(const StyleParams& p);
// Per-border / per-region values; NaN means "unset" and is allowed.
void validate_border(double exaggeration_scale, double smoothing);
void validate_region(double planarize);

struct BorderLook {
  int i = 0, j = 0;                    // regions (j = -1: outside, smoothing only)
  std::optional<double> exaggeration;  // s_ij, unset = 1
  std::optional<double> smoothing;     // unset = the global smoothing
  // Or the face template's plane names (both set; then i, j are unused): the border between
  // those planes on a scan the template segmented, whatever its region ids.
  std::string plane_i, plane_j;
  bool operator==(const BorderLook& o) const;
};
struct RegionLook {
  int region = 0;
  std::optional<double> planarize;  // mu_r, unset = the global planarize
  std::string plane;                // or the face template's plane name (then region is unused)
  bool operator==(const RegionLook& o) const;
};

// A whole look, in the JSON format of `lanteri stylize --save-params`:
//   {"exaggeration": 1.0, ..., "lanteri": true, "description": "...",
//    "borders": [{"regions": [i, j], "exaggeration": s_ij, "smoothing": s}],
//    "regions": [{"region": r, "planarize": mu_r}]}
// Missing globals take their defaults; borders and regions not listed follow the globals. A
// region may be named by its face-template plane instead ("regions": ["brow_l",
// "upper_eye_socket_l"], "region": "nose_tip"): such a look carries over between scans the
// template segmented, and on a mesh without those planes its named entries are skipped.
struct Look {
  StyleParams globals;
  std::vector<BorderLook> borders;
  std::vector<RegionLook> regions;
  std::string description;  // optional, one line
};

// Parses and validates a look: types (numbers finite, bools bools, region ids integers), ranges
// and keys (an unknown key gets a "did you mean"). Throws InputError with one sentence.
Look parse_look(const std::string& json_text);
// Reads a look file; errors name the file.
Look load_look_file(const std::string& path);
// Every global (so nothing is lost between the CLI, Python and the add-on), then the lists.
std::string look_to_json(const Look& look);

// Built-in looks, from core/looks/presets.json embedded at build time.
std::vector<std::string> preset_names();
// Throws InputError for an unknown name, with a "did you mean" and the list.
Look preset(const std::string& name);

// The closest of `candidates` to `word` if it is a plausible misspelling of it, else "".
std::string closest_name(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace lanteri
