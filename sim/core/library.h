#pragma once

// Loading a navbridge library at run time (dlopen), for the heavy parts a process loads only
// when it uses them: the MARVAL agent (libtorch), the MatterSim module's bodies.

#include <string>

namespace navbridge {

/// Loads `file_name` from the folder of the shared object that holds `anchor` (a function of
/// the caller's library: navbridge's libraries are all built into build/lib), process-wide
/// (RTLD_GLOBAL, so its exceptions and RTTI resolve to the one copy), and returns its symbol
/// `entry`. On failure returns null and sets `error` to the loader's message. Thread-safe; a
/// library is loaded once however often it is asked for.
void* loadLibraryEntry(const void* anchor, const char* file_name, const char* entry,
                       std::string& error);

}  // namespace navbridge
