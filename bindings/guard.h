// Safety of the Stylizer binding: an instance used before it was set up, or from a second thread
// while an update() runs without the GIL, raises instead of reading freed or half-written state.
//
// Every method runs with the GIL held except update(), which releases it for the solve. So the
// only overlap possible is one thread inside update() and another calling anything on the same
// Stylizer; the set of Stylizers inside update() is read and written under the GIL only.
#pragma once

#include <unordered_set>

#include "bindings.h"
#include "stylizer.h"

namespace lanteri::bindings {

inline std::unordered_set<const Stylizer*>& stylizers_updating() {
  static std::unordered_set<const Stylizer*> updating;
  return updating;
}

// The C++ object behind `self`, or a TypeError if it was made by `__new__` alone (a pybind11
// instance then holds uninitialised memory, not a null).
template <typename T>
T& initialised(py::handle self, const char* what) {
  if (!py::isinstance<T>(self)) throw py::type_error(std::string("expected a ") + what);
  auto* instance = reinterpret_cast<py::detail::instance*>(self.ptr());
  auto held = instance->get_value_and_holder(py::detail::get_type_info(typeid(T)));
  if (!held.instance_registered())  // set by __init__, or when C++ hands the object out
    throw py::type_error(std::string("this ") + what +
                         " was never set up: get one from the "
                         "functions that return it");
  return *held.template value_ptr<T>();
}

// The Stylizer behind `self`, or a clear Python error.
inline Stylizer& checked(py::handle self) {
  Stylizer& s = initialised<Stylizer>(self, "Stylizer");
  if (stylizers_updating().count(&s))
    throw std::runtime_error(
        "this Stylizer is inside update() in another thread: a Stylizer is used by one thread at "
        "a time (give each thread its own, or guard it with a lock)");
  return s;
}

// Marks a Stylizer as updating for its lifetime; construct and destroy it with the GIL held.
class UpdatingScope {
 public:
  explicit UpdatingScope(const Stylizer& s) : s_(&s) { stylizers_updating().insert(s_); }
  ~UpdatingScope() { stylizers_updating().erase(s_); }
  UpdatingScope(const UpdatingScope&) = delete;
  UpdatingScope& operator=(const UpdatingScope&) = delete;

 private:
  const Stylizer* s_;
};

}  // namespace lanteri::bindings
