#include "python/worlds.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>

#include "python/world_dirs.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"

namespace navbridge::python {

namespace fs = std::filesystem;

std::vector<std::string> graphFilesBeside(const std::string& path) {
  std::vector<std::string> scans;
  if (fs::exists(fs::path(path) / "world.yaml") || !fs::is_directory(path)) return scans;
  const std::string suffix = "_connectivity.json";
  for (const auto& e : fs::directory_iterator(path)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      scans.push_back(name.substr(0, name.size() - suffix.size()));
    }
  }
  std::sort(scans.begin(), scans.end());
  return scans;
}

std::shared_ptr<const bridge::EvalWorlds> sharedWorlds(const std::string& path,
                                                       const std::string& scenes_dir,
                                                       const std::string& robot_yaml,
                                                       bool need_scene, bool need_physics,
                                                       const std::string& only_scan) {
  static std::mutex mutex;
  static std::map<std::string, std::weak_ptr<const bridge::EvalWorlds>> cache;
  const std::string key = path + "\n" + scenes_dir + "\n" + robot_yaml + "\n" +
                          (need_scene ? "s" : "-") + (need_physics ? "p" : "-") + "\n" + only_scan;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto hit = cache[key].lock()) return hit;
  sim::BodySpec body;
  if (!robot_yaml.empty()) body = sim::loadBodySpec(robot_yaml);
  const auto dirs = worldDirsOf(path);
  std::shared_ptr<const bridge::EvalWorlds> worlds;
  if (!dirs.empty()) {
    bridge::EvalWorlds loaded =
        bridge::EvalWorlds::fromWorldDirs(dirs, body, need_scene, need_physics);
    // Graphs kept beside the world folders (clients list Matterport3D scans they never run on).
    const std::vector<std::string> extra = graphFilesBeside(path);
    if (!extra.empty()) loaded.addGraphs(path, extra, body);
    worlds = std::make_shared<const bridge::EvalWorlds>(std::move(loaded));
  } else {
    if (!fs::exists(fs::path(path) / "scans.txt")) {
      throw InputError(path, "",
                       "not a connectivity folder (no scans.txt), a world folder (no world.yaml) "
                       "or a folder of worlds");
    }
    std::vector<std::string> scans;
    if (need_scene) {
      scans = only_scan.empty() ? bridge::NavGraphSet::load(path).scanIds()
                                : std::vector<std::string>{only_scan};
    }
    // One scan's mesh comes with that scan's graph only (the others are in the graphs-only
    // worlds already).
    worlds = std::make_shared<const bridge::EvalWorlds>(bridge::EvalWorlds::fromConnectivity(
        path, scenes_dir, "z", scans, body, need_scene, need_physics, !only_scan.empty()));
  }
  cache[key] = worlds;
  return worlds;
}

std::string worldFolderMissing(const std::string& path, const std::string& scan) {
  return "scan " + scan +
         " has no mesh: " + (fs::path(path) / (scan + "_connectivity.json")).string() +
         " is its graph only, and no world folder in " + path +
         " (looked for a subfolder whose world.yaml is named " + scan +
         ") brings its scene; an embodied episode or an image needs one";
}

std::string scanMeshPath(const std::string& scenes_dir, const std::string& scan) {
  std::string looked;
  for (const char* ext : {".glb", ".gltf", ".obj", ".ply"}) {
    const fs::path p = fs::path(scenes_dir) / scan / (scan + ext);
    if (fs::exists(p)) return p.string();
    looked += (looked.empty() ? "" : ", ") + p.string();
  }
  throw InputError(scenes_dir.empty() ? "setDatasetPath" : scenes_dir, "",
                   "no mesh " + scan + "/" + scan + ".glb (or .gltf, .obj, .ply) for scan " + scan +
                       ", which an embodied episode or an image needs; looked for " + looked +
                       " (the dataset folder is setDatasetPath's)");
}

}  // namespace navbridge::python
