// The before/after report of `lanteri stylize --report DIR` (see report.h). The measurements are
// core/measure's; the pictures come from addon/lanteri/blender/render.py run by a headless
// Blender (`blender -b --factory-startup --python render.py -- ...`, Workbench engine).
#include "report.h"

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "measure/measure.h"
#include "mesh/mesh_io.h"

namespace fs = std::filesystem;

namespace lanteri::cli {

namespace {

// Table 1 of the paper (means): eye-socket depth of human scans and of sculptures.
struct Table1Row {
  const char* name;
  double human, sculpture;
};
const Table1Row kTable1[] = {
    {"A", 0.069, 0.112}, {"B", 0.134, 0.177}, {"C", 0.094, 0.131}, {"D", 0.157, 0.193}};
// Table 1's increases from human to sculpture span +17 % (median D) to +63 % (mean A).
constexpr double kSculptedLow = 0.17, kSculptedHigh = 0.63;
constexpr double kLanteriTolerance = 0.01;  // a Lanteri measurement kept within 1 %

// Camera directions (toward the camera, mesh coordinates) of the three views, and up.
struct Views {
  Vec3 front, three_quarter, side, up;
  std::string note;  // how the head's orientation was found
};

Views head_views(const MatrixX3d& V, const MatrixX3i& F,
                 const std::map<std::string, Landmark>& landmarks) {
  std::map<std::string, Vec3> p;
  for (const auto& [name, l] : landmarks) p[name] = landmark_position(V, F, l);
  const Vec3 centre = V.colwise().mean().transpose();
  const bool brows = p.count("brow_mid_l") && p.count("brow_mid_r");
  Views v;
  if (p.count("nose_tip") && p.count("chin_tip") && (brows || p.count("nose_bridge"))) {
    const Vec3 top = brows ? Vec3(0.5 * (p["brow_mid_l"] + p["brow_mid_r"])) : p["nose_bridge"];
    v.up = (top - p["chin_tip"]).normalized();
    const bool ears = p.count("ear_base_l") && p.count("ear_base_r");
    const Vec3 back = ears ? Vec3(0.5 * (p["ear_base_l"] + p["ear_base_r"])) : centre;
    Vec3 forward = p["nose_tip"] - back;
    forward = (forward - forward.dot(v.up) * v.up).normalized();
    const Vec3 left = v.up.cross(forward);  // the subject's own left
    v.front = forward;
    v.three_quarter = (forward + left).normalized();
    v.side = left;
    v.note = "views oriented by the landmarks";
  } else {
    v.up = Vec3(0, 0, 1);
    v.front = Vec3(0, -1, 0);
    v.three_quarter = Vec3(1, -1, 0).normalized();
    v.side = Vec3(1, 0, 0);
    v.note = "no nose tip, chin and brow landmarks: the views assume the face looks along -Y, Z up";
  }
  return v;
}

bool executable(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) &&
         (fs::status(p, ec).permissions() & fs::perms::owner_exec) != fs::perms::none;
}

// Blender: $LANTERI_BLENDER, else `blender` on PATH; empty when absent, with `why` saying so.
std::string find_blender(std::string& why) {
  if (const char* env = std::getenv("LANTERI_BLENDER")) {
    if (executable(env)) return env;
    why = std::string("LANTERI_BLENDER is set to '") + env + "', which is not a program";
    return "";
  }
  std::stringstream path(std::getenv("PATH") ? std::getenv("PATH") : "");
  for (std::string dir; std::getline(path, dir, ':');)
    if (!dir.empty() && executable(fs::path(dir) / "blender")) return (fs::path(dir) / "blender");
  why = "Blender is not installed (no `blender` on PATH; or set LANTERI_BLENDER)";
  return "";
}

// render.py: $LANTERI_RENDER_SCRIPT, the source tree's (compiled in), or beside the program as
// installed (../share/lanteri/render.py or render.py).
std::string find_render_script(std::string& why) {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("LANTERI_RENDER_SCRIPT")) candidates.emplace_back(env);
#ifdef LANTERI_RENDER_SCRIPT
  candidates.emplace_back(LANTERI_RENDER_SCRIPT);
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / ".." / "share" / "lanteri" / "render.py");
    candidates.push_back(exe.parent_path() / "render.py");
  }
  for (const auto& c : candidates)
    if (fs::is_regular_file(c, ec)) return fs::weakly_canonical(c, ec).string();
  why = "the render script render.py was not found (set LANTERI_RENDER_SCRIPT)";
  return "";
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string direction(const Vec3& d) {
  char s[96];
  std::snprintf(s, sizeof s, "%.6f,%.6f,%.6f", d[0], d[1], d[2]);
  return s;
}

const char* const kViews[] = {"front", "three_quarter", "side"};

struct Renders {
  bool ok = false;
  std::string note;  // why there are no pictures, when there are none
  double seconds = 0;
};

// Writes the meshes and labels for Blender and runs render.py once for both meshes.
Renders render_pictures(const ReportInput& in, const Views& views) {
  Renders r;
  std::string why;
  const std::string blender = find_blender(why);
  const std::string script = blender.empty() ? "" : find_render_script(why);
  if (blender.empty() || script.empty()) {
    r.note = "No pictures: " + why + "." +
             (blender.empty() ? " Install Blender (3.4 or later) and run again." : "");
    return r;
  }
  const auto t = std::chrono::steady_clock::now();
  const fs::path dir = in.dir, meshes = dir / "meshes";
  fs::create_directories(meshes);
  save_mesh((meshes / "before.obj").string(), *in.before, *in.F);
  save_mesh((meshes / "after.obj").string(), *in.after, *in.F);
  write_file_atomically((meshes / "labels.json").string(), json({{"labels", *in.labels}}).dump());
  const std::pair<const char*, Vec3> view_list[] = {
      {"front", views.front}, {"three_quarter", views.three_quarter}, {"side", views.side}};
  std::string cmd = shell_quote(blender) + " -b --factory-startup --python " + shell_quote(script) +
                    " -- --mesh before=" + shell_quote((meshes / "before.obj").string()) +
                    " --mesh after=" + shell_quote((meshes / "after.obj").string()) + " --labels " +
                    shell_quote((meshes / "labels.json").string());
  for (const auto& [name, d] : view_list)
    cmd += std::string(" --view=") + name + ":" + direction(d);
  cmd += " --up=" + direction(views.up) + " --size " + std::to_string(in.size) + " --out " +
         shell_quote((dir / "images").string()) + " --sheet " +
         shell_quote((dir / "side_by_side.png").string()) +
         " --sheet-views front,three_quarter > " + shell_quote((dir / "render.log").string()) +
         " 2>&1";
  const int status = std::system(cmd.c_str());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  r.ok = status == 0 && fs::exists(dir / "side_by_side.png");
  if (!r.ok)
    r.note = "No pictures: Blender failed (exit status " +
             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : status) +
             "); its output is in render.log.";
  return r;
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

std::string fixed(double x, int digits) {
  char s[64];
  std::snprintf(s, sizeof s, "%.*f", digits, x);
  return s;
}

std::string signed_percent(double x, int digits = 1) {
  char s[64];
  std::snprintf(s, sizeof s, "%+.*f %%", digits, 100 * x);
  return s;
}

const char* kStyle = R"(
body { font: 16px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; color: #222;
       background: #f4f3f0; margin: 0; }
main { max-width: 1360px; margin: 0 auto; padding: 24px 32px 48px; }
h1 { font-size: 30px; margin: 8px 0 4px; }
h2 { font-size: 21px; margin: 36px 0 10px; border-bottom: 1px solid #ccc; padding-bottom: 4px; }
.sub { color: #555; margin: 0 0 16px; }
.look { display: inline-block; background: #2d3a4a; color: #fff; padding: 2px 10px;
        border-radius: 4px; font-weight: 600; }
.note { background: #fff3cd; border: 1px solid #e0c36a; padding: 12px 16px; border-radius: 6px;
        margin: 16px 0; }
.four { display: grid; grid-template-columns: repeat(4, 1fr); gap: 10px; margin: 6px 0 18px; }
.four figure { margin: 0; background: #fff; border-radius: 6px; padding: 6px; }
.four img, .hero img { width: 100%; display: block; border-radius: 4px; }
h3 { font-size: 17px; margin: 14px 0 4px; color: #444; }
.summary { display: grid; grid-template-columns: repeat(5, 1fr); gap: 10px; margin: 12px 0 18px; }
.summary div { background: #fff; border-radius: 6px; padding: 10px 12px; }
.summary b { display: block; font-size: 24px; }
.summary .good b { color: #1f7a32; } .summary .warn b { color: #a86b00; }
.summary .bad b { color: #b3261e; }
.summary span { color: #555; font-size: 14px; }
figcaption { text-align: center; color: #555; font-size: 14px; padding-top: 4px; }
.hero { background: #fff; border-radius: 6px; padding: 8px; max-width: 1000px; }
.hero .labels { display: grid; grid-template-columns: 1fr 1fr; text-align: center;
                font-weight: 600; color: #444; padding-bottom: 6px; }
table { border-collapse: collapse; background: #fff; margin: 8px 0 12px; min-width: 60%; }
th, td { padding: 6px 12px; border-bottom: 1px solid #e4e2dd; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #ebe9e4; font-weight: 600; }
td.good { background: #d9f2d9; } td.warn { background: #fdebc8; } td.bad { background: #f8d0d0; }
.small { color: #666; font-size: 14px; }
code { background: #e8e6e1; padding: 1px 4px; border-radius: 3px; font-size: 13px; }
)";

void html_hero(std::ostream& h, const Renders& renders) {
  if (!renders.ok) {
    h << "<p class=\"note\">" << escape(renders.note) << "</p>\n";
    return;
  }
  h << "<div class=\"hero\"><div class=\"labels\"><span>before</span><span>after</span></div>"
    << "<img src=\"side_by_side.png\" alt=\"before and after, front and three-quarter\"></div>\n";
}

void html_views(std::ostream& h, const Renders& renders) {
  if (!renders.ok) return;
  h << "<h2>Views</h2>\n";
  for (const char* view : kViews) {
    std::string title = view;
    if (title == "three_quarter") title = "three-quarter";
    h << "<h3>" << title << "</h3><div class=\"four\">";
    for (const char* suffix : {"", "_planes"})
      for (const char* which : {"before", "after"})
        h << "<figure><img src=\"images/" << which << "_" << view << suffix << ".png\" alt=\""
          << which << " " << title << "\"><figcaption>" << which << (*suffix ? ", planes" : "")
          << "</figcaption></figure>";
    h << "</div>\n";
  }
}

// Five figures an artist reads first: depth, planes, likeness, motion, flips.
void html_summary(std::ostream& h, const json& m) {
  const json& c = m["change"];
  auto box = [&](const std::string& figure, const std::string& caption, const char* verdict) {
    h << "<div class=\"" << verdict << "\"><b>" << figure << "</b><span>" << caption
      << "</span></div>";
  };
  h << "<div class=\"summary\">";
  if (!c["eye_socket"].empty()) {
    double mean = 0;
    for (const auto& [name, x] : c["eye_socket"].items()) mean += x.get<double>();
    mean /= double(c["eye_socket"].size());
    box(signed_percent(mean),
        "eye-socket depth, mean change of A&ndash;D (sculptures: +17 &hellip; +63 %)",
        mean >= kSculptedLow && mean <= kSculptedHigh ? "good"
        : mean > 0                                    ? "warn"
                                                      : "bad");
  } else {
    box("&ndash;", "eye-socket depth: no landmarks", "");
  }
  if (c.contains("planes"))
    box((c["planes"]["mean_angle_change_deg"].get<double>() >= 0 ? "+" : "") +
            fixed(c["planes"]["mean_angle_change_deg"].get<double>(), 2) + "&deg;",
        "angle between adjacent planes, mean change", "");
  double lanteri = 0;
  for (const auto& [name, x] : c["lanteri"].items()) lanteri = std::max(lanteri, x.get<double>());
  box(c["lanteri"].empty() ? "&ndash;" : fixed(100 * lanteri, 2) + " %",
      "largest change of a Lanteri measurement (likeness; keep within 1 %)",
      c["lanteri"].empty()           ? ""
      : lanteri <= kLanteriTolerance ? "good"
                                     : "warn");
  box(fixed(100 * c["displacement"]["max"].get<double>(), 2) + " %",
      "largest vertex motion, of the head's size", "");
  const int flipped = c["flipped"]["well_shaped"].get<int>();
  box(std::to_string(flipped),
      "well-shaped triangles flipped (" + std::to_string(c["flipped"]["faces"].get<int>()) +
          " in all)",
      flipped ? "bad" : "good");
  h << "</div>\n";
}

void html_eye_sockets(std::ostream& h, const json& m) {
  h << "<h2>Eye-socket depth</h2>\n<p class=\"small\">The paper's measures A&ndash;D (Section "
       "3.1): the distance from the midpoint of the inner (A, C) or outer (B, D) eye corners to "
       "the plane through the brows and chin (A, B) or through the nose bridge and mouth corners "
       "(C, D), divided by the distance between the ear bases. Table 1 found sculptures' eye "
       "sockets deeper than humans' by <b>+17 &hellip; +63 %</b>.</p>\n";
  if (m["eye_socket"].empty()) {
    h << "<p class=\"note\">No eye-socket measures: they need the inner and outer eye corners, "
         "the brow mids, the chin tip, the nose bridge, the mouth corners and the ear bases. "
         "Give them with <code>--landmarks</code> (<code>report.json</code> lists what is "
         "missing).</p>\n";
    return;
  }
  h << "<table><tr><th>measure</th><th>before</th><th>after</th><th>change</th>"
       "<th>Table 1 human</th><th>Table 1 sculpture</th><th>Table 1 increase</th></tr>\n";
  for (const auto& row : kTable1) {
    if (!m["eye_socket"].contains(row.name)) continue;
    const double before = m["reference"]["eye_socket"][row.name].get<double>();
    const double after = m["eye_socket"][row.name].get<double>();
    const double change = m["change"]["eye_socket"].value(row.name, 0.0);
    const char* cls = change >= kSculptedLow && change <= kSculptedHigh ? "good"
                      : change > 0                                      ? "warn"
                                                                        : "bad";
    h << "<tr><td>" << row.name << "</td><td>" << fixed(before, 4) << "</td><td>" << fixed(after, 4)
      << "</td><td class=\"" << cls << "\">" << signed_percent(change) << "</td><td>"
      << fixed(row.human, 3) << "</td><td>" << fixed(row.sculpture, 3) << "</td><td>"
      << signed_percent(row.sculpture / row.human - 1) << "</td></tr>\n";
  }
  h << "</table>\n<p class=\"small\">Green: inside the sculptures' range; amber: deeper but "
       "outside it; red: shallower.</p>\n";
}

void html_lanteri(std::ostream& h, const json& m) {
  if (m["lanteri"].empty()) return;
  h << "<h2>Lanteri measurements</h2>\n<p class=\"small\">The caliper measurements that keep "
       "the sitter recognizable (Appendix A), kept within 1 % when the constraints hold.</p>\n"
       "<table><tr><th>measurement</th><th>before</th><th>after</th><th>change</th></tr>\n";
  for (const auto& [label, value] : m["lanteri"].items()) {
    const double change = m["change"]["lanteri"][label].get<double>();
    const bool distance = value["kind"] == "distance";
    const std::string before =
        distance ? fixed(m["reference"]["lanteri"][label]["value"].get<double>(), 3) : "";
    const std::string after = distance ? fixed(value["value"].get<double>(), 3) : "";
    h << "<tr><td>" << escape(label) << "</td><td>" << before << "</td><td>" << after
      << "</td><td class=\"" << (change <= kLanteriTolerance ? "good" : "warn") << "\">"
      << (distance ? "" : "moved ") << fixed(100 * change, 2) << " %</td></tr>\n";
  }
  h << "</table>\n<p class=\"small\">Positions (chin tip, nose tip) are measured by how far "
       "they moved, relative to the mean measured distance.</p>\n";
}

void html_shape(std::ostream& h, const json& m) {
  const json& c = m["change"];
  h << "<h2>Planes and surface</h2>\n<table><tr><th></th><th>before</th><th>after</th>"
       "<th>change</th></tr>\n";
  if (c.contains("planes")) {
    const double a0 = m["reference"]["planes"]["mean_angle_deg"].get<double>();
    const double a1 = m["planes"]["mean_angle_deg"].get<double>();
    h << "<tr><td>mean angle between adjacent planes (" << m["planes"]["regions"].get<int>()
      << " planes, " << m["planes"]["adjacent_pairs"].get<int>() << " borders)</td><td>"
      << fixed(a0, 2) << "&deg;</td><td>" << fixed(a1, 2) << "&deg;</td><td>"
      << (a1 >= a0 ? "+" : "") << fixed(a1 - a0, 2) << "&deg; (mean |change| "
      << fixed(c["planes"]["mean_abs_angle_change_deg"].get<double>(), 2) << "&deg;, max "
      << fixed(c["planes"]["max_abs_angle_change_deg"].get<double>(), 2) << "&deg;)</td></tr>\n";
    const double f0 = c["planes"]["flatness_before"].get<double>();
    const double f1 = c["planes"]["flatness_after"].get<double>();
    h << "<tr><td>plane flatness (RMS distance to the plane, % of the head's size)</td><td>"
      << fixed(100 * f0, 3) << " %</td><td>" << fixed(100 * f1, 3) << " %</td><td>"
      << (f0 > 0 ? signed_percent(f1 / f0 - 1) : "") << "</td></tr>\n";
  }
  h << "<tr><td>displacement (% of the head's size)</td><td></td><td></td><td>RMS "
    << fixed(100 * c["displacement"]["rms"].get<double>(), 2) << " %, max "
    << fixed(100 * c["displacement"]["max"].get<double>(), 2) << " %</td></tr>\n";
  const int flipped = c["flipped"]["faces"].get<int>();
  const int flipped_good = c["flipped"]["well_shaped"].get<int>();
  h << "<tr><td>flipped triangles (normal turned &gt; 90&deg;)</td><td></td><td></td><td class=\""
    << (flipped_good ? "bad" : "good") << "\">" << flipped << " (" << flipped_good
    << " well-shaped)</td></tr>\n</table>\n";
}

void html_parameters(std::ostream& h, const ReportInput& in, double render_seconds) {
  h << "<h2>The look</h2>\n<table><tr><th>control</th><th>value</th></tr>\n";
  for (const auto& [key, value] : in.parameters.items()) {
    if (value.is_array()) {
      h << "<tr><td>" << escape(key) << "</td><td>" << value.size() << " set</td></tr>\n";
      continue;
    }
    h << "<tr><td>" << escape(key) << "</td><td>"
      << (value.is_number() ? fixed(value.get<double>(), 3) : escape(value.dump()))
      << "</td></tr>\n";
  }
  h << "</table>\n<h2>Timings</h2>\n<table><tr><th>step</th><th>seconds</th></tr>\n";
  for (const auto& [key, value] : in.seconds.items())
    if (value.is_number())
      h << "<tr><td>" << escape(key) << "</td><td>" << fixed(value.get<double>(), 4)
        << "</td></tr>\n";
  if (render_seconds > 0)
    h << "<tr><td>pictures (Blender)</td><td>" << fixed(render_seconds, 2) << "</td></tr>\n";
  h << "</table>\n";
}

std::string html_page(const ReportInput& in, const json& m, const Renders& renders,
                      const Views& views) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>Lanteri: "
    << escape(in.input) << " before and after</title>\n<style>" << kStyle
    << "</style></head><body><main>\n<h1>" << escape(fs::path(in.input).filename().string())
    << ": before and after</h1>\n"
    << "<p class=\"sub\">Sculptural stylization with the look <span class=\"look\">"
    << escape(in.look) << "</span> "
    << (in.look_description.empty() ? "" : escape(in.look_description) + " ") << "&middot; "
    << in.summary.value("vertices", 0) << " vertices, " << in.summary.value("regions", 0)
    << " planes</p>\n";
  html_summary(h, m);
  html_hero(h, renders);
  html_eye_sockets(h, m);
  html_lanteri(h, m);
  html_shape(h, m);
  html_views(h, renders);
  if (renders.ok) h << "<p class=\"small\">" << escape(views.note) << ".</p>\n";
  html_parameters(h, in, renders.seconds);
  h << "<p class=\"small\">Made by <code>" << escape(in.command_line)
    << "</code>. The numbers are in <code>report.json</code>.</p>\n</main></body></html>\n";
  return h.str();
}

json images_json(const Renders& renders) {
  if (!renders.ok) return nullptr;
  json views;
  for (const char* view : kViews)
    for (const char* which : {"before", "after"}) {
      views[view][which] = std::string("images/") + which + "_" + view + ".png";
      views[view][std::string(which) + "_planes"] =
          std::string("images/") + which + "_" + view + "_planes.png";
    }
  return {{"side_by_side", "side_by_side.png"}, {"views", views}};
}

// Checked and atomic (a temporary file renamed): a full disk or a crash never leaves half a page.
void write_text(const fs::path& path, const std::string& text) {
  write_file_atomically(path.string(), text);
}

}  // namespace

std::string report_mesh_path(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError("cannot make the report folder '" + dir + "': " + ec.message());
  return (fs::path(dir) / "stylized.ply").string();
}

void write_report(const ReportInput& in) {
  std::error_code ec;
  fs::create_directories(in.dir, ec);
  if (ec) throw InputError("cannot make the report folder '" + in.dir + "': " + ec.message());
  const json m = json::parse(
      measurements_json(measure(*in.after, *in.F, *in.landmarks, in.before, in.labels)));
  const Views views = head_views(*in.before, *in.F, *in.landmarks);
  const Renders renders = render_pictures(in, views);
  if (!renders.ok) std::cerr << "warning: report: " << renders.note << '\n';
  json report = {{"input", in.input},
                 {"look", in.look},
                 {"command", in.command_line},
                 {"parameters", in.parameters},
                 {"summary", in.summary},
                 {"seconds", in.seconds},
                 {"measurements", m},
                 {"images", images_json(renders)},
                 {"render_note", renders.ok ? json(nullptr) : json(renders.note)},
                 {"views", views.note}};
  if (renders.ok) report["seconds"]["render"] = renders.seconds;
  write_text(fs::path(in.dir) / "report.json", report.dump(2) + "\n");
  write_text(fs::path(in.dir) / "report.html", html_page(in, m, renders, views));
}

}  // namespace lanteri::cli
