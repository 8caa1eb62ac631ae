// Looks: the control table, parsing and writing looks, presets (core/look.h).
#include "bindings.h"
#include "look_json.h"

namespace lanteri::bindings {
namespace {

py::dict control_dict(const Control& c) {
  py::dict d;
  d["name"] = c.name;
  d["symbol"] = c.symbol;
  d["label"] = c.label;
  d["tooltip"] = c.tooltip;
  d["kind"] = c.is_bool ? "bool" : "float";
  d["default"] = c.is_bool ? py::object(py::bool_(c.default_value != 0))
                           : py::object(py::float_(c.default_value));
  d["min"] = c.min;
  d["max"] = c.max;
  d["max_open"] = c.max_open;
  return d;
}

py::list control_list(const std::vector<Control>& table) {
  py::list out;
  for (const auto& c : table) out.append(control_dict(c));
  return out;
}

}  // namespace

nlohmann::ordered_json to_json(py::handle h) {
  using json = nlohmann::ordered_json;
  if (h.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(h)) return h.cast<bool>();
  if (py::isinstance<py::int_>(h)) {
    // Whole numbers beyond 64 bits stay numbers, so the range check can name them.
    try {
      return h.cast<long long>();
    } catch (const py::cast_error&) {
      return h.cast<double>();
    }
  }
  if (py::isinstance<py::float_>(h)) return h.cast<double>();
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (py::isinstance<py::dict>(h)) {
    json j = json::object();
    for (auto [key, value] : h.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key))
        throw InputError("a look's keys must be strings, got " + std::string(py::repr(key)));
      j[key.cast<std::string>()] = to_json(value);
    }
    return j;
  }
  if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
    json j = json::array();
    for (auto x : h) j.push_back(to_json(x));
    return j;
  }
  if (py::hasattr(h, "dtype") && py::hasattr(h, "tolist")) return to_json(h.attr("tolist")());
  throw InputError("a look holds numbers, true/false, strings, lists and dicts, got a " +
                   std::string(py::str(h.get_type().attr("__name__"))));
}

void bind_look(py::module_& m) {
  m.attr("CONTROLS") = control_list(global_controls());
  m.attr("BORDER_CONTROLS") = control_list(border_controls());
  m.attr("REGION_CONTROLS") = control_list(region_controls());

  py::class_<Look>(m, "Look").def_readonly("description", &Look::description);
  m.def("look_from_object", [](py::handle obj) { return look_from_json(to_json(obj)); });
  m.def("parse_look", &parse_look, py::arg("json_text"));
  m.def("load_look_file", &load_look_file, py::arg("path"));
  m.def("look_to_json", &look_to_json, py::arg("look"));
  m.def("preset_names", &preset_names);
  m.def("preset", &preset, py::arg("name"));
}

}  // namespace lanteri::bindings
