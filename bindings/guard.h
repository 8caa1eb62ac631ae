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

// The Stylizer behind `self`, or a clear Python error. Methods take `self` as a handle because a
// pybind11 instance made by `Stylizer.__new__` alone holds uninitialised memory, not a null.
inline Stylizer& checked(py::handle self) {
  if (!py::isinstance<Stylizer>(self)) throw py::type_error("expected a Stylizer");
  auto* instance = reinterpret_cast<py::detail::instance*>(self.ptr());
  auto held = instance->get_value_and_holder(py::detail::get_type_info(typeid(Stylizer)));
  if (!held.holder_constructed())
    throw py::type_error(
        "this Stylizer was never set up: create it with Stylizer(V, F, labels, landmarks)");
  Stylizer* s = held.value_ptr<Stylizer>();
  if (stylizers_updating().count(s))
    throw std::runtime_error(
        "this Stylizer is inside update() in another thread: a Stylizer is used by one thread at "
        "a time (give each thread its own, or guard it with a lock)");
  return *s;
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
