#include "sim/core/library.h"

#include <dlfcn.h>

namespace navbridge {

void* loadLibraryEntry(const void* anchor, const char* file_name, const char* entry,
                       std::string& error) {
  std::string path = file_name;
  Dl_info info{};
  if (dladdr(anchor, &info) != 0 && info.dli_fname != nullptr) {
    const std::string self = info.dli_fname;
    const std::size_t slash = self.rfind('/');
    if (slash != std::string::npos) path = self.substr(0, slash + 1) + file_name;
  }
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    error = "cannot load " + path + ": " + (why ? why : "unknown error");
    return nullptr;
  }
  void* symbol = dlsym(handle, entry);
  if (symbol == nullptr) error = path + " has no entry point " + entry;
  return symbol;
}

}  // namespace navbridge
