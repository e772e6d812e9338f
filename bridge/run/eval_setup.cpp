#include "bridge/run/eval_setup.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "bridge/run/agent_factory.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "sim/render/render.h"
#include "sim/scene.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

EvalOptions evalOptions(const EvalSettings& o, sim::BodySpec& body) {
  EvalOptions eo;
  eo.bridge.mode = parseBridgeMode(o.mode);
  eo.bridge.max_actions = o.max_actions;
  eo.agent = o.agent;
  eo.seed = o.seed;
  eo.max_episodes = o.max_episodes;
  eo.threads = o.threads;
  if (o.threads < 0) throw InputError("--threads", "", "must be 0 (all cores) or more");
  if (!o.shard.empty()) {
    if (o.mpi) throw InputError("--shard", "", "--mpi chooses the shards itself");
    eo.shard = parseShard(o.shard);
  }
  eo.progress = !o.quiet && isatty(2);
  if (!o.planner.empty()) eo.bridge.planner = loadPlannerConfig(o.planner);
  if (!o.controller.empty()) eo.bridge.controller = loadControllerConfig(o.controller);
  if (!o.noise.empty()) {
    eo.bridge.noise = loadNoiseConfig(o.noise);
    if (eo.bridge.mode == BridgeMode::kTeleport)
      throw InputError("--noise", "",
                       "teleport mode has no body to be noisy: use kinematic or physics");
  }
  if (eo.bridge.mode != BridgeMode::kTeleport && o.robot.empty())
    throw InputError("--robot", "", "required in " + o.mode + " mode");
  if (!o.robot.empty()) body = sim::loadBodySpec(o.robot);
  eo.robot_name = body.name;
  // What `navbridge report` needs to draw maps of the run.
  for (const auto& w : o.worlds) eo.worlds.push_back(fs::absolute(w).lexically_normal().string());
  if (!o.robot.empty()) eo.robot_file = fs::absolute(o.robot).lexically_normal().string();
  return eo;
}

EvalSetup loadEvalSetup(const EvalSettings& o) {
  EvalSetup s;
  s.options = evalOptions(o, s.body);
  checkWorldSource(o);
  for (const auto& f : o.episodes) {
    auto more = loadEpisodes(f);
    s.episodes.insert(s.episodes.end(), more.begin(), more.end());
  }
  for (const auto& set : o.episode_sets) {
    if (o.worlds.empty()) throw InputError("--episode-set", "", "needs --world");
    bool found = false;
    for (const auto& dir : o.worlds) {
      WorldLoadOptions wo;
      wo.load_mesh = false;
      const World w = loadWorld(dir, wo);
      if (!w.spec.episodes.count(set)) continue;
      found = true;
      auto more = loadEpisodes(w.episodesPath(set));
      s.episodes.insert(s.episodes.end(), more.begin(), more.end());
    }
    if (!found) throw InputError("--episode-set", "", "no world given has a set named " + set);
  }
  if (s.episodes.empty())
    throw InputError("--episodes", "", "no episodes given (or none in the sets)");
  const bool embodied = s.options.bridge.mode != BridgeMode::kTeleport;
  const bool physics = s.options.bridge.mode == BridgeMode::kPhysics;
  if (!o.worlds.empty()) {
    s.worlds = EvalWorlds::fromWorldDirs(o.worlds, s.body, embodied, physics);
  } else {
    std::vector<std::string> scans;
    for (const auto& e : s.episodes) scans.push_back(e.scan);
    s.worlds = EvalWorlds::fromConnectivity(o.connectivity, o.scenes, o.scene_up, scans, s.body,
                                            embodied, physics);
  }
  return s;
}

// The scenes to render, loaded here (EvalWorlds keeps only collision and physics structures).
std::shared_ptr<const ObservationRendering> makeRendering(const WorldSource& src,
                                                          const std::vector<Episode>& episodes,
                                                          const ObservationConfig& config) {
  auto rendering = std::make_shared<ObservationRendering>(config);
  std::set<std::string> scans;
  for (const auto& e : episodes) scans.insert(e.scan);
  if (!src.worlds.empty()) {
    for (const auto& dir : src.worlds) {
      World w = loadWorld(dir);
      if (!scans.count(w.name())) continue;
      rendering->addScene(w.name(), std::make_shared<const sim::Scene>(std::move(*w.scene)));
    }
    return rendering;
  }
  if (src.scenes.empty()) throw InputError("--scenes", "", "--render needs scene meshes");
  sim::SceneLoadOptions so;
  so.up_axis = sim::parseUpAxis(src.scene_up, "--scene-up", "");
  for (const auto& scan : scans) {
    std::string mesh;
    for (const char* ext : {".glb", ".gltf", ".obj", ".ply"}) {
      const fs::path p = fs::path(src.scenes) / scan / (scan + ext);
      if (fs::exists(p)) {
        mesh = p.string();
        break;
      }
    }
    if (mesh.empty()) {
      throw InputError(src.scenes, "", "no mesh " + scan + "/" + scan + ".glb (or .obj, .ply)");
    }
    rendering->addScene(scan, std::make_shared<const sim::Scene>(sim::loadScene(mesh, so)));
  }
  return rendering;
}

std::shared_ptr<const ObservationRendering> observationRendering(
    const EvalSettings& o, const std::vector<Episode>& episodes, const sim::BodySpec& body) {
  if (o.render) {
    ObservationConfig config;
    if (!o.render_config.empty()) config.render = sim::loadRenderConfig(o.render_config);
    config.features = o.features;
    return makeRendering(o, episodes, config);
  }
  if (!o.render_config.empty()) throw InputError("--render-config", "", "needs --render");
  const auto features = AgentFactory::viewsNeeded(o.agent);
  if (!features) return nullptr;
  ObservationConfig config;
  config.render.width = features->width;
  config.render.height = features->height;
  config.render.vfov_deg = features->vfov_deg;
  config.features = features->extractor;
  auto rendering = makeRendering(o, episodes, config);
  if (std::abs(body.camera_height_m - features->camera_height_m) > 1e-6) {
    std::fprintf(stderr,
                 "navbridge: note: the agent's views were rendered for a camera %.2f m high in "
                 "training; this body's camera is %.2f m high\n",
                 features->camera_height_m, body.camera_height_m);
  }
  return rendering;
}

}  // namespace navbridge::bridge
