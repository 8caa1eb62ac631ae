// The `_core` extension: one bind_<area> call per stage of the pipeline.
#include "bindings.h"

PYBIND11_MODULE(_core, m) {
  m.doc() = "Lanteri's native core (private: use the `lanteri` package)";
  lanteri::bindings::bind_mesh(m);
  lanteri::bindings::bind_regions(m);
  lanteri::bindings::bind_stylizer(m);
  lanteri::bindings::bind_look(m);
  lanteri::bindings::bind_measure(m);
}
