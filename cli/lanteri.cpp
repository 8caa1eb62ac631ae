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
#include "mesh/builtin.h"
#include "mesh/mesh.h"
#include "regions/vsa.h"
#include "stylizer.h"

using json = nlohmann::json;
using namespace lanteri;
using lanteri::cli::UsageError;

namespace {

constexpr int kUsage = 2, kInput = 3, kInternal = 4;

const char* kMainHelp = R"(lanteri - sculptural stylization of 3D head scans

usage: lanteri COMMAND [options]

commands:
  segment   split a mesh into sculptor's planes (VSA) and write the regions
  stylize   exaggerate the planes of a mesh and write the stylized mesh
  help      this text; `lanteri COMMAND --help` documents a command

INPUT is a mesh file (OBJ, PLY, STL, OFF) or `builtin:head[:N]`, a procedural bust the
program makes itself (N = icosphere subdivisions, 4..8, default 6: about 40k vertices).
Errors exit with 2 (usage), 3 (bad input) or 4 (internal) and one line on stderr.
)";

const char* kSegmentHelp = R"(usage: lanteri segment INPUT -o OUT.ply [options]

Segments INPUT into K regions with Variational Shape Approximation (L2,1 metric) and builds the
abstracted mesh (anchors on the region borders, each region triangulated in its plane).

options:
  -o, --output OUT.ply     mesh with a per-face int property `region` (required)
  --method vsa             segmentation method (only vsa; face templates come later)
  --regions K              number of regions (default 24, suits a bust)
  --seed S                 seed for the first VSA seed face (default 0)
  --labels-out FILE.json   {"labels", "regions", "anchors", "coarse_triangles", "adjacency"}
  --json                   print one JSON summary on stdout
  -h, --help               this text
)";

const char* kStylizeHelp = R"(usage: lanteri stylize INPUT -o OUT [options]

Stylizes INPUT (same vertices in the same order, same faces): exaggerates the angles between
its regions, optionally flattens them, and keeps Lanteri's caliper measurements.

options:
  -o, --output OUT         .ply or .obj (required)
  --labels FILE.json       region labels ({"labels": [...]} as written by segment)
  --method vsa             segment here instead (default when --labels is absent)
  --regions K              VSA regions (default 24)
  --seed S                 VSA seed (default 0)
  --exaggeration X         lambda_d, dihedral exaggeration, 0 <= X < 3 (default 1.0)
  --planarize MU           mu, flattening of each region toward its plane, 0..1 (default 0)
  --smoothing S            width of the blend across borders: 0 sharp, 1 default, 2 twice as
                           wide (up to about 2.4 on 30k vertices, 1.3 on 375k)
  --landmarks FILE.json    {"nose_tip": [x, y, z], ...} in mesh coordinates
  --no-lanteri             turn the Lanteri constraints off
  --params FILE.json       a saved look: every global, per-border and per-region control
                           (flags given on the command line win)
  --save-params FILE.json  write the look used, to re-apply to other scans
  --json                   print one JSON summary on stdout
  -h, --help               this text
)";

struct Args {
  std::string command, input, output, labels_in, labels_out, landmarks, params_in, params_out;
  std::string method = "vsa";
  int regions = 24;
  unsigned seed = 0;
  bool json = false, help = false, no_lanteri = false;
  std::map<std::string, double> numbers;  // explicit --exaggeration etc.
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
  if (a.command != "segment" && a.command != "stylize")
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
    else if (arg == "--landmarks" && a.command == "stylize")
      a.landmarks = value();
    else if (arg == "--params" && a.command == "stylize")
      a.params_in = value();
    else if (arg == "--save-params" && a.command == "stylize")
      a.params_out = value();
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
  if (a.help) return a;
  if (a.input.empty()) throw UsageError("no INPUT mesh given");
  if (a.output.empty()) throw UsageError("no output given: add -o OUT.ply");
  if (a.method != "vsa") throw UsageError("--method must be vsa (got '" + a.method + "')");
  return a;
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open '" + path + "'");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw InputError("'" + path + "' is not valid JSON: " + e.what());
  }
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
      if (subdivisions < 4 || subdivisions > 8)
        throw UsageError("builtin:head:N takes N from 4 to 8");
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

std::vector<int> read_labels(const std::string& path, int faces) {
  const json j = read_json(path);
  const json& list = j.is_array() ? j : j.value("labels", json());
  if (!list.is_array())
    throw InputError("'" + path + "' has no \"labels\" list (one int per face)");
  std::vector<int> labels;
  labels.reserve(list.size());
  for (const auto& x : list) {
    labels.push_back(cli::json_int(x, "'" + path + "': labels", -1, INT32_MAX));
  }
  if (int(labels.size()) != faces)
    throw InputError("'" + path + "' has " + std::to_string(labels.size()) +
                     " labels but the mesh has " + std::to_string(faces) + " (triangulated) faces");
  return labels;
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
  cli::check_outputs({{"input", input_file(a)}},
                     {{"-o", a.output}, {"--labels-out", a.labels_out}});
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
  VsaOptions options;
  options.regions = a.regions;
  options.seed = a.seed;
  const VsaResult vsa = segment_vsa(m.V, m.F, topo, options);
  seconds["vsa"] = since(t);
  t = Clock::now();
  const Abstraction abs = build_abstraction(m.V, m.F, topo, vsa.labels);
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
    cli::write_text_file(a.labels_out, j.dump() + '\n');
  }
  seconds["write"] = since(t);
  seconds["total"] = since(t_total);
  std::vector<std::string> warnings = report.warnings();
  warnings.insert(warnings.end(), abs.warnings.begin(), abs.warnings.end());
  if (a.json) {
    json j;
    j["vertices"] = m.V.rows();
    j["faces"] = m.F.rows();
    j["regions"] = abs.graph.region_count;
    j["anchors"] = abs.anchor_vertex.size();
    j["vsa_iterations"] = vsa.iterations;
    j["seconds"] = seconds;
    j["warnings"] = warnings;
    std::cout << j.dump() << '\n';
  } else {
    for (const auto& w : warnings) std::cerr << "warning: " << w << '\n';
    std::printf("%lld vertices, %lld faces -> %d regions, %zu anchors in %.3f s; wrote %s\n",
                (long long)m.V.rows(), (long long)m.F.rows(), abs.graph.region_count,
                abs.anchor_vertex.size(), seconds["total"].get<double>(), a.output.c_str());
  }
  return 0;
}

// Applies a parameters file to the stylizer (globals, then per-border and per-region values).
void apply_params(const json& j, StyleParams& p) {
  for (const auto& [key, value] : style_param_values(p)) {
    (void)value;
    if (!j.contains(key)) continue;
    if (!j[key].is_number()) throw InputError("params: \"" + key + "\" must be a number");
    set_style_param(p, key, j[key].get<double>());
  }
  if (j.contains("lanteri")) p.coarse.lanteri = j["lanteri"].get<bool>();
}

json params_json(const StyleParams& p, const json& borders, const json& regions) {
  json j = style_param_values(p);
  j["lanteri"] = p.coarse.lanteri;
  j["borders"] = borders;
  j["regions"] = regions;
  return j;
}

int run_stylize(const Args& a) {
  cli::check_outputs({{"input", input_file(a)},
                      {"--labels", a.labels_in},
                      {"--landmarks", a.landmarks},
                      {"--params", a.params_in}},
                     {{"-o", a.output}, {"--save-params", a.params_out}});
  json seconds;
  auto t_total = Clock::now();
  auto t = Clock::now();
  Loaded in = load_input(a.input);
  const auto& m = in.mesh;
  seconds["load"] = since(t);
  t = Clock::now();
  std::vector<int> labels;
  if (!a.labels_in.empty()) {
    labels = read_labels(a.labels_in, int(m.F.rows()));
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
  if (!a.landmarks.empty()) {
    landmarks.clear();
    const json j = read_json(a.landmarks);
    if (!j.is_object())
      throw InputError("'" + a.landmarks + "' must map landmark names to [x, y, z]");
    for (const auto& [name, value] : j.items()) {
      const auto& known = landmark_names();
      if (std::find(known.begin(), known.end(), name) == known.end())
        throw InputError("unknown landmark '" + name + "' in '" + a.landmarks + "'");
      if (!value.is_array() || value.size() != 3)
        throw InputError("landmark '" + name + "' must be [x, y, z]");
      landmarks[name] = landmark_from_point(m.V, m.F, name, Vec3(value[0], value[1], value[2]));
    }
  }
  json params_file = a.params_in.empty() ? json::object() : read_json(a.params_in);
  StyleParams params;
  apply_params(params_file, params);
  if (a.numbers.count("exaggeration")) params.coarse.exaggeration = a.numbers.at("exaggeration");
  if (a.numbers.count("planarize")) params.planarize = a.numbers.at("planarize");
  if (a.numbers.count("smoothing")) params.smoothing = a.numbers.at("smoothing");
  if (a.no_lanteri) params.coarse.lanteri = false;
  if (params.coarse.exaggeration < 0 || params.coarse.exaggeration >= 3)
    throw UsageError("--exaggeration must be in [0, 3)");
  if (params.planarize < 0 || params.planarize > 1)
    throw UsageError("--planarize must be in [0, 1]");

  t = Clock::now();
  Stylizer stylizer(m.V, m.F, labels, landmarks);
  seconds["setup"] = since(t);
  stylizer.set_params(params);
  const json borders = params_file.value("borders", json::array());
  for (const auto& b : borders) {
    if (!b.contains("regions") || b["regions"].size() != 2)
      throw InputError("params: each border needs \"regions\": [i, j]");
    stylizer.set_border(cli::json_int(b["regions"][0], "params: border regions", -1, INT32_MAX),
                        cli::json_int(b["regions"][1], "params: border regions", -1, INT32_MAX),
                        b.value("exaggeration", std::nan("")), b.value("smoothing", std::nan("")));
  }
  const json regions = params_file.value("regions", json::array());
  for (const auto& r : regions)
    stylizer.set_region(cli::json_int(r.at("region"), "params: region ids", 0, INT32_MAX),
                        r.value("planarize", std::nan("")));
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
    cli::write_text_file(a.params_out, params_json(params, borders, regions).dump(2) + '\n');
  }
  seconds["write"] = since(t);
  seconds["total"] = since(t_total);
  const SolveReport& solve = stylizer.last_solve();
  json measures = json::object();
  const auto changes = stylizer.measure_changes(out_d);
  for (size_t i = 0; i < changes.size(); ++i) measures[stylizer.measures()[i].label()] = changes[i];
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
    j["warnings"] = stylizer.warnings();
    std::cout << j.dump() << '\n';
  } else {
    for (const auto& w : stylizer.warnings()) std::cerr << "warning: " << w << '\n';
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
    const Args a = parse(argc, argv);
    if (a.help) {
      std::cout << (a.command == "segment"   ? kSegmentHelp
                    : a.command == "stylize" ? kStylizeHelp
                                             : kMainHelp);
      return 0;
    }
    const int code = a.command == "segment" ? run_segment(a) : run_stylize(a);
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
