#pragma once

// Which world folders a path names, for both Python modules (no library needed).

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace navbridge::python {

/// The world folders a path names (itself, or its subfolders with world.yaml); empty when it is
/// not a world folder nor a folder of them.
inline std::vector<std::string> worldDirsOf(const std::string& path) {
  namespace fs = std::filesystem;
  std::vector<std::string> dirs;
  if (fs::exists(fs::path(path) / "world.yaml")) return {path};
  if (!fs::is_directory(path)) return dirs;
  for (const auto& entry : fs::directory_iterator(path)) {
    if (entry.is_directory() && fs::exists(entry.path() / "world.yaml")) {
      dirs.push_back(entry.path().string());
    }
  }
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

}  // namespace navbridge::python
