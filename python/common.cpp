#include "python/common.h"

#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::python {

namespace py = pybind11;

void registerExceptions(py::module_& m) {
  (void)m;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      // Python decodes the message as UTF-8: bytes from a bad input are escaped, never a
      // UnicodeDecodeError in place of the error.
      PyErr_SetString(PyExc_ValueError, escapeInvalidUtf8(e.what()).c_str());
    }
  });
}

}  // namespace navbridge::python
