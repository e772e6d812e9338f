#include "sim/core/error.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

void addWorldSourceOptions(CLI::App& app, WorldSourceOptions& o) {
  app.add_option("--world", o.worlds, "World folder (repeatable; docs/worlds.md)");
  app.add_option("--connectivity", o.connectivity,
                 "Matterport3D-style connectivity folder (instead of --world)");
  app.add_option("--scenes", o.scenes,
                 "With --connectivity: folder with <scan>/<scan>.glb (or .obj, .ply) meshes");
  app.add_option("--scene-up", o.scene_up, "Up axis of the --scenes meshes: y (default) or z");
}

}  // namespace navbridge::tools
