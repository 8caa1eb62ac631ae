#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "look_json.h"
#include "mesh/mesh.h"
#include "progress.h"

namespace lanteri::bindings {

namespace py = pybind11;

// Row-major views of numpy inputs: no copy when the caller passes C-contiguous float64 / int32.
using VRef = Eigen::Ref<const MatrixX3d>;
using FRef = Eigen::Ref<const MatrixX3i>;

void bind_mesh(py::module_& m);
void bind_regions(py::module_& m);
void bind_stylizer(py::module_& m);
void bind_measure(py::module_& m);
void bind_look(py::module_& m);

// A Python callable progress(fraction, stage) -> bool (None or True go on) as a core Progress,
// called with the GIL taken; None gives no progress. Destroy the result with the GIL held.
inline Progress python_progress(const py::object& progress) {
  if (progress.is_none()) return {};
  return [progress](double fraction, const std::string& stage) {
    py::gil_scoped_acquire acquire;
    py::object keep = progress(fraction, stage);
    return keep.is_none() || keep.cast<bool>();
  };
}

// A Python value (dict, list, number, bool, str, None, numpy scalar) as JSON, NaN kept as NaN.
nlohmann::ordered_json to_json(py::handle h);

}  // namespace lanteri::bindings
