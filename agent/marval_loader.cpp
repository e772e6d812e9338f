#include "agent/marval_loader.h"

#include <dlfcn.h>

#include <mutex>
#include <string>

#include "sim/core/error.h"

namespace navbridge::agent::marval {
namespace {

std::string libraryPath() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&marvalLibrary), &info) == 0 || info.dli_fname == nullptr) {
    return "libnavbridge_marval.so";
  }
  std::string self = info.dli_fname;
  const std::size_t slash = self.rfind('/');
  return (slash == std::string::npos ? std::string() : self.substr(0, slash + 1)) +
         "libnavbridge_marval.so";
}

}  // namespace

const Library& marvalLibrary() {
  static const Library* library = nullptr;
  static std::string error;
  static std::once_flag once;
  std::call_once(once, [] {
    const std::string path = libraryPath();
    // RTLD_GLOBAL: the library's own exceptions and RTTI resolve to one copy process-wide.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (handle == nullptr) {
      const char* why = dlerror();
      error = "cannot load the MARVAL library " + path + ": " + (why ? why : "unknown error");
      return;
    }
    using Entry = const Library* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, "navbridge_marval_library"));
    if (entry == nullptr) {
      error = path + " has no navbridge_marval_library entry point";
      return;
    }
    library = entry();
  });
  if (library == nullptr) throw InputError("--agent", "marval:", error);
  return *library;
}

}  // namespace navbridge::agent::marval
