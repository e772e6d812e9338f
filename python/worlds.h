#pragma once

// Worlds shared by the whole Python process (both modules).

#include <memory>
#include <string>
#include <vector>

#include "bridge/run/evaluation.h"

namespace navbridge::python {

/// Worlds from one path: a navbridge world folder (world.yaml), a folder of world folders (with
/// any graphs beside them, graph only: graphFilesBeside), or a Matterport3D connectivity folder
/// (scans.txt). Meshes are loaded only when `need_scene`, from
/// the world folders or, for a connectivity folder, from `<scenes_dir>/<scan>/<scan>.glb`: for
/// `only_scan` when it is given, else for every listed scan. Loaded once per (path, robot, mode,
/// scan) and shared by the whole process, like MatterSim's NavGraph singleton; the result is
/// immutable.
std::shared_ptr<const bridge::EvalWorlds> sharedWorlds(const std::string& path,
                                                       const std::string& scenes_dir,
                                                       const std::string& robot_yaml,
                                                       bool need_scene, bool need_physics,
                                                       const std::string& only_scan = "");

/// The scans of the `<scan>_connectivity.json` files in a folder of world folders (graphs kept
/// beside the worlds, loaded graph-only with them), sorted; empty for a world folder itself.
std::vector<std::string> graphFilesBeside(const std::string& path);

/// The message for a graph-only scan of a folder of worlds (graphFilesBeside) that a body or an
/// image needs: it names the scan, its graph file and where a world folder was looked for.
std::string worldFolderMissing(const std::string& path, const std::string& scan);

/// The mesh of `scan` in a Matterport3D-style dataset folder: the first of
/// `<scenes_dir>/<scan>/<scan>.glb`, `.gltf`, `.obj`, `.ply` that exists (EvalWorlds'
/// order). Throws InputError naming the scan and every path looked for when there is none.
std::string scanMeshPath(const std::string& scenes_dir, const std::string& scan);

}  // namespace navbridge::python
