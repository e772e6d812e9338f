#pragma once

// Shared pieces of the two Python modules (python/CMakeLists.txt).

#include <pybind11/pybind11.h>

namespace navbridge::python {

/// navbridge::InputError (bad arguments, unknown viewpoints, bad files) becomes ValueError with
/// the same message (MatterSim's std::invalid_argument and std::domain_error become ValueError
/// in its pybind11 module too).
void registerExceptions(pybind11::module_& m);

}  // namespace navbridge::python
