#include "agent/marval_loader.h"

#include <mutex>
#include <string>

#include "sim/core/error.h"
#include "sim/core/library.h"

namespace navbridge::agent::marval {

const Library& marvalLibrary() {
  static const Library* library = nullptr;
  static std::string error;
  static std::once_flag once;
  std::call_once(once, [] {
    using Entry = const Library* (*)();
    void* entry = loadLibraryEntry(reinterpret_cast<const void*>(&marvalLibrary),
                                   "libnavbridge_marval.so", "navbridge_marval_library", error);
    if (entry != nullptr) library = reinterpret_cast<Entry>(entry)();
  });
  if (library == nullptr) throw InputError("--agent", "marval:", error);
  return *library;
}

}  // namespace navbridge::agent::marval
