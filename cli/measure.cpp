// `lanteri measure`: the eye-socket depth measures A-D (paper Section 3.1), the Lanteri
// measurements (Appendix A), and with a reference how a stylization changed the mesh.
#include "measure/measure.h"

#include <cstdio>
#include <iostream>

#include "cli_common.h"

namespace lanteri::cli {

namespace {

const char* kMeasureHelp = R"(usage: lanteri measure INPUT --landmarks LM.json [options]

Measures INPUT: the eye-socket depth measures A-D of the paper's Section 3.1 (an eye-corner
midpoint to a facial plane, divided by the distance between the ear bases), the Lanteri
measurements, and with --labels the angles between adjacent planes and their flatness. With
--reference (the mesh before stylization: same vertices in the same order), also the change of
each, the displacement and the flipped triangles.

options:
  --landmarks FILE.json    {"nose_tip": [x, y, z], ...} or {"nose_tip": {"position": [...]}},
                           in the coordinates of the reference if given, else of INPUT
                           (required; A-D need the eye corners, brow mids, chin tip, nose
                           bridge, mouth corners and ear bases)
  --reference ORIGINAL     the mesh INPUT was made from
  --labels FILE.json       region labels ({"labels": [...]}), one per triangulated face
  --json                   print the measurements as JSON on stdout
  -h, --help               this text
)";

struct MeasureArgs {
  std::string input, landmarks, reference, labels;
  bool json = false, help = false;
};

MeasureArgs parse_measure(int argc, char** argv) {
  MeasureArgs a;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help")
      a.help = true;
    else if (arg == "--landmarks")
      a.landmarks = value();
    else if (arg == "--reference")
      a.reference = value();
    else if (arg == "--labels")
      a.labels = value();
    else if (arg == "--json")
      a.json = true;
    else if (!arg.empty() && arg[0] == '-')
      throw UsageError("unknown option " + arg + " for measure; try `lanteri measure --help`");
    else if (a.input.empty())
      a.input = arg;
    else
      throw UsageError("unexpected argument '" + arg + "'");
  }
  if (a.help) return a;
  if (a.input.empty()) throw UsageError("no INPUT mesh given");
  if (a.landmarks.empty()) throw UsageError("no landmarks given: add --landmarks LM.json");
  return a;
}

std::string percent(double x) {
  char s[32];
  std::snprintf(s, sizeof s, "%+.2f %%", 100 * x);
  return s;
}

void print_text(const json& j) {
  const bool compared = j.contains("change");
  std::printf("eye-socket depth (Section 3.1; sculptures +17..+63 %% over humans):\n");
  for (const auto& [name, value] : j["eye_socket"].items()) {
    if (compared)
      std::printf("  %s  %.4f -> %.4f  %s\n", name.c_str(),
                  j["reference"]["eye_socket"][name].get<double>(), value.get<double>(),
                  percent(j["change"]["eye_socket"].value(name, 0.0)).c_str());
    else
      std::printf("  %s  %.4f\n", name.c_str(), value.get<double>());
  }
  std::printf("Lanteri measurements (Appendix A):\n");
  for (const auto& [name, value] : j["lanteri"].items()) {
    if (compared)
      std::printf("  %-52s changed %.3f %%\n", name.c_str(),
                  100 * j["change"]["lanteri"][name].get<double>());
    else if (value["kind"] == "distance")
      std::printf("  %-52s %.6g\n", name.c_str(), value["value"].get<double>());
    else
      std::printf("  %-52s %s\n", name.c_str(), value["value"].dump().c_str());
  }
  if (j.contains("planes")) {
    const json& p = j["planes"];
    std::printf("planes: %d regions, %d adjacent pairs, mean angle %.2f deg, flatness %.3f %%\n",
                p["regions"].get<int>(), p["adjacent_pairs"].get<int>(),
                p["mean_angle_deg"].get<double>(), 100 * p["flatness_rms"].get<double>());
  }
  if (compared) {
    const json& c = j["change"];
    if (c.contains("planes"))
      std::printf(
          "planes opened by %.3f deg on average (mean |change| %.3f, max %.3f); flatness %.3f %% "
          "-> %.3f %%\n",
          c["planes"]["mean_angle_change_deg"].get<double>(),
          c["planes"]["mean_abs_angle_change_deg"].get<double>(),
          c["planes"]["max_abs_angle_change_deg"].get<double>(),
          100 * c["planes"]["flatness_before"].get<double>(),
          100 * c["planes"]["flatness_after"].get<double>());
    std::printf("displacement: RMS %.3f %%, max %.3f %% of the diagonal\n",
                100 * c["displacement"]["rms"].get<double>(),
                100 * c["displacement"]["max"].get<double>());
    std::printf("flipped triangles: %d (%d of %d well-shaped)\n", c["flipped"]["faces"].get<int>(),
                c["flipped"]["well_shaped"].get<int>(),
                c["flipped"]["well_shaped_faces"].get<int>());
  }
  for (const auto& w : j["warnings"]) std::cerr << "warning: " << w.get<std::string>() << '\n';
}

}  // namespace

int run_measure(int argc, char** argv) {
  const MeasureArgs a = parse_measure(argc, argv);
  if (a.help) {
    std::cout << kMeasureHelp;
    return 0;
  }
  const TriangleMesh mesh = load_mesh(a.input);
  std::optional<TriangleMesh> reference;
  if (!a.reference.empty()) {
    reference = load_mesh(a.reference);
    if (reference->F.rows() != mesh.F.rows() || reference->F != mesh.F)
      throw InputError("'" + a.reference + "' does not have the faces of '" + a.input +
                       "': give the mesh the stylization started from");
  }
  // Landmarks are picked on the original, so they are snapped onto the reference when given.
  const MatrixX3d& picked_on = reference ? reference->V : mesh.V;
  const auto landmarks = read_landmarks(a.landmarks, picked_on, mesh.F);
  std::vector<int> labels;
  if (!a.labels.empty()) labels = read_labels(a.labels, int(mesh.F.rows()));
  const Measurements m = measure(mesh.V, mesh.F, landmarks, reference ? &reference->V : nullptr,
                                 a.labels.empty() ? nullptr : &labels);
  const json j = json::parse(measurements_json(m));
  if (a.json)
    std::cout << j.dump() << '\n';
  else
    print_text(j);
  return 0;
}

}  // namespace lanteri::cli
