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

// A new 1-D numpy array of n values, copied from `data` when given. The shape goes in as a
// container so that the strides come from sizeof(T): pybind11 2.10's count constructor reads the
// element size through numpy 1's descriptor layout, which numpy 2 changed, and under numpy 2
// every label array came back scrambled (all -1).
template <class T>
py::array_t<T> new_vector(size_t n, const T* data = nullptr) {
  return py::array_t<T>(std::vector<py::ssize_t>{py::ssize_t(n)}, data);
}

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
