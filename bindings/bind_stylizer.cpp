#include <cmath>

#include "bindings.h"
#include "guard.h"
#include "stylizer.h"

namespace lanteri::bindings {
namespace {

std::vector<std::vector<double>> rows(const std::vector<Vec3>& v) {
  std::vector<std::vector<double>> out;
  for (const auto& x : v) out.push_back({x[0], x[1], x[2]});
  return out;
}

py::dict report_dict(const SolveReport& r) {
  py::dict d;
  d["iterations"] = r.iterations;
  d["seconds"] = r.seconds;
  d["converged"] = r.converged;
  d["skipped"] = r.skipped;
  d["terms"] = r.terms;
  d["total"] = r.total;
  return d;
}

}  // namespace

void bind_stylizer(py::module_& m) {
  m.attr("LANDMARK_NAMES") = landmark_names();

  py::class_<Landmark>(m, "Landmark")
      .def(py::init([](const std::string& name, int vertex, int face, const Vec3& bary) {
             return Landmark{name, vertex, face, bary};
           }),
           py::arg("name"), py::arg("vertex") = -1, py::arg("face") = -1,
           py::arg("barycentric") = Vec3::Zero())
      .def_readonly("name", &Landmark::name)
      .def_readonly("vertex", &Landmark::vertex)
      .def_readonly("face", &Landmark::face)
      .def_readonly("barycentric", &Landmark::barycentric);

  m.def("landmark_from_point", [](VRef V, FRef F, const std::string& name, const Vec3& p) {
    return landmark_from_point(V, F, name, p);
  });

  py::class_<Stylizer>(m, "Stylizer")
      .def(py::init([](VRef V, FRef F, const std::vector<int>& labels,
                       const std::map<std::string, Landmark>& landmarks, double chord_tolerance,
                       double default_width, int levels, py::object progress,
                       const std::vector<std::string>& label_names) {
             AbstractionOptions a;
             a.chord_tolerance = chord_tolerance;
             a.label_names = label_names;  // no region-count advice for the template's planes
             PyramidOptions p;
             p.default_width = default_width;
             p.levels = levels;
             // Copies, taken with the GIL held: another thread may change the arrays meanwhile.
             const MatrixX3d V_copy = V;
             const MatrixX3i F_copy = F;
             const Progress report = python_progress(progress);
             py::gil_scoped_release release;
             return std::make_unique<Stylizer>(V_copy, F_copy, labels, landmarks, a, p, report);
           }),
           py::arg("V"), py::arg("F"), py::arg("labels"), py::arg("landmarks"),
           py::arg("chord_tolerance") = 0.2, py::arg("default_width") = 0.03, py::arg("levels") = 9,
           py::arg("progress") = py::none(), py::arg("label_names") = std::vector<std::string>{})
      .def("set_params",
           [](py::handle self, const py::kwargs& kw) {
             Stylizer& s = checked(self);
             s.set_params(with_globals(s.params(), to_json(kw)));
           })
      .def(
          "apply_look",
          [](py::handle self, const Look& look, bool skip_missing) {
            return checked(self).apply_look(look, skip_missing);
          },
          py::arg("look"), py::arg("skip_missing") = false)
      .def_property_readonly("params",
                             [](py::handle self) {
                               const Stylizer& s = checked(self);
                               py::dict d = py::cast(style_param_values(s.params()));
                               d["lanteri"] = s.params().coarse.lanteri;
                               return d;
                             })
      .def(
          "set_border",
          [](py::handle self, int i, int j, std::optional<double> exaggeration,
             std::optional<double> smoothing) {
            Stylizer& s = checked(self);
            s.set_border(i, j, exaggeration.value_or(std::nan("")),
                         smoothing.value_or(std::nan("")));
          },
          py::arg("i"), py::arg("j"), py::arg("exaggeration") = py::none(),
          py::arg("smoothing") = py::none())
      .def(
          "set_region_names",
          [](py::handle self, const std::vector<std::string>& names) {
            checked(self).set_region_names(names);
          },
          py::arg("names"))
      .def_property_readonly("region_names", [](py::handle s) { return checked(s).region_names(); })
      .def(
          "set_region",
          [](py::handle self, int r, std::optional<double> planarize) {
            Stylizer& s = checked(self);
            s.set_region(r, planarize.value_or(std::nan("")));
          },
          py::arg("r"), py::arg("planarize") = py::none())
      .def(
          "update",
          [](py::object self, bool interactive) {
            Stylizer& s = checked(self);
            const MatrixX3f* out;
            {
              UpdatingScope updating(s);  // outlives the release: cleared with the GIL held
              py::gil_scoped_release release;
              out = &s.update(interactive);
            }
            // A read-only view of the Stylizer's own buffer, rewritten by the next update().
            py::array_t<float> view({out->rows(), Eigen::Index(3)},
                                    {Eigen::Index(3 * sizeof(float)), Eigen::Index(sizeof(float))},
                                    out->data(), self);
            py::detail::array_proxy(view.ptr())->flags &=
                ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
            return view;
          },
          py::arg("interactive") = false)
      .def_property_readonly("settled", [](py::handle s) { return checked(s).settled(); })
      .def_property_readonly_static("INTERACTIVE_ITERATIONS",
                                    [](py::handle) { return Stylizer::kInteractiveIterations; })
      .def_property_readonly("last_solve",
                             [](py::handle s) { return report_dict(checked(s).last_solve()); })
      .def_property_readonly("timings",
                             [](py::handle self) {
                               const Stylizer& s = checked(self);
                               const auto& t = s.last_timings();
                               py::dict d;
                               d["solve"] = t.solve;
                               d["weights"] = t.weights;
                               d["blend"] = t.blend;
                               d["total"] = t.total;
                               d["unfold_passes"] = t.unfold_passes;
                               d["patch_passes"] = t.patch_passes;
                               d["resolves"] = t.resolves;
                               d["solved"] = s.last_update_solved();
                               d["smoothing_regions"] = s.last_smoothing_domains();
                               return d;
                             })
      .def_property_readonly("setup_seconds", [](py::handle s) { return checked(s).setup_seconds; })
      .def_property_readonly("memory_bytes", [](py::handle s) { return checked(s).bytes(); })
      .def_property_readonly("warnings", [](py::handle s) { return checked(s).warnings(); })
      .def_property_readonly("notes", [](py::handle s) { return checked(s).notes(); })
      .def_property_readonly(
          "abstraction", [](py::handle s) { return &checked(s).abstraction(); },
          // A view into the Stylizer (kept alive by it), not a copy: overlays read it every draw.
          py::return_value_policy::reference_internal)
      .def_property_readonly("anchors_input",
                             [](py::handle s) { return checked(s).solver().input_anchors(); })
      .def_property_readonly("anchors_rest",
                             [](py::handle s) { return checked(s).solver().rest_anchors(); })
      .def_property_readonly("anchors_current",
                             [](py::handle s) { return checked(s).solver().current_anchors(); })
      .def_property_readonly(
          "exaggeration_scale",
          [](py::handle s) { return checked(s).solver().exaggeration_scale(); },
          "the slider's calibration across anchor counts: the factor on the dihedral weights "
          "that makes lambda_d = 1 open the planes as much as at the default chord tolerance "
          "(1 at the default)")
      .def_property_readonly("region_normals_rest",
                             [](py::handle s) { return rows(checked(s).solver().rest_normals()); })
      .def_property_readonly(
          "region_normals_current",
          [](py::handle s) { return rows(checked(s).solver().current_normals()); })
      .def_property_readonly(
          "region_centroids_rest",
          [](py::handle s) { return rows(checked(s).solver().rest_centroids()); })
      .def_property_readonly(
          "region_centroids_current",
          [](py::handle s) { return rows(checked(s).solver().current_centroids()); })
      .def_property_readonly("smoothing_field",
                             [](py::handle self) {
                               const Stylizer& s = checked(self);
                               return new_vector<float>(s.smoothing_field().size(),
                                                        s.smoothing_field().data());
                             })
      .def_property_readonly("smoothing_levels",
                             [](py::handle s) { return checked(s).pyramid().level_widths(); })
      .def_property_readonly("max_smoothing",
                             [](py::handle s) { return checked(s).pyramid().max_smoothing(); })
      .def_property_readonly("pyramid_iterations",
                             [](py::handle s) { return checked(s).pyramid().iterations(); })
      .def_property_readonly("measures",
                             [](py::handle self) {
                               const Stylizer& s = checked(self);
                               std::vector<std::string> out;
                               for (const auto& m : s.measures()) out.push_back(m.label());
                               return out;
                             })
      .def("measure_changes", [](py::handle s, VRef P) { return checked(s).measure_changes(P); });
}

}  // namespace lanteri::bindings
