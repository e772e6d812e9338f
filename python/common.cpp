#include "python/common.h"

#include "sim/core/error.h"

namespace navbridge::python {

namespace py = pybind11;

void registerExceptions(py::module_& m) {
  (void)m;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
}

}  // namespace navbridge::python
