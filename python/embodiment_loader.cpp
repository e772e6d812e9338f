// Loads the embodiment library (python/embodiment.h) for the MatterSim module.

#include <mutex>
#include <string>

#include "python/embodiment.h"
#include "sim/core/error.h"
#include "sim/core/library.h"

namespace navbridge::python {

const EmbodimentLibrary& embodimentLibrary() {
  static const EmbodimentLibrary* library = nullptr;
  static std::string error;
  static std::once_flag once;
  std::call_once(once, [] {
    using Entry = const EmbodimentLibrary* (*)();
    // The library sits beside libnavbridge_graph.so (build/lib), which the module links.
    void* entry =
        loadLibraryEntry(reinterpret_cast<const void*>(&bridge::NavGraphSet::load),
                         "libnavbridge_python_embodiment.so", "navbridge_python_embodiment", error);
    if (entry != nullptr) library = reinterpret_cast<Entry>(entry)();
  });
  if (library == nullptr) throw InputError("setEmbodiment", "", error);
  return *library;
}

}  // namespace navbridge::python
