// `measure`: the eye-socket depth, Lanteri and plane measurements of core/measure, as a dict.
#include "bindings.h"
#include "measure/measure.h"

namespace lanteri::bindings {

void bind_measure(py::module_& m) {
  // The dict is parsed from measurements_json, so Python and `lanteri measure --json` share one
  // format by construction.
  m.def(
      "measure",
      [](VRef V, FRef F, const std::map<std::string, Landmark>& landmarks,
         std::optional<MatrixX3d> reference, std::optional<std::vector<int>> labels) {
        std::string text;
        {
          // Copies, taken with the GIL held: another thread may change the arrays meanwhile.
          const MatrixX3d Vd = V;
          const MatrixX3i Fi = F;
          py::gil_scoped_release release;
          text = measurements_json(measure(Vd, Fi, landmarks, reference ? &*reference : nullptr,
                                           labels ? &*labels : nullptr));
        }
        return py::module_::import("json").attr("loads")(text);
      },
      py::arg("V"), py::arg("F"), py::arg("landmarks"), py::arg("reference") = py::none(),
      py::arg("labels") = py::none());
}

}  // namespace lanteri::bindings
