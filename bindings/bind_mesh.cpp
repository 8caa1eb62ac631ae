#include "bindings.h"
#include "mesh/builtin.h"

namespace lanteri::bindings {

void bind_mesh(py::module_& m) {
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  m.def(
      "load_mesh",
      [](const std::string& path) {
        TriangleMesh mesh = load_mesh(path);
        return py::make_tuple(mesh.V, mesh.F, mesh.source_polygon);
      },
      py::arg("path"), "Reads OBJ/PLY/STL/OFF: (V, F, source_polygon), file vertex order kept.");

  m.def(
      "save_mesh",
      [](const std::string& path, VRef V, FRef F, std::optional<std::vector<int>> regions) {
        save_mesh(path, V, F, regions ? &*regions : nullptr);
      },
      py::arg("path"), py::arg("V"), py::arg("F"), py::arg("regions") = py::none());

  m.def(
      "check_mesh",
      [](VRef V_in, FRef F_in) {
        // Copies, taken with the GIL held; the analysis runs without it (1 s at 375k vertices:
        // Blender's UI thread keeps drawing while a worker thread checks a mesh).
        const MatrixX3d V = V_in;
        const MatrixX3i F = F_in;
        check_arrays(V, F);
        const MeshReport r = [&] {
          py::gil_scoped_release release;
          SurfaceTopology topo(F, int(V.rows()));
          return analyze_mesh(V, F, topo);
        }();
        py::dict d;
        d["vertices"] = r.vertices;
        d["faces"] = r.faces;
        d["degenerate_faces"] = r.degenerate_faces;
        d["nonmanifold_edges"] = r.nonmanifold_edges;
        d["nonmanifold_vertices"] = r.nonmanifold_vertices;
        d["inconsistent_edges"] = r.inconsistent_edges;
        d["components"] = r.components;
        d["loose_vertices"] = r.loose_vertices;
        d["boundary_edges"] = r.boundary_edges;
        d["manifold"] = r.manifold();
        d["warnings"] = r.warnings();
        d["notes"] = r.notes();
        return d;
      },
      py::arg("V"), py::arg("F"));

  m.def(
      "builtin_head",
      [](int subdivisions) {
        BuiltinHead h = builtin_head(subdivisions);
        return py::make_tuple(h.V, h.F, h.landmarks);
      },
      py::arg("subdivisions") = 6);
  m.attr("builtin_head_subdivisions") =
      py::make_tuple(kBuiltinHeadMinSubdivisions, kBuiltinHeadMaxSubdivisions);
}

}  // namespace lanteri::bindings
