#pragma once

// Shared pieces of the two Python modules (python/CMakeLists.txt).

#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

#include "bridge/evaluation.h"
#include "sim/body_spec.h"

namespace navbridge::python {

/// navbridge::InputError (bad arguments, unknown viewpoints, bad files) becomes ValueError with
/// the same message (MatterSim's std::invalid_argument and std::domain_error become ValueError
/// in its pybind11 module too).
void registerExceptions(pybind11::module_& m);

/// Worlds from one path: a navbridge world folder (world.yaml), a folder of world folders, or a
/// Matterport3D connectivity folder (scans.txt). Meshes are loaded only when `need_scene`, from
/// the world folders or, for a connectivity folder, from `<scenes_dir>/<scan>/<scan>.glb`.
/// Loaded once per (path, robot, mode) and shared by the whole process, like MatterSim's NavGraph
/// singleton; the result is immutable.
std::shared_ptr<const bridge::EvalWorlds> sharedWorlds(const std::string& path,
                                                       const std::string& scenes_dir,
                                                       const std::string& robot_yaml,
                                                       bool need_scene, bool need_physics);

/// The world folders a path names (itself, or its subfolders with world.yaml); empty when it is
/// not a world folder nor a folder of them.
std::vector<std::string> worldDirsOf(const std::string& path);

}  // namespace navbridge::python
