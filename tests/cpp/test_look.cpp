// look.h: the control table, the look format and its validation, presets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "look.h"
#include "stylizer.h"
#include "test_meshes.h"

namespace lanteri {
namespace {

// The message of the InputError `f` throws, or "" when it does not throw.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string parse_error(const std::string& text) {
  return error_of([&] { parse_look(text); });
}

std::string one(const std::string& key, const std::string& value) {
  return "{\"" + key + "\": " + value + "}";
}

std::string number_json(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

TEST(Look, DefaultsAreStyleParamsDefaults) {
  const StyleParams d;
  ASSERT_EQ(global_controls().size(), 10u);
  for (const auto& c : global_controls()) {
    SCOPED_TRACE(c.name);
    EXPECT_EQ(c.default_value, style_param(d, c.name));
    if (!c.is_bool) EXPECT_TRUE(c.allows(c.default_value));
    EXPECT_FALSE(c.label.empty());
    // Each tooltip is one sentence in artist's words ending in the paper's symbol.
    EXPECT_EQ(c.tooltip.substr(c.tooltip.size() - c.symbol.size() - 1), c.symbol + ")");
  }
  EXPECT_EQ(find_global_control("vertex")->label, "Stiffness");
  EXPECT_EQ(find_global_control("exaggeration")->range_text(), "[0, 3)");
  EXPECT_EQ(find_global_control("nonsense"), nullptr);
  // A look that names nothing is the defaults.
  const Look empty = parse_look("{}");
  EXPECT_EQ(style_param_values(empty.globals), style_param_values(d));
  EXPECT_EQ(empty.globals.coarse.lanteri, d.coarse.lanteri);
}

TEST(Look, RoundTripKeepsEveryControl) {
  Look look;
  look.description = "a test look";
  double f = 0.1;  // a different fraction of each range
  for (const auto& c : global_controls())
    if (!c.is_bool) set_style_param(look.globals, c.name, c.min + (f += 0.07) * (c.max - c.min));
  look.globals.coarse.lanteri = false;
  look.borders = {{0, 1, 2.5, 0.5, "", ""},
                  {2, -1, std::nullopt, 3.0, "", ""},
                  {3, 4, 0.0, std::nullopt, "", ""},
                  {0, 0, 1.8, std::nullopt, "brow_l", "upper_eye_socket_l"}};
  look.regions = {{0, 0.75, ""}, {5, std::nullopt, ""}, {0, 0.2, "nose_tip"}};
  const std::string text = look_to_json(look);
  for (const auto& c : global_controls())
    EXPECT_NE(text.find("\"" + c.name + "\""), std::string::npos) << c.name;
  const Look back = parse_look(text);
  EXPECT_EQ(style_param_values(back.globals), style_param_values(look.globals));
  EXPECT_EQ(back.globals.coarse.lanteri, false);
  EXPECT_EQ(back.borders, look.borders);
  EXPECT_EQ(back.regions, look.regions);
  EXPECT_EQ(back.description, look.description);
  EXPECT_EQ(look_to_json(back), text);
}

TEST(Look, EveryRangeBoundary) {
  struct Table {
    const std::vector<Control>& controls;
    std::string (*wrap)(const std::string& key, const std::string& value);
  };
  const Table tables[] = {
      {global_controls(), [](const std::string& k, const std::string& v) { return one(k, v); }},
      {border_controls(),
       [](const std::string& k, const std::string& v) {
         return "{\"borders\": [{\"regions\": [0, 1], \"" + k + "\": " + v + "}]}";
       }},
      {region_controls(),
       [](const std::string& k, const std::string& v) {
         return "{\"regions\": [{\"region\": 0, \"" + k + "\": " + v + "}]}";
       }},
  };
  for (const auto& t : tables)
    for (const auto& c : t.controls) {
      if (c.is_bool) continue;
      SCOPED_TRACE(c.name);
      const double below = c.min - std::max(1e-9, std::abs(c.min) * 1e-9);
      const double above = c.max + c.max * 1e-9;
      EXPECT_EQ(parse_error(t.wrap(c.name, number_json(c.min))), "");
      EXPECT_NE(parse_error(t.wrap(c.name, number_json(below))), "");
      EXPECT_NE(parse_error(t.wrap(c.name, number_json(above))), "");
      const std::string at_max = parse_error(t.wrap(c.name, number_json(c.max)));
      if (c.max_open) {
        EXPECT_NE(at_max.find("must be in " + c.range_text()), std::string::npos) << at_max;
        const double just_below = std::nextafter(c.max, 0.0);
        EXPECT_EQ(parse_error(t.wrap(c.name, number_json(just_below))), "");
      } else {
        EXPECT_EQ(at_max, "");
      }
      // The message names the control, the value, the range and the label.
      const std::string e = parse_error(t.wrap(c.name, "-7"));
      EXPECT_NE(e.find(c.name + " must be in " + c.range_text() + ", got -7 (" + c.label),
                std::string::npos)
          << e;
    }
  EXPECT_EQ(parse_error(one("exaggeration", "7")),
            "exaggeration must be in [0, 3), got 7 (Exaggeration slider)");
  EXPECT_EQ(parse_error(one("vertex", "-1")),
            "vertex must be in [0.01, 10000], got -1 (Stiffness slider)");
}

TEST(Look, TypesAreChecked) {
  EXPECT_EQ(parse_error(one("exaggeration", "\"2\"")),
            "exaggeration must be a number, got the string \"2\" (Exaggeration slider)");
  EXPECT_NE(parse_error(one("exaggeration", "null")).find("must be a number"), std::string::npos);
  EXPECT_NE(parse_error(one("exaggeration", "true")).find("must be a number"), std::string::npos);
  EXPECT_NE(parse_error(one("exaggeration", "[1]")).find("got a list"), std::string::npos);
  EXPECT_NE(parse_error(one("exaggeration", "1e400")).find("overflow"), std::string::npos);
  EXPECT_NE(parse_error(one("exaggeration", "NaN")).find("NaN and Infinity"), std::string::npos);
  EXPECT_NE(parse_error(one("smoothing", "-Infinity")).find("not valid JSON"), std::string::npos);
  EXPECT_NE(parse_error(one("lanteri", "1")).find("lanteri must be true or false"),
            std::string::npos);
  EXPECT_NE(parse_error(one("description", "3")).find("description must be a string"),
            std::string::npos);
  EXPECT_NE(parse_error("[1, 2]").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(parse_error("{\"exaggeration\": ").find("not valid JSON"), std::string::npos);
  EXPECT_NE(parse_error(one("borders", "{}")).find("borders must be a list"), std::string::npos);
  // Unset per-border and per-region values may be null.
  EXPECT_EQ(parse_error("{\"borders\": [{\"regions\": [0, 1], \"smoothing\": null}]}"), "");
}

TEST(Look, BordersAndRegionsAreChecked) {
  auto border = [](const std::string& body) {
    return parse_error("{\"borders\": [{\"regions\": [0, 1]}, {" + body + "}]}");
  };
  EXPECT_EQ(border("\"regions\": [0, 1], \"exaggeration\": 1e300"),
            "borders[1].exaggeration must be in [0, 10], got 1e+300 (Border Exaggeration slider)");
  EXPECT_NE(border("\"regions\": [0, 1], \"exaggeration\": -5").find("got -5"), std::string::npos);
  EXPECT_NE(border("\"regions\": [0]").find("needs \"regions\": [i, j]"), std::string::npos);
  EXPECT_NE(border("\"exaggeration\": 1").find("needs \"regions\""), std::string::npos);
  EXPECT_NE(border("\"regions\": [0.5, 1]").find("region id"), std::string::npos);
  EXPECT_NE(border("\"regions\": [-1, 1]").find("region id"), std::string::npos);
  EXPECT_NE(border("\"regions\": [0, 4294967296]").find("region id"), std::string::npos);
  EXPECT_NE(border("\"regions\": [0, \"1\"]").find("region id"), std::string::npos);
  EXPECT_EQ(border("\"regions\": [0, -1], \"smoothing\": 2"), "");  // a border with outside
  EXPECT_EQ(border("\"regions\": [0, 1], \"smoothnig\": 2"),
            "borders[1]: unknown key \"smoothnig\": did you mean \"smoothing\"?");
  EXPECT_NE(parse_error("{\"regions\": [{\"region\": 0, \"planarize\": 1.5}]}")
                .find("regions[0].planarize must be in [0, 1], got 1.5"),
            std::string::npos);
  EXPECT_NE(parse_error("{\"regions\": [{\"planarize\": 0.5}]}").find("needs \"region\""),
            std::string::npos);
  EXPECT_NE(parse_error("{\"regions\": [3]}").find("must be an object"), std::string::npos);
  // Face-template plane names instead of ids.
  EXPECT_EQ(border("\"regions\": [\"brow_l\", \"upper_eye_socket_l\"], \"exaggeration\": 2"), "");
  EXPECT_EQ(border("\"regions\": [\"brow_l\", \"upper_eye_sockt_l\"]"),
            "borders[1].regions[1]: the face template has no plane \"upper_eye_sockt_l\": did you "
            "mean \"upper_eye_socket_l\"?");
  EXPECT_NE(border("\"regions\": [\"brow_l\", 3]").find("two region ids or two plane names"),
            std::string::npos);
  EXPECT_EQ(parse_error("{\"regions\": [{\"region\": \"nose_tip\", \"planarize\": 0.5}]}"), "");
  EXPECT_NE(parse_error("{\"regions\": [{\"region\": \"nose\"}]}").find("has no plane \"nose\""),
            std::string::npos);
}

TEST(Look, UnknownKeysGetADidYouMean) {
  EXPECT_EQ(parse_error(one("exageration", "1")),
            "unknown control \"exageration\": did you mean \"exaggeration\"?");
  EXPECT_EQ(parse_error(one("smoothnig", "1")),
            "unknown control \"smoothnig\": did you mean \"smoothing\"?");
  EXPECT_EQ(parse_error(one("Vertex", "1")),
            "unknown control \"Vertex\": did you mean \"vertex\"?");
  const std::string far = parse_error(one("colour", "1"));
  EXPECT_EQ(far.find("did you mean"), std::string::npos) << far;
  EXPECT_NE(far.find("known: exaggeration, planarity"), std::string::npos) << far;
  EXPECT_EQ(closest_name("sculptd", {"subtle", "sculpted"}), "sculpted");
  EXPECT_EQ(closest_name("xyz", {"subtle", "sculpted"}), "");
}

TEST(Look, ValidateChecksValuesSetDirectly) {
  StyleParams p;
  EXPECT_EQ(error_of([&] { validate(p); }), "");
  p.coarse.vertex = -1;
  EXPECT_EQ(error_of([&] { validate(p); }),
            "vertex must be in [0.01, 10000], got -1 (Stiffness slider)");
  p = StyleParams{};
  p.smoothing = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { validate(p); }).find("smoothing must be a finite number"),
            std::string::npos);
  EXPECT_EQ(error_of([] { validate_border(NAN, NAN); }), "");
  EXPECT_NE(error_of([] { validate_border(1e300, NAN); }).find("border exaggeration"),
            std::string::npos);
  EXPECT_NE(error_of([] { validate_border(INFINITY, NAN); }).find("finite"), std::string::npos);
  EXPECT_NE(error_of([] { validate_border(NAN, -1); }).find("border smoothing"), std::string::npos);
  EXPECT_NE(error_of([] { validate_region(1.01); }).find("region planarize"), std::string::npos);
}

TEST(Look, PresetsParseAndStayInRange) {
  const auto names = preset_names();
  for (const char* required : {"subtle", "sculpted", "caricature", "planar-study"})
    EXPECT_NE(std::find(names.begin(), names.end(), required), names.end()) << required;
  for (const auto& name : names) {
    SCOPED_TRACE(name);
    const Look look = preset(name);
    EXPECT_FALSE(look.description.empty());
    EXPECT_EQ(look.description.find('\n'), std::string::npos);
    EXPECT_EQ(error_of([&] { validate(look.globals); }), "");
    // Written and read back, a preset is the same look.
    EXPECT_EQ(look_to_json(parse_look(look_to_json(look))), look_to_json(look));
  }
  const std::string e = error_of([] { preset("sculpt"); });
  EXPECT_EQ(e.find("unknown preset \"sculpt\": did you mean \"sculpted\"?"), 0u) << e;
  EXPECT_NE(e.find("subtle, sculpted, caricature, planar-study"), std::string::npos) << e;
}

// The Stylizer checks values through the same table and never half-applies a look.
TEST(Look, StylizerRefusesBadValuesAndNeverHalfApplies) {
  const auto& h = test::head(4);
  const test::NamedMesh head{"builtin_head(4)", h.V, h.F};
  Stylizer s(h.V, h.F, test::vsa_labels(head, 12));
  const StyleParams before = s.params();
  StyleParams bad = before;
  bad.coarse.vertex = -1;
  EXPECT_NE(error_of([&] { s.set_params(bad); }).find("Stiffness"), std::string::npos);
  EXPECT_EQ(style_param_values(s.params()), style_param_values(before));
  const auto& pair = s.abstraction().graph.adjacency.front();
  EXPECT_NE(error_of([&] { s.set_border(pair.i, pair.j, 1e300, NAN); }), "");
  EXPECT_NE(error_of([&] { s.set_border(pair.i, pair.j, -5, NAN); }), "");
  EXPECT_NE(error_of([&] { s.set_region(0, 2.0); }), "");

  Look look;
  look.globals.coarse.exaggeration = 2.0;
  look.borders = {{pair.i, pair.j, 2.0, std::nullopt, "", ""}, {0, 0, 1.5, std::nullopt, "", ""}};
  const std::string e = error_of([&] { s.apply_look(look); });
  EXPECT_NE(e.find("border 0-0"), std::string::npos) << e;
  EXPECT_EQ(s.params().coarse.exaggeration, before.coarse.exaggeration);
  EXPECT_EQ(s.apply_look(look, /*skip_missing=*/true), 1);
  EXPECT_EQ(s.params().coarse.exaggeration, 2.0);
  look.borders.pop_back();
  look.regions = {{99, 0.5, ""}};
  EXPECT_NE(error_of([&] { s.apply_look(look); }).find("region 99"), std::string::npos);
  look.regions = {{1, 0.5, ""}, {-1, 0.5, ""}};
  look.globals.coarse.exaggeration = 1.0;
  EXPECT_NE(error_of([&] { s.apply_look(look); }).find("region -1"), std::string::npos);
  EXPECT_EQ(s.params().coarse.exaggeration, 2.0);
}

TEST(Look, NamedPlanesApplyWhereTheMeshHasThem) {
  const auto& h = test::head(4);
  const test::NamedMesh head{"builtin_head(4)", h.V, h.F};
  const std::vector<int> labels = test::vsa_labels(head, 12);
  Stylizer s(h.V, h.F, labels);
  const auto& pair = s.abstraction().graph.adjacency.front();
  Look look;
  look.globals.coarse.exaggeration = 1.5;
  const MatrixX3d plain = (s.apply_look(look), s.update().cast<double>());
  // Names for this mesh's labels (any names will do; a parsed look accepts only the template's).
  std::vector<std::string> names;
  for (int l = 0; l < 12; ++l) names.push_back("plane" + std::to_string(l));
  look.borders = {{0, 0, 3.0, std::nullopt, names[size_t(pair.i)], names[size_t(pair.j)]}};
  look.regions = {{0, 0.9, names[size_t(pair.i)]}};
  // Unnamed regions: the named entries are skipped, even without skip_missing.
  EXPECT_EQ(s.apply_look(look), 2);
  EXPECT_EQ((s.update().cast<double>() - plain).norm(), 0.0);
  s.set_region_names(names);
  EXPECT_EQ(s.region_names()[size_t(pair.i)], names[size_t(pair.i)]);
  EXPECT_EQ(s.apply_look(look), 0);
  EXPECT_GT((s.update().cast<double>() - plain).rowwise().norm().maxCoeff(),
            1e-3 * bounding_box_diagonal(h.V));
  // Half a name is refused, and nothing changes.
  Look half = look;
  half.borders[0].plane_j.clear();
  EXPECT_NE(error_of([&] { s.apply_look(half); }).find("names one plane"), std::string::npos);
  // The same look by ids gives the same result.
  Look by_id = look;
  by_id.borders = {{pair.i, pair.j, 3.0, std::nullopt, "", ""}};
  by_id.regions = {{pair.i, 0.9, ""}};
  const MatrixX3d named = s.update().cast<double>();
  s.apply_look(by_id);
  EXPECT_EQ((s.update().cast<double>() - named).norm(), 0.0);
}

}  // namespace
}  // namespace lanteri
