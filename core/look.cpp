#include "look.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <fstream>
#include <sstream>

#include "look_json.h"
#include "mesh/mesh.h"
#include "regions/face_template.h"

namespace lanteri {

namespace detail {
extern const char* const kPresetsJson;  // generated from looks/presets.json (CMake)
}

namespace {

using json = nlohmann::ordered_json;

std::string number_text(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

Control number(const char* name, const char* symbol, const char* label, const char* tooltip,
               double default_value, double min, double max, bool max_open = false) {
  Control c{name, symbol, label, tooltip};
  c.default_value = default_value;
  c.min = min;
  c.max = max;
  c.max_open = max_open;
  return c;
}

// Defaults are read from StyleParams{} (CoarseWeights{}), so the structs stay their one home.
std::vector<Control> make_global_controls() {
  const StyleParams d;
  const CoarseWeights& w = d.coarse;
  std::vector<Control> c = {
      number("exaggeration", "λd", "Exaggeration",
             "Pushes neighbouring planes apart so the forms read sharper (λd)", w.exaggeration, 0,
             3, true),
      number("planarity", "λf", "Plane Flatness",
             "Keeps each plane flat while the planes turn (λf)", w.planarity, 0, 100),
      number("area", "λa", "Keep Area",
             "Keeps each plane from growing or shrinking as it turns (λa)", w.area, 0, 1000),
      number("edge", "λe", "Keep Edges",
             "Keeps the borders between planes from stretching or shrinking (λe)", w.edge, 0, 1000),
      number("vertex", "λv", "Stiffness",
             "Holds the corners of the planes near the scan; lower lets the forms move further "
             "(λv)",
             w.vertex, 0.01, 10000),
      number("normal", "λn", "Keep Facing",
             "Keeps each plane facing roughly the way it faced on the scan (λn)", w.normal, 0,
             1000),
      number("lanteri_weight", "×λv in E_Lanteri", "Proportion Strength",
             "How firmly the nine caliper measurements of the head are held, as a multiple of "
             "the stiffness (×λv in E_Lanteri)",
             w.lanteri_weight, 0, 1000),
      number("planarize", "μ", "Flatten",
             "Flattens each region toward its plane, from the scan (0) to cut planes (1) (μ)",
             d.planarize, 0, 1),
      number("smoothing", "s", "Smoothing",
             "Softens the creases between planes: 0 sharp, 1 default, 2 twice as wide (s)",
             d.smoothing, 0, 3),
  };
  Control lanteri{"lanteri", "E_Lanteri", "Keep Proportions",
                  "Keeps Lanteri's nine caliper measurements of the head while the planes move "
                  "(E_Lanteri)"};
  lanteri.is_bool = true;
  lanteri.default_value = w.lanteri ? 1 : 0;
  lanteri.max = 1;
  c.push_back(lanteri);
  return c;
}

// Where each numeric global lives in StyleParams.
double* field(StyleParams& p, const std::string& name) {
  auto& w = p.coarse;
  const std::pair<const char*, double*> fields[] = {{"exaggeration", &w.exaggeration},
                                                    {"planarity", &w.planarity},
                                                    {"area", &w.area},
                                                    {"edge", &w.edge},
                                                    {"vertex", &w.vertex},
                                                    {"normal", &w.normal},
                                                    {"lanteri_weight", &w.lanteri_weight},
                                                    {"planarize", &p.planarize},
                                                    {"smoothing", &p.smoothing}};
  for (const auto& [key, f] : fields)
    if (name == key) return f;
  return nullptr;
}

[[noreturn]] void fail(const std::string& message) { throw InputError(message); }

void check_value(const Control& c, double x, const std::string& where) {
  if (!std::isfinite(x))
    fail(where + " must be a finite number, got " + number_text(x) + " (" + c.label + " slider)");
  if (!c.allows(x))
    fail(where + " must be in " + c.range_text() + ", got " + number_text(x) + " (" + c.label +
         " slider)");
}

const Control& control_in(const std::vector<Control>& table, const std::string& name) {
  for (const auto& c : table)
    if (c.name == name) return c;
  throw std::logic_error("no control " + name);
}

// What a JSON value is, for "got ..." in messages.
std::string describe(const json& v) {
  if (v.is_string()) return "the string " + v.dump();
  if (v.is_array()) return "a list";
  if (v.is_object()) return "an object";
  return v.dump();
}

std::string unknown_key(const std::string& what, const std::string& key,
                        const std::vector<std::string>& known) {
  const std::string near = closest_name(key, known);
  if (!near.empty()) return what + " \"" + key + "\": did you mean \"" + near + "\"?";
  std::string list;
  for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
  return what + " \"" + key + "\" (known: " + list + ")";
}

void check_keys(const json& object, const std::vector<std::string>& known,
                const std::string& what) {
  for (const auto& [key, value] : object.items())
    if (std::find(known.begin(), known.end(), key) == known.end())
      fail(unknown_key(what, key, known));
}

double number_of(const json& v, const Control& c, const std::string& where) {
  if (!v.is_number())
    fail(where + " must be a number, got " + describe(v) + " (" + c.label + " slider)");
  const double x = v.get<double>();
  check_value(c, x, where);
  return x;
}

// null = unset (follow the global value).
std::optional<double> optional_number(const json& entry, const Control& c,
                                      const std::string& where) {
  if (!entry.contains(c.name) || entry[c.name].is_null()) return std::nullopt;
  return number_of(entry[c.name], c, where + "." + c.name);
}

int region_id(const json& v, int lowest, const std::string& where) {
  if (!v.is_number_integer() || v.get<double>() < lowest || v.get<double>() > INT_MAX)
    fail(where + " must be a region id (a whole number from " + std::to_string(lowest) + "), got " +
         describe(v));
  return v.get<int>();
}

// A region given by its face-template plane name; unknown names fail with a "did you mean".
std::string plane_name(const json& v, const std::string& where) {
  const auto& planes = face_template().planes;
  const std::string name = v.get<std::string>();
  if (std::find(planes.begin(), planes.end(), name) == planes.end())
    fail(unknown_key(where + ": the face template has no plane", name, planes));
  return name;
}

const json& list_of(const json& j, const char* key) {
  static const json empty = json::array();
  if (!j.contains(key) || j[key].is_null()) return empty;
  if (!j[key].is_array()) fail(std::string(key) + " must be a list, got " + describe(j[key]));
  return j[key];
}

std::vector<std::string> names_of(const std::vector<Control>& table) {
  std::vector<std::string> out;
  for (const auto& c : table) out.push_back(c.name);
  return out;
}

void read_globals(const json& j, StyleParams& p) {
  for (const auto& c : global_controls()) {
    if (!j.contains(c.name)) continue;
    const json& v = j[c.name];
    if (c.is_bool) {
      if (!v.is_boolean())
        fail(c.name + " must be true or false, got " + describe(v) + " (" + c.label + ")");
      p.coarse.lanteri = v.get<bool>();
    } else {
      *field(p, c.name) = number_of(v, c, c.name);
    }
  }
}

BorderLook read_border(const json& b, const std::string& where) {
  if (!b.is_object()) fail(where + " must be an object, got " + describe(b));
  auto known = names_of(border_controls());
  known.insert(known.begin(), "regions");
  check_keys(b, known, where + ": unknown key");
  if (!b.contains("regions") || !b["regions"].is_array() || b["regions"].size() != 2)
    fail(where + " needs \"regions\": [i, j]");
  BorderLook out;
  const json& i = b["regions"][0];
  const json& j = b["regions"][1];
  if (i.is_string() || j.is_string()) {
    if (!i.is_string() || !j.is_string())
      fail(where + ".regions must be two region ids or two plane names, got " + describe(i) +
           " and " + describe(j));
    out.plane_i = plane_name(i, where + ".regions[0]");
    out.plane_j = plane_name(j, where + ".regions[1]");
  } else {
    out.i = region_id(i, 0, where + ".regions[0]");
    out.j = region_id(j, -1, where + ".regions[1]");
  }
  out.exaggeration = optional_number(b, control_in(border_controls(), "exaggeration"), where);
  out.smoothing = optional_number(b, control_in(border_controls(), "smoothing"), where);
  return out;
}

RegionLook read_region(const json& r, const std::string& where) {
  if (!r.is_object()) fail(where + " must be an object, got " + describe(r));
  auto known = names_of(region_controls());
  known.insert(known.begin(), "region");
  check_keys(r, known, where + ": unknown key");
  if (!r.contains("region")) fail(where + " needs \"region\": r");
  RegionLook out;
  if (r["region"].is_string())
    out.plane = plane_name(r["region"], where + ".region");
  else
    out.region = region_id(r["region"], 0, where + ".region");
  out.planarize = optional_number(r, control_in(region_controls(), "planarize"), where);
  return out;
}

// Damerau (optimal string alignment) distance: a swap of two letters counts once.
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i)
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

// The presets file, parsed once: name -> look (with its description), in file order.
const json& presets_json() {
  static const json presets = json::parse(detail::kPresetsJson);
  return presets;
}

}  // namespace

std::string Control::range_text() const {
  return "[" + number_text(min) + ", " + number_text(max) + (max_open ? ")" : "]");
}

const std::vector<Control>& global_controls() {
  static const std::vector<Control> table = make_global_controls();
  return table;
}

const std::vector<Control>& border_controls() {
  static const std::vector<Control> table = {
      number("exaggeration", "s_ij", "Border Exaggeration",
             "Scales the exaggeration of this one border: 0 turns it off, 1 follows the "
             "global value, 2 doubles it (s_ij)",
             1.0, 0, 10),
      number("smoothing", "s", "Border Smoothing",
             "Softens the crease along this one border: 0 sharp, 1 default, 2 twice as wide (s)",
             StyleParams{}.smoothing, 0, 3),
  };
  return table;
}

const std::vector<Control>& region_controls() {
  static const std::vector<Control> table = {
      number("planarize", "μ_r", "Region Flatten",
             "Flattens this one region toward its plane, from the scan (0) to a cut plane (1) "
             "(μ_r)",
             StyleParams{}.planarize, 0, 1),
  };
  return table;
}

const Control* find_global_control(const std::string& name) {
  for (const auto& c : global_controls())
    if (c.name == name) return &c;
  return nullptr;
}

bool set_style_param(StyleParams& p, const std::string& name, double value) {
  double* f = field(p, name);
  if (f) *f = value;
  return f != nullptr;
}

double style_param(const StyleParams& p, const std::string& name) {
  if (name == "lanteri") return p.coarse.lanteri ? 1 : 0;
  double* f = field(const_cast<StyleParams&>(p), name);
  if (!f) fail(unknown_key("unknown control", name, names_of(global_controls())));
  return *f;
}

std::map<std::string, double> style_param_values(const StyleParams& p) {
  std::map<std::string, double> out;
  for (const auto& c : global_controls())
    if (!c.is_bool) out[c.name] = style_param(p, c.name);
  return out;
}

void validate(const StyleParams& p) {
  for (const auto& c : global_controls())
    if (!c.is_bool) check_value(c, style_param(p, c.name), c.name);
}

void validate_border(double exaggeration_scale, double smoothing) {
  if (!std::isnan(exaggeration_scale))
    check_value(border_controls()[0], exaggeration_scale, "border exaggeration");
  if (!std::isnan(smoothing)) check_value(border_controls()[1], smoothing, "border smoothing");
}

void validate_region(double planarize) {
  if (!std::isnan(planarize)) check_value(region_controls()[0], planarize, "region planarize");
}

bool BorderLook::operator==(const BorderLook& o) const {
  return i == o.i && j == o.j && plane_i == o.plane_i && plane_j == o.plane_j &&
         exaggeration == o.exaggeration && smoothing == o.smoothing;
}

bool RegionLook::operator==(const RegionLook& o) const {
  return region == o.region && plane == o.plane && planarize == o.planarize;
}

Look look_from_json(const json& j) {
  if (!j.is_object()) fail("a look must be a JSON object of controls, got " + describe(j));
  auto known = names_of(global_controls());
  for (const char* k : {"borders", "regions", "description"}) known.push_back(k);
  check_keys(j, known, "unknown control");
  Look look;
  read_globals(j, look.globals);
  if (j.contains("description")) {
    if (!j["description"].is_string())
      fail("description must be a string, got " + describe(j["description"]));
    look.description = j["description"].get<std::string>();
  }
  const json& borders = list_of(j, "borders");
  for (size_t k = 0; k < borders.size(); ++k)
    look.borders.push_back(read_border(borders[k], "borders[" + std::to_string(k) + "]"));
  const json& regions = list_of(j, "regions");
  for (size_t k = 0; k < regions.size(); ++k)
    look.regions.push_back(read_region(regions[k], "regions[" + std::to_string(k) + "]"));
  return look;
}

json look_json(const Look& look) {
  json j = json::object();
  if (!look.description.empty()) j["description"] = look.description;
  for (const auto& c : global_controls())
    if (c.is_bool)
      j[c.name] = look.globals.coarse.lanteri;
    else
      j[c.name] = style_param(look.globals, c.name);
  j["borders"] = json::array();
  for (const auto& b : look.borders) {
    json e = {{"regions", b.plane_i.empty() ? json{b.i, b.j} : json{b.plane_i, b.plane_j}}};
    if (b.exaggeration) e["exaggeration"] = *b.exaggeration;
    if (b.smoothing) e["smoothing"] = *b.smoothing;
    j["borders"].push_back(e);
  }
  j["regions"] = json::array();
  for (const auto& r : look.regions) {
    json e = {{"region", r.plane.empty() ? json(r.region) : json(r.plane)}};
    if (r.planarize) e["planarize"] = *r.planarize;
    j["regions"].push_back(e);
  }
  return j;
}

StyleParams with_globals(StyleParams p, const json& globals) {
  if (!globals.is_object()) fail("the controls must be an object, got " + describe(globals));
  check_keys(globals, names_of(global_controls()), "unknown control");
  read_globals(globals, p);
  return p;
}

Look parse_look(const std::string& json_text) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::exception& e) {  // syntax, or a number too large for a double
    std::string what = e.what();
    const size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    const bool non_finite = json_text.find("NaN") != std::string::npos ||
                            json_text.find("Infinity") != std::string::npos;
    fail("the look is not valid JSON: " + what +
         (non_finite ? " (NaN and Infinity are not numbers a look can hold)" : ""));
  }
  return look_from_json(j);
}

Look load_look_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return parse_look(text.str());
  } catch (const InputError& e) {
    fail("'" + path + "': " + e.what());
  }
}

std::string look_to_json(const Look& look) { return look_json(look).dump(2) + "\n"; }

std::vector<std::string> preset_names() {
  std::vector<std::string> names;
  for (const auto& [name, look] : presets_json().items()) names.push_back(name);
  return names;
}

Look preset(const std::string& name) {
  const json& presets = presets_json();
  if (!presets.contains(name)) {
    const auto names = preset_names();
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    const std::string near = closest_name(name, names);
    fail("unknown preset \"" + name + "\"" +
         (near.empty() ? "" : ": did you mean \"" + near + "\"?") + " (presets: " + list + ")");
  }
  return look_from_json(presets[name]);
}

std::string closest_name(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_d = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    const size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

}  // namespace lanteri
