// Loads the embodiment library (python/embodiment.h) for the MatterSim module.

#include <dlfcn.h>

#include <mutex>
#include <string>

#include "python/embodiment.h"
#include "sim/core/error.h"

namespace navbridge::python {
namespace {

// libnavbridge_python_embodiment.so sits beside libnavbridge_graph.so (build/lib).
std::string libraryPath() {
  const char* name = "libnavbridge_python_embodiment.so";
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&bridge::NavGraphSet::load), &info) == 0 ||
      info.dli_fname == nullptr) {
    return name;
  }
  const std::string graph = info.dli_fname;
  const std::size_t slash = graph.rfind('/');
  return (slash == std::string::npos ? std::string() : graph.substr(0, slash + 1)) + name;
}

}  // namespace

const EmbodimentLibrary& embodimentLibrary() {
  static const EmbodimentLibrary* library = nullptr;
  static std::string error;
  static std::once_flag once;
  std::call_once(once, [] {
    const std::string path = libraryPath();
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (handle == nullptr) {
      const char* why = dlerror();
      error = "cannot load " + path + ": " + (why ? why : "unknown error");
      return;
    }
    using Entry = const EmbodimentLibrary* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, "navbridge_python_embodiment"));
    if (entry == nullptr) {
      error = path + " has no navbridge_python_embodiment entry point";
      return;
    }
    library = entry();
  });
  if (library == nullptr) throw InputError("setEmbodiment", "", error);
  return *library;
}

}  // namespace navbridge::python
