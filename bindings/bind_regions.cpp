#include "abstraction/abstraction.h"
#include "bindings.h"
#include "guard.h"
#include "regions/face_template.h"
#include "regions/template_fit.h"
#include "regions/vsa.h"

namespace lanteri::bindings {

void bind_template_fit(py::module_& m) {
  py::register_exception<Cancelled>(m, "Cancelled", PyExc_RuntimeError);

  py::class_<FoundLandmark>(m, "FoundLandmark")
      .def_readonly("name", &FoundLandmark::name)
      .def_readonly("position", &FoundLandmark::position)
      .def_readonly("face", &FoundLandmark::face)
      .def_readonly("barycentric", &FoundLandmark::barycentric)
      .def_readonly("vertex", &FoundLandmark::vertex);

  py::class_<FitQuality>(m, "FitQuality")
      .def_readonly("rms", &FitQuality::rms)
      .def_readonly("p95", &FitQuality::p95)
      .def_readonly("head_height", &FitQuality::head_height)
      .def_readonly("rms_relative", &FitQuality::rms_relative)
      .def_readonly("p95_relative", &FitQuality::p95_relative)
      .def_readonly("coverage", &FitQuality::coverage)
      .def_readonly("bending", &FitQuality::bending)
      .def_readonly("scale", &FitQuality::scale)
      .def_readonly("warnings", &FitQuality::warnings);

  py::class_<TemplateFitResult>(m, "TemplateFitResult")
      .def_property_readonly("labels",
                             [](const TemplateFitResult& r) {
                               return new_vector<int>(r.labels.size(), r.labels.data());
                             })
      .def_readonly("region_names", &TemplateFitResult::region_names)
      .def_readonly("landmarks", &TemplateFitResult::landmarks)
      .def_readonly("fit", &TemplateFitResult::fit)
      .def_readonly("fitted_template", &TemplateFitResult::fitted_template)
      .def_readonly("template_faces", &TemplateFitResult::template_faces);

  m.attr("TEMPLATE_FIT_ITERATIONS") = TemplateFitOptions().iterations;
  m.def(
      "fit_template",
      [](VRef V_in, FRef F_in, py::handle up, py::handle forward,
         const std::map<std::string, Vec3>& landmarks, int iterations, py::object progress) {
        const MatrixX3d V = V_in;  // copies, as in segment_vsa
        const MatrixX3i F = F_in;
        check_arrays(V, F);
        TemplateFitOptions o;
        // An axis name ("z", "-y") or a direction (three numbers, the add-on's from the object's
        // rotation).
        auto axis = [](py::handle a) {
          return py::isinstance<py::str>(a) ? parse_axis(a.cast<std::string>()) : a.cast<Vec3>();
        };
        o.up = axis(up);
        o.forward = axis(forward);
        o.landmarks = landmarks;
        o.iterations = iterations;
        const Progress report = python_progress(progress);
        py::gil_scoped_release release;
        SurfaceTopology topo(F, int(V.rows()));
        return fit_face_template(V, F, topo, o, report);
      },
      py::arg("V"), py::arg("F"), py::arg("up"), py::arg("forward"), py::arg("landmarks"),
      py::arg("iterations"), py::arg("progress"));

  m.def("face_template", [] {
    const FaceTemplate& t = face_template();
    std::map<std::string, Vec3> landmarks;
    for (const auto& [name, l] : t.landmarks) landmarks[name] = landmark_position(t.V, t.F, l);
    return py::make_tuple(t.V, t.F, new_vector<int>(t.labels.size(), t.labels.data()), t.planes,
                          landmarks);
  });
}

void bind_regions(py::module_& m) {
  bind_template_fit(m);
  m.def(
      "segment_vsa",
      [](VRef V_in, FRef F_in, int regions, unsigned seed, int max_iterations,
         py::object progress) {
        // Copies, taken with the GIL held: another thread may change the arrays meanwhile.
        const MatrixX3d V = V_in;
        const MatrixX3i F = F_in;
        check_arrays(V, F);
        const Progress report = python_progress(progress);
        VsaResult r;
        {
          py::gil_scoped_release release;
          SurfaceTopology topo(F, int(V.rows()));
          VsaOptions o;
          o.regions = regions;
          o.seed = seed;
          o.max_iterations = max_iterations;
          r = segment_vsa(V, F, topo, o, report);
        }
        return new_vector<int>(r.labels.size(), r.labels.data());
      },
      py::arg("V"), py::arg("F"), py::arg("regions") = 24, py::arg("seed") = 0u,
      py::arg("max_iterations") = 40, py::arg("progress") = py::none());

  py::class_<BorderPolyline>(m, "BorderPolyline")
      .def_property_readonly(
          "region",
          [](py::handle b) { return initialised<BorderPolyline>(b, "BorderPolyline").region; })
      .def_property_readonly(
          "other",
          [](py::handle b) { return initialised<BorderPolyline>(b, "BorderPolyline").other; })
      .def_property_readonly(
          "vertices",
          [](py::handle b) { return initialised<BorderPolyline>(b, "BorderPolyline").vertices; })
      .def_property_readonly(
          "closed",
          [](py::handle b) { return initialised<BorderPolyline>(b, "BorderPolyline").closed; })
      .def_property_readonly("length", [](py::handle b) {
        return initialised<BorderPolyline>(b, "BorderPolyline").length;
      });

  py::class_<Abstraction, std::shared_ptr<Abstraction>>(m, "Abstraction")
      .def_property_readonly("region_count",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");
                               return a.graph.region_count;
                             })
      .def_property_readonly("labels",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");

                               return new_vector<int>(a.graph.labels.size(), a.graph.labels.data());
                             })
      .def_property_readonly("anchors",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");

                               return new_vector<int>(a.anchor_vertex.size(),
                                                      a.anchor_vertex.data());
                             })
      .def_property_readonly(
          "anchor_positions",
          [](py::handle a) { return initialised<Abstraction>(a, "Abstraction").anchor_position; })
      .def_property_readonly("anchor_fixed",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");

                               auto out = new_vector<bool>(a.anchor_fixed.size());
                               for (size_t i = 0; i < a.anchor_fixed.size(); ++i)
                                 out.mutable_at(py::ssize_t(i)) = a.anchor_fixed[i];
                               return out;
                             })
      .def_property_readonly(
          "adjacency",
          [](py::handle self) {
            const Abstraction& a = initialised<Abstraction>(self, "Abstraction");

            py::array_t<int> out({py::ssize_t(a.graph.adjacency.size()), py::ssize_t(2)});
            for (size_t i = 0; i < a.graph.adjacency.size(); ++i) {
              out.mutable_at(py::ssize_t(i), 0) = a.graph.adjacency[i].i;
              out.mutable_at(py::ssize_t(i), 1) = a.graph.adjacency[i].j;
            }
            return out;
          })
      .def_property_readonly("border_lengths",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");

                               auto out = new_vector<double>(a.graph.adjacency.size());
                               for (size_t i = 0; i < a.graph.adjacency.size(); ++i)
                                 out.mutable_at(py::ssize_t(i)) = a.graph.adjacency[i].length;
                               return out;
                             })
      .def_property_readonly(
          "region_normals",
          [](py::handle a) { return initialised<Abstraction>(a, "Abstraction").plane_normal; })
      .def_property_readonly(
          "region_centroids",
          [](py::handle a) { return initialised<Abstraction>(a, "Abstraction").plane_centroid; })
      .def_property_readonly("region_areas",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");
                               return a.graph.region_area;
                             })
      .def_property_readonly(
          "coarse_triangles",
          [](py::handle self) {
            const Abstraction& a = initialised<Abstraction>(self, "Abstraction");

            py::array_t<int> out({py::ssize_t(a.triangles.size()), py::ssize_t(3)});
            for (size_t i = 0; i < a.triangles.size(); ++i)
              for (int k = 0; k < 3; ++k)
                out.mutable_at(py::ssize_t(i), k) = a.triangles[i][size_t(k)];
            return out;
          })
      .def_property_readonly("coarse_triangle_regions",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");

                               return new_vector<int>(a.triangle_region.size(),
                                                      a.triangle_region.data());
                             })
      .def_property_readonly("coarse_edges",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");

                               py::array_t<int> out({py::ssize_t(a.edges.size()), py::ssize_t(4)});
                               for (size_t i = 0; i < a.edges.size(); ++i) {
                                 out.mutable_at(py::ssize_t(i), 0) = a.edges[i].a;
                                 out.mutable_at(py::ssize_t(i), 1) = a.edges[i].b;
                                 out.mutable_at(py::ssize_t(i), 2) = a.edges[i].region;
                                 out.mutable_at(py::ssize_t(i), 3) = a.edges[i].other;
                               }
                               return out;
                             })
      .def_property_readonly("borders",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");
                               return a.graph.borders;
                             })
      .def_property_readonly("corners",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");
                               return a.graph.corners;
                             })
      .def_property_readonly("region_anchors",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");
                               return a.region_anchors;
                             })
      .def_property_readonly("folded_regions",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");
                               return a.folded_regions;
                             })
      .def_property_readonly("fold_warning",
                             [](py::handle self) {
                               const Abstraction& a = initialised<Abstraction>(self, "Abstraction");
                               return a.fold_warning;
                             })
      .def_property_readonly("warnings", [](py::handle a) {
        return initialised<Abstraction>(a, "Abstraction").warnings;
      });

  m.def(
      "abstract",
      [](VRef V_in, FRef F_in, const std::vector<int>& labels, double chord_tolerance,
         const std::vector<std::string>& names) {
        const MatrixX3d V = V_in;  // copies, as in segment_vsa
        const MatrixX3i F = F_in;
        check_arrays(V, F);
        py::gil_scoped_release release;
        SurfaceTopology topo(F, int(V.rows()));
        AbstractionOptions o;
        o.chord_tolerance = chord_tolerance;
        o.label_names = names;
        return std::make_shared<Abstraction>(build_abstraction(V, F, topo, labels, o));
      },
      py::arg("V"), py::arg("F"), py::arg("labels"), py::arg("chord_tolerance") = 0.2,
      py::arg("names") = std::vector<std::string>{});
}

}  // namespace lanteri::bindings
