// The `_core` extension: one bind_<area> call per stage of the pipeline.
#include <string>

#include "bindings.h"

namespace {

namespace py = pybind11;

// pybind11 before 2.12 reads numpy arrays through numpy 1's C layouts: under numpy 2 some arrays
// come back scrambled and some calls crash Python. Refuse to load there, and say what to do.
void require_a_numpy_the_bindings_read() {
#if PYBIND11_VERSION_MAJOR == 2 && PYBIND11_VERSION_MINOR < 12
  const auto version = py::module_::import("numpy").attr("__version__").cast<std::string>();
  if (std::stoi(version) >= 2)
    throw py::import_error("Lanteri's core was built with pybind11 " PYBIND11_TOSTRING(
        PYBIND11_VERSION_MAJOR) "." PYBIND11_TOSTRING(PYBIND11_VERSION_MINOR) ", which cannot "
        "read numpy 2 arrays, and this Python has numpy " + version + ": use numpy 1 here "
        "(pip install 'numpy<2') or build Lanteri against pybind11 2.12 or newer");
#endif
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "Lanteri's native core (private: use the `lanteri` package)";
  require_a_numpy_the_bindings_read();
  lanteri::bindings::bind_mesh(m);
  lanteri::bindings::bind_regions(m);
  lanteri::bindings::bind_stylizer(m);
  lanteri::bindings::bind_look(m);
  lanteri::bindings::bind_measure(m);
}
