// `lanteri`: the batch front end. Segment a mesh into sculptor's planes, or stylize it.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "abstraction/abstraction.h"
#include "checked_io.h"
#include "cli_common.h"
#include "mesh/builtin.h"
#include "mesh/mesh.h"
#include "regions/template_fit.h"
#include "regions/vsa.h"
#include "report.h"
#include "stylizer.h"

using json = nlohmann::json;
using namespace lanteri;
using namespace lanteri::cli;

namespace {

const char* kMainHelp = R"(lanteri - sculptural stylization of 3D head scans

usage: lanteri COMMAND [options]

commands:
  segment   split a mesh into sculptor's planes (face template or VSA) and write the regions
  stylize   exaggerate the planes of a mesh and write the stylized mesh
  measure   eye-socket depth, Lanteri measurements, and what a stylization changed
  presets   list the built-in looks (`--preset NAME` of stylize); --json for JSON
  help      this text; `lanteri COMMAND --help` documents a command

INPUT is a mesh file (OBJ, PLY, STL, OFF) or `builtin:head[:N]`, a procedural bust the
program makes itself (N = icosphere subdivisions, 3..8, default 6: about 36k vertices).
Errors exit with 2 (usage), 3 (bad input) or 4 (internal) and one line on stderr.
)";

const char* kSegmentHelp = R"(usage: lanteri segment INPUT -o OUT.ply [options]

Segments INPUT into sculptor's planes and builds the abstracted mesh (anchors on the region
borders, each region triangulated in its plane). `--method template` fits the planes-of-the-head
face template to the scan (32 named planes, the rest of the head outside, and 15 landmarks);
`--method vsa` cuts any mesh into K regions by geometry (Variational Shape Approximation).

options:
  -o, --output OUT.ply     mesh with a per-face int property `region` (required)
  --method M               template (faces) or vsa (any mesh; the default)
  --up AXIS                template: the scan's up axis, x y z -x -y -z (default z)
  --forward AXIS           template: where the face looks (default -y)
  --landmarks FILE.json    template: {"nose_tip": [x, y, z], ...}; three or more align the
                           template from them, and each one holds the fit
  --landmarks-out FILE.json  template: the 15 landmarks found, {"nose_tip": [x, y, z], ...}
  --regions K              vsa: number of regions (default 24, suits a bust)
  --seed S                 vsa: seed for the first seed face (default 0)
  --labels-out FILE.json   {"labels", "regions", "anchors", "coarse_triangles", "adjacency"}
                           (template: also "region_names", "landmarks", "fit")
  --json                   print one JSON summary on stdout (template: with "landmarks", "fit")
  -h, --help               this text
)";

const char* kStylizeHelp = R"(usage: lanteri stylize INPUT -o OUT [options]

Stylizes INPUT (same vertices in the same order, same faces): exaggerates the angles between
its regions, optionally flattens them, and keeps Lanteri's caliper measurements.

options:
  -o, --output OUT         .ply or .obj (required, unless --report gives DIR/stylized.ply)
  --labels FILE.json       region labels ({"labels": [...]} as written by segment)
  --method M               segment here instead: template (the face template; its landmarks
                           feed the Lanteri constraints) or vsa (default when --labels is absent)
  --up AXIS, --forward AXIS  template: the scan's axes (default z, -y)
  --regions K              VSA regions (default 24)
  --seed S                 VSA seed (default 0)
  --exaggeration X         lambda_d, dihedral exaggeration, 0 <= X < 3 (default 1.0)
  --planarize MU           mu, flattening of each region toward its plane, 0..1 (default 0)
  --smoothing S            width of the blend across borders: 0 sharp, 1 default, 2 twice as
                           wide (up to about 2.4 on 30k vertices, 1.3 on 375k)
  --landmarks FILE.json    {"nose_tip": [x, y, z], ...} in mesh coordinates (with --method
                           template they also guide the fit; the template finds the others)
  --no-lanteri             turn the Lanteri constraints off
  --preset NAME            a built-in look (`lanteri presets` lists them); flags win
  --params FILE.json       a saved look: every global, per-border and per-region control
                           (flags given on the command line win; not with --preset)
  --save-params FILE.json  write the look used, to re-apply to other scans
  --report DIR             write DIR/report.html and report.json: before/after pictures
                           (Blender, where installed) and measurements (see `lanteri measure`)
  --report-size PX         picture size in the report (default 800)
  --json                   print one JSON summary on stdout
  -h, --help               this text
)";

const char* kPresetsHelp = R"(usage: lanteri presets [--json]

Lists the built-in looks with a one-line description; --json prints each whole look (every
control), in the format of --params / --save-params.
)";

struct Args {
  std::string command, input, output, labels_in, labels_out, landmarks, params_in, params_out;
  std::string preset;
  std::string method = "vsa";
  std::string up = "z", forward = "-y", landmarks_out;
  int regions = 24;
  unsigned seed = 0;
  bool json = false, help = false, no_lanteri = false;
  std::map<std::string, double> numbers;  // explicit --exaggeration etc.
  std::string report_dir, command_line;
  int report_size = 800;
};

double parse_number(const std::string& flag, const std::string& text) {
  try {
    size_t used = 0;
    const double x = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(x)) throw std::invalid_argument(text);
    return x;
  } catch (const std::exception&) {
    throw UsageError(flag + " needs a number, got '" + text + "'");
  }
}

Args parse(int argc, char** argv) {
  Args a;
  if (argc < 2) throw UsageError("no command given; try `lanteri --help`");
  a.command = argv[1];
  if (a.command == "-h" || a.command == "--help" || a.command == "help") {
    a.help = true;
    return a;
  }
  if (a.command != "segment" && a.command != "stylize" && a.command != "presets")
    throw UsageError("unknown command '" + a.command + "'; try `lanteri --help`");
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help")
      a.help = true;
    else if (arg == "-o" || arg == "--output")
      a.output = value();
    else if (arg == "--method")
      a.method = value();
    else if (arg == "--regions")
      a.regions = int(cli::parse_whole_number(arg, value(), 0, INT32_MAX));
    else if (arg == "--seed")
      a.seed = unsigned(cli::parse_whole_number(arg, value(), 0, UINT32_MAX));
    else if (arg == "--labels-out" && a.command == "segment")
      a.labels_out = value();
    else if (arg == "--labels" && a.command == "stylize")
      a.labels_in = value();
    else if (arg == "--landmarks")
      a.landmarks = value();
    else if (arg == "--landmarks-out" && a.command == "segment")
      a.landmarks_out = value();
    else if (arg == "--up")
      a.up = value();
    else if (arg == "--forward")
      a.forward = value();
    else if (arg == "--params" && a.command == "stylize")
      a.params_in = value();
    else if (arg == "--preset" && a.command == "stylize")
      a.preset = value();
    else if (arg == "--save-params" && a.command == "stylize")
      a.params_out = value();
    else if (arg == "--report" && a.command == "stylize")
      a.report_dir = value();
    else if (arg == "--report-size" && a.command == "stylize")
      a.report_size = int(parse_number(arg, value()));
    else if (arg == "--no-lanteri" && a.command == "stylize")
      a.no_lanteri = true;
    else if ((arg == "--exaggeration" || arg == "--planarize" || arg == "--smoothing") &&
             a.command == "stylize")
      a.numbers[arg.substr(2)] = parse_number(arg, value());
    else if (arg == "--json")
      a.json = true;
    else if (!arg.empty() && arg[0] == '-')
      throw UsageError("unknown option " + arg + " for " + a.command + "; try `lanteri " +
                       a.command + " --help`");
    else if (a.input.empty())
      a.input = arg;
    else
      throw UsageError("unexpected argument '" + arg + "'");
  }
  if (a.command == "presets" && !a.input.empty())
    throw UsageError("presets takes no INPUT; try `lanteri presets --help`");
  if (a.help || a.command == "presets") return a;
  for (int i = 0; i < argc; ++i) a.command_line += (i ? " " : "") + std::string(argv[i]);
  if (a.report_size < 64 || a.report_size > 4096)
    throw UsageError("--report-size takes 64 to 4096 pixels");
  if (!a.preset.empty() && !a.params_in.empty())
    throw UsageError("--preset and --params both give a look: use one");
  if (a.input.empty()) throw UsageError("no INPUT mesh given");
  if (a.output.empty() && !a.report_dir.empty()) a.output = report_mesh_path(a.report_dir);
  if (a.output.empty()) throw UsageError("no output given: add -o OUT.ply");
  if (a.method != "vsa" && a.method != "template")
    throw UsageError("--method must be template or vsa (got '" + a.method + "')");
  if (a.method != "template" && a.command == "segment" &&
      !(a.landmarks.empty() && a.landmarks_out.empty()))
    throw UsageError("--landmarks and --landmarks-out need --method template");
  return a;
}

struct Loaded {
  TriangleMesh mesh;
  std::map<std::string, int> builtin_landmarks;
};

Loaded load_input(const std::string& input) {
  Loaded l;
  if (input.rfind("builtin:head", 0) == 0) {
    int subdivisions = 6;
    if (input.size() > 12) {
      if (input[12] != ':') throw UsageError("builtin input is builtin:head or builtin:head:N");
      subdivisions = int(cli::parse_whole_number("builtin:head:N", input.substr(13), 0, 99));
      if (subdivisions < kBuiltinHeadMinSubdivisions || subdivisions > kBuiltinHeadMaxSubdivisions)
        throw UsageError("builtin:head:N takes N from " +
                         std::to_string(kBuiltinHeadMinSubdivisions) + " to " +
                         std::to_string(kBuiltinHeadMaxSubdivisions));
    }
    BuiltinHead h = builtin_head(subdivisions);
    l.mesh.V = h.V;
    l.mesh.F = h.F;
    l.mesh.polygon_count = int(h.F.rows());
    l.builtin_landmarks = h.landmarks;
    return l;
  }
  l.mesh = load_mesh(input);
  return l;
}

// {"nose_tip": [x, y, z], ...} -> points, names checked.
std::map<std::string, Vec3> read_landmark_points(const std::string& path) {
  const json j = read_json(path);
  if (!j.is_object()) throw InputError("'" + path + "' must map landmark names to [x, y, z]");
  std::map<std::string, Vec3> out;
  const auto& known = landmark_names();
  for (const auto& [name, value] : j.items()) {
    if (std::find(known.begin(), known.end(), name) == known.end())
      throw InputError("unknown landmark '" + name + "' in '" + path + "'");
    if (!value.is_array() || value.size() != 3 || !value[0].is_number() || !value[1].is_number() ||
        !value[2].is_number())
      throw InputError("landmark '" + name + "' must be [x, y, z]");
    out[name] = Vec3(value[0].get<double>(), value[1].get<double>(), value[2].get<double>());
  }
  return out;
}

// The face template fit, with progress lines on stderr.
TemplateFitResult run_template(const Args& a, const TriangleMesh& m, const SurfaceTopology& topo) {
  TemplateFitOptions options;
  options.up = parse_axis(a.up);
  options.forward = parse_axis(a.forward);
  if (!a.landmarks.empty()) options.landmarks = read_landmark_points(a.landmarks);
  int last = -10;
  auto progress = [&](double fraction, const std::string& stage) {
    const int percent = int(100 * fraction);
    if (percent / 10 != last / 10) std::cerr << "lanteri: " << percent << "% " << stage << '\n';
    last = percent;
    return true;
  };
  return fit_face_template(m.V, m.F, topo, options, progress);
}

json landmarks_json(const std::vector<FoundLandmark>& landmarks) {
  json j = json::object();
  for (const auto& l : landmarks) j[l.name] = {l.position[0], l.position[1], l.position[2]};
  return j;
}

json fit_json(const FitQuality& q) {
  return {{"rms", q.rms},
          {"p95", q.p95},
          {"head_height", q.head_height},
          {"rms_relative", q.rms_relative},
          {"p95_relative", q.p95_relative},
          {"coverage", q.coverage},
          {"bending", q.bending},
          {"warnings", q.warnings}};
}

void write_json(const std::string& path, const json& j) {
  cli::write_text_file(path, j.dump() + '\n');
}

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The input file, if it is one (builtin inputs are not files).
std::string input_file(const Args& a) {
  return a.input.rfind("builtin:", 0) == 0 ? std::string() : a.input;
}

int run_segment(const Args& a) {
  cli::check_outputs(
      {{"input", input_file(a)}, {"--landmarks", a.landmarks}},
      {{"-o", a.output}, {"--labels-out", a.labels_out}, {"--landmarks-out", a.landmarks_out}});
  json seconds;
  auto t_total = Clock::now();
  auto t = Clock::now();
  Loaded in = load_input(a.input);
  const auto& m = in.mesh;
  seconds["load"] = since(t);
  t = Clock::now();
  SurfaceTopology topo(m.F, int(m.V.rows()));
  const MeshReport report = analyze_mesh(m.V, m.F, topo);
  seconds["topology"] = since(t);
  t = Clock::now();
  std::vector<int> labels;
  VsaResult vsa;
  TemplateFitResult fit;
  const bool from_template = a.method == "template";
  if (from_template) {
    fit = run_template(a, m, topo);
    labels = fit.labels;
    seconds["template"] = since(t);
  } else {
    VsaOptions options;
    options.regions = a.regions;
    options.seed = a.seed;
    vsa = segment_vsa(m.V, m.F, topo, options);
    labels = vsa.labels;
    seconds["vsa"] = since(t);
  }
  t = Clock::now();
  AbstractionOptions abstraction_options;
  abstraction_options.label_names = fit.region_names;  // the template's planes name its folds
  const Abstraction abs = build_abstraction(m.V, m.F, topo, labels, abstraction_options);
  seconds["abstraction"] = since(t);
  t = Clock::now();
  save_mesh(a.output, m.V, m.F, &abs.graph.labels);
  if (!a.labels_out.empty()) {
    json j;
    j["labels"] = abs.graph.labels;
    j["regions"] = abs.graph.region_count;
    json anchors = json::array(), tris = json::array(), adjacency = json::array();
    for (Eigen::Index i = 0; i < abs.anchor_position.rows(); ++i)
      anchors.push_back(
          {abs.anchor_position(i, 0), abs.anchor_position(i, 1), abs.anchor_position(i, 2)});
    for (const auto& tr : abs.triangles) tris.push_back({tr[0], tr[1], tr[2]});
    for (const auto& p : abs.graph.adjacency) adjacency.push_back({p.i, p.j, p.length});
    j["anchors"] = anchors;
    j["coarse_triangles"] = tris;
    j["adjacency"] = adjacency;
    if (from_template) {
      // Per region of the labels written (a plane split in patches names each of them).
      std::vector<std::string> names;
      for (int l : region_sources(abs.graph, fit.labels))
        names.push_back(l >= 0 ? fit.region_names[size_t(l)] : "");
      j["region_names"] = names;
      j["landmarks"] = landmarks_json(fit.landmarks);
      j["fit"] = fit_json(fit.fit);
    }
    write_json(a.labels_out, j);
  }
  if (!a.landmarks_out.empty()) write_json(a.landmarks_out, landmarks_json(fit.landmarks));
  seconds["write"] = since(t);
  seconds["total"] = since(t_total);
  std::vector<std::string> warnings = report.warnings();
  warnings.insert(warnings.end(), fit.fit.warnings.begin(), fit.fit.warnings.end());
  warnings.insert(warnings.end(), abs.warnings.begin(), abs.warnings.end());
  if (!abs.fold_warning.empty()) warnings.push_back(abs.fold_warning);  // coarse_triangles
  if (a.json) {
    json j;
    j["vertices"] = m.V.rows();
    j["faces"] = m.F.rows();
    j["regions"] = abs.graph.region_count;
    j["anchors"] = abs.anchor_vertex.size();
    if (from_template) {
      j["method"] = "template";
      j["landmarks"] = landmarks_json(fit.landmarks);
      j["fit"] = fit_json(fit.fit);
    } else {
      j["method"] = "vsa";
      j["vsa_iterations"] = vsa.iterations;
    }
    j["seconds"] = seconds;
    j["warnings"] = warnings;
    j["notes"] = report.notes();
    std::cout << j.dump() << '\n';
  } else {
    for (const auto& w : warnings) std::cerr << "warning: " << w << '\n';
    for (const auto& n : report.notes()) std::cerr << "note: " << n << '\n';
    std::printf("%lld vertices, %lld faces -> %d regions, %zu anchors in %.3f s; wrote %s\n",
                (long long)m.V.rows(), (long long)m.F.rows(), abs.graph.region_count,
                abs.anchor_vertex.size(), seconds["total"].get<double>(), a.output.c_str());
  }
  return 0;
}

// The look to stylize with: a preset or a look file, then the flags given on the command line.
Look look_from_args(const Args& a) {
  Look look = !a.preset.empty()      ? preset(a.preset)
              : !a.params_in.empty() ? load_look_file(a.params_in)
                                     : Look{};
  for (const auto& [name, value] : a.numbers) set_style_param(look.globals, name, value);
  if (a.no_lanteri) look.globals.coarse.lanteri = false;
  if (!a.numbers.empty() || a.no_lanteri) look.description.clear();  // no longer that look
  validate(look.globals);
  return look;
}

int run_presets(const Args& a) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& name : preset_names())
    if (a.json)
      j[name] = nlohmann::ordered_json::parse(look_to_json(preset(name)));
    else
      std::printf("%-14s %s\n", name.c_str(), preset(name).description.c_str());
  if (a.json) std::cout << j.dump() << '\n';
  return 0;
}

// The look's name on the report: the preset or look file, and whether flags changed it.
std::string report_look_name(const Args& a) {
  const std::string base = !a.preset.empty()      ? a.preset
                           : !a.params_in.empty() ? a.params_in
                                                  : std::string("default");
  const bool adjusted = !a.numbers.empty() || a.no_lanteri;
  return base + (adjusted ? " + flags" : "");
}

int run_stylize(const Args& a) {
  cli::check_outputs({{"input", input_file(a)},
                      {"--labels", a.labels_in},
                      {"--landmarks", a.landmarks},
                      {"--params", a.params_in}},
                     {{"-o", a.output}, {"--save-params", a.params_out}});
  const Look look = look_from_args(a);  // a bad look fails before any work
  json seconds;
  auto t_total = Clock::now();
  auto t = Clock::now();
  Loaded in = load_input(a.input);
  const auto& m = in.mesh;
  seconds["load"] = since(t);
  t = Clock::now();
  std::vector<int> labels;
  std::vector<FoundLandmark> found;
  std::vector<std::string> fit_warnings;
  std::vector<std::string> region_names;  // the template's planes, per label
  if (!a.labels_in.empty()) {
    labels = read_labels(a.labels_in, int(m.F.rows()));
    region_names = read_region_names(a.labels_in);
  } else if (a.method == "template") {
    SurfaceTopology topo(m.F, int(m.V.rows()));
    TemplateFitResult fit = run_template(a, m, topo);
    labels = fit.labels;
    region_names = fit.region_names;
    found = fit.landmarks;
    fit_warnings = fit.fit.warnings;
  } else {
    SurfaceTopology topo(m.F, int(m.V.rows()));
    VsaOptions options;
    options.regions = a.regions;
    options.seed = a.seed;
    labels = segment_vsa(m.V, m.F, topo, options).labels;
  }
  seconds["segment"] = since(t);
  // Landmarks: a file, or the builtin head's own.
  std::map<std::string, Landmark> landmarks;
  for (const auto& [name, v] : in.builtin_landmarks)
    landmarks[name] = Landmark{name, v, -1, Vec3::Zero()};
  if (!found.empty()) {
    // The template's landmarks (the user's own where given: the fit kept them).
    landmarks.clear();
    for (const auto& l : found) landmarks[l.name] = Landmark{l.name, -1, l.face, l.barycentric};
  } else if (!a.landmarks.empty()) {
    landmarks = read_landmarks(a.landmarks, m.V, m.F);
  }

  t = Clock::now();
  AbstractionOptions abstraction_options;
  abstraction_options.label_names = region_names;
  Stylizer stylizer(m.V, m.F, labels, landmarks, abstraction_options);
  seconds["setup"] = since(t);
  stylizer.set_region_names(region_names);  // looks may name the template's planes
  if (const int skipped = stylizer.apply_look(look))
    fit_warnings.push_back(std::to_string(skipped) +
                           " of the look's entries name face-template planes this mesh does not "
                           "have (segment it with --method template to use them); they were "
                           "skipped");
  t = Clock::now();
  const MatrixX3f& out = stylizer.update();
  seconds["update"] = since(t);
  const auto& timings = stylizer.last_timings();
  seconds["solve"] = timings.solve;
  seconds["weights"] = timings.weights;
  seconds["blend"] = timings.blend;
  t = Clock::now();
  const MatrixX3d out_d = out.cast<double>();
  save_mesh(a.output, out_d, m.F, nullptr);
  if (!a.params_out.empty()) {
    cli::write_text_file(a.params_out, look_to_json(look));
  }
  seconds["write"] = since(t);
  seconds["total"] = since(t_total);
  const SolveReport& solve = stylizer.last_solve();
  json measures = json::object();
  const auto changes = stylizer.measure_changes(out_d);
  for (size_t i = 0; i < changes.size(); ++i) measures[stylizer.measures()[i].label()] = changes[i];
  if (!a.report_dir.empty())
    write_report({a.report_dir,
                  a.input,
                  report_look_name(a),
                  look.description,
                  a.command_line,
                  a.report_size,
                  &m.V,
                  &out_d,
                  &m.F,
                  &labels,
                  &landmarks,
                  json::parse(look_to_json(look)),
                  {{"vertices", m.V.rows()},
                   {"regions", stylizer.abstraction().graph.region_count},
                   {"anchors", stylizer.abstraction().anchor_vertex.size()},
                   {"solver_iterations", solve.iterations}},
                  seconds});
  if (a.json) {
    json j;
    j["vertices"] = m.V.rows();
    j["faces"] = m.F.rows();
    j["regions"] = stylizer.abstraction().graph.region_count;
    j["anchors"] = stylizer.abstraction().anchor_vertex.size();
    j["solver"] = {{"iterations", solve.iterations},
                   {"converged", solve.converged},
                   {"terms", solve.terms},
                   {"total", solve.total}};
    j["lanteri_changes"] = measures;
    j["seconds"] = seconds;
    std::vector<std::string> warnings = fit_warnings;
    for (const auto& w : stylizer.warnings()) warnings.push_back(w);
    j["warnings"] = warnings;
    j["notes"] = stylizer.notes();
    if (!found.empty()) j["landmarks"] = landmarks_json(found);
    std::cout << j.dump() << '\n';
  } else {
    for (const auto& w : fit_warnings) std::cerr << "warning: " << w << '\n';
    for (const auto& w : stylizer.warnings()) std::cerr << "warning: " << w << '\n';
    for (const auto& n : stylizer.notes()) std::cerr << "note: " << n << '\n';
    std::printf("%lld vertices, %d regions, %zu anchors\n", (long long)m.V.rows(),
                stylizer.abstraction().graph.region_count,
                stylizer.abstraction().anchor_vertex.size());
    std::printf("solve: %d iterations (%s), energy %.6g\n", solve.iterations,
                solve.converged ? "converged" : "not converged", solve.total);
    for (const auto& [name, value] : solve.terms)
      std::printf("  %-10s %.6g\n", name.c_str(), value);
    for (const auto& [name, value] : measures.items())
      std::printf("  lanteri %-40s changed %.3f %%\n", name.c_str(), 100 * value.get<double>());
    std::printf(
        "seconds: segment %.3f, setup %.3f, update %.4f (solve %.4f, weights %.4f, blend %.4f), "
        "total %.3f\n",
        seconds["segment"].get<double>(), seconds["setup"].get<double>(),
        seconds["update"].get<double>(), timings.solve, timings.weights, timings.blend,
        seconds["total"].get<double>());
    std::printf("wrote %s\n", a.output.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 2 && std::string(argv[1]) == "measure") return run_measure(argc, argv);
    const Args a = parse(argc, argv);
    if (a.help) {
      std::cout << (a.command == "segment"   ? kSegmentHelp
                    : a.command == "stylize" ? kStylizeHelp
                    : a.command == "presets" ? kPresetsHelp
                                             : kMainHelp);
      return 0;
    }
    const int code = a.command == "presets"   ? run_presets(a)
                     : a.command == "segment" ? run_segment(a)
                                              : run_stylize(a);
    std::cout.flush();
    if (std::fflush(stdout) != 0 || !std::cout) {  // e.g. --json into a full disk
      std::cerr << "lanteri: writing to standard output failed\n";
      return kInput;
    }
    return code;
  } catch (const UsageError& e) {
    std::cerr << "lanteri: " << e.what() << '\n';
    return kUsage;
  } catch (const InputError& e) {
    std::cerr << "lanteri: " << e.what() << '\n';
    return kInput;
  } catch (const json::exception& e) {  // every JSON the CLI reads is the user's
    std::cerr << "lanteri: a JSON input holds a value of the wrong type or shape: " << e.what()
              << '\n';
    return kInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "lanteri: out of memory: the mesh is too large for this machine\n";
    return kInternal;
  } catch (const std::exception& e) {
    std::cerr << "lanteri: internal error: " << e.what() << '\n';
    return kInternal;
  }
}
