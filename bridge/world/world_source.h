#pragma once

// Where a run's scenes and graphs come from: world folders, or a Matterport3D-style
// connectivity folder with scene meshes beside it (docs/worlds.md).

#include <string>
#include <vector>

#include "sim/core/error.h"

namespace navbridge::bridge {

struct WorldSource {
  std::vector<std::string> worlds;  ///< world folders (--world).
  std::string connectivity;         ///< or a connectivity folder (--connectivity) ...
  std::string scenes;               ///< ... with <scan>/<scan>.glb meshes here (--scenes),
  std::string scene_up = "y";       ///< whose up axis is this (--scene-up).
};

/// Throws InputError unless exactly one of --world and --connectivity was given.
inline void checkWorldSource(const WorldSource& source) {
  if (source.worlds.empty() == source.connectivity.empty()) {
    throw InputError("--world/--connectivity", "",
                     "give either --world DIR... or --connectivity DIR");
  }
}

}  // namespace navbridge::bridge
