#include "tools/navbridge/eval_setup.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <set>
#include <string>
#include <thread>

#include "bridge/run/agent_factory.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "sim/scene.h"
#include "tools/navbridge/mpi_session.h"

namespace navbridge::tools {

namespace fs = std::filesystem;

void addEvalSetupOptions(CLI::App& app, EvalSetupOptions& o, bool curves) {
  addWorldSourceOptions(app, o);
  app.add_option("--episodes", o.episodes, "Episode files (R2R / RxR JSON or JSON Lines)");
  app.add_option("--episode-set", o.episode_sets,
                 "Episode sets of the worlds by name (e.g. val_seen_r2r), from world.yaml");
  app.add_option("--agent", o.agent, bridge::AgentFactory::kHelp)->default_val("oracle");
  if (curves) {
    app.add_option("--mode", o.modes, "kinematic or physics (repeatable: one curve each)")
        ->required();
    app.add_option("--robot", o.robots, "Robot body (configs/robots/*.yaml; repeatable)")
        ->required();
  } else {
    app.add_option("--mode", o.mode, "teleport, kinematic or physics")->default_val("physics");
    app.add_option("--robot", o.robot,
                   "Robot body (configs/robots/*.yaml); required unless teleport");
  }
  app.add_option("--planner", o.planner, "Planner settings YAML (configs/planner/*.yaml)");
  app.add_option("--controller", o.controller,
                 "Controller settings YAML (configs/controller/*.yaml)");
  app.add_option("--noise", o.noise,
                 "Noise profile (configs/noise/*.yaml): actuation, slip, drift, localisation and "
                 "start-pose noise; kinematic and physics modes (docs/robustness.md)");
  app.add_option("--seed", o.seed, "Run seed (every draw is seeded from it and the episode id)")
      ->default_val(1);
  app.add_option("--max-episodes", o.max_episodes, "Run at most this many episodes (of a shard)");
  app.add_option("--max-actions", o.max_actions, "Agent actions per episode before it is stopped")
      ->default_val(30);
  app.add_option("--threads", o.threads,
                 "Worker threads (0: all cores, divided among the MPI ranks of a machine); "
                 "records do not depend on it")
      ->default_val(0);
  app.add_option("--shard", o.shard,
                 "Run only shard i of K (i/K, e.g. 0/4) of the episodes, chosen by episode id; "
                 "join the shards with `navbridge merge`");
  app.add_flag("--mpi", o.mpi,
               "Run as one rank of `mpirun -np K navbridge ...`: each rank takes its shard, "
               "rank 0 merges into --out");
  app.add_flag("--quiet", o.quiet, "No progress bar");
}

EvalSetup loadEvalSetup(const EvalSetupOptions& o) {
  EvalSetup s;
  bridge::EvalOptions& eo = s.options;
  eo.bridge.mode = bridge::parseBridgeMode(o.mode);
  eo.bridge.max_actions = o.max_actions;
  eo.agent = o.agent;
  eo.seed = o.seed;
  eo.max_episodes = o.max_episodes;
  eo.threads = o.threads;
  if (o.threads < 0) throw InputError("--threads", "", "must be 0 (all cores) or more");
  if (!o.shard.empty()) {
    if (o.mpi) throw InputError("--shard", "", "--mpi chooses the shards itself");
    eo.shard = bridge::parseShard(o.shard);
  }
  eo.progress = !o.quiet && isatty(2);
  if (!o.planner.empty()) eo.bridge.planner = bridge::loadPlannerConfig(o.planner);
  if (!o.controller.empty()) eo.bridge.controller = bridge::loadControllerConfig(o.controller);
  if (!o.noise.empty()) {
    eo.bridge.noise = bridge::loadNoiseConfig(o.noise);
    if (eo.bridge.mode == bridge::BridgeMode::kTeleport)
      throw InputError("--noise", "",
                       "teleport mode has no body to be noisy: use kinematic or physics");
  }
  const bool embodied = eo.bridge.mode != bridge::BridgeMode::kTeleport;
  if (embodied && o.robot.empty())
    throw InputError("--robot", "", "required in " + o.mode + " mode");
  if (!o.robot.empty()) s.body = sim::loadBodySpec(o.robot);
  eo.robot_name = s.body.name;
  // What `navbridge report` needs to draw maps of the run.
  for (const auto& w : o.worlds) eo.worlds.push_back(fs::absolute(w).lexically_normal().string());
  if (!o.robot.empty()) eo.robot_file = fs::absolute(o.robot).lexically_normal().string();
  checkWorldSource(o);
  for (const auto& f : o.episodes) {
    auto more = bridge::loadEpisodes(f);
    s.episodes.insert(s.episodes.end(), more.begin(), more.end());
  }
  for (const auto& set : o.episode_sets) {
    if (o.worlds.empty()) throw InputError("--episode-set", "", "needs --world");
    bool found = false;
    for (const auto& dir : o.worlds) {
      bridge::WorldLoadOptions wo;
      wo.load_mesh = false;
      const bridge::World w = bridge::loadWorld(dir, wo);
      if (!w.spec.episodes.count(set)) continue;
      found = true;
      auto more = bridge::loadEpisodes(w.episodesPath(set));
      s.episodes.insert(s.episodes.end(), more.begin(), more.end());
    }
    if (!found) throw InputError("--episode-set", "", "no world given has a set named " + set);
  }
  if (s.episodes.empty())
    throw InputError("--episodes", "", "no episodes given (or none in the sets)");
  const bool physics = eo.bridge.mode == bridge::BridgeMode::kPhysics;
  if (!o.worlds.empty()) {
    s.worlds = bridge::EvalWorlds::fromWorldDirs(o.worlds, s.body, embodied, physics);
  } else {
    std::vector<std::string> scans;
    for (const auto& e : s.episodes) scans.push_back(e.scan);
    s.worlds = bridge::EvalWorlds::fromConnectivity(o.connectivity, o.scenes, o.scene_up, scans,
                                                    s.body, embodied, physics);
  }
  return s;
}

// The scenes to render, loaded here (EvalWorlds keeps only collision and physics structures).
std::shared_ptr<const bridge::ObservationRendering> makeRendering(
    const WorldSourceOptions& src, const std::vector<bridge::Episode>& episodes,
    const bridge::ObservationConfig& config) {
  auto rendering = std::make_shared<bridge::ObservationRendering>(config);
  std::set<std::string> scans;
  for (const auto& e : episodes) scans.insert(e.scan);
  if (!src.worlds.empty()) {
    for (const auto& dir : src.worlds) {
      bridge::World w = bridge::loadWorld(dir);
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
      const std::filesystem::path p = std::filesystem::path(src.scenes) / scan / (scan + ext);
      if (std::filesystem::exists(p)) {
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

void renderForAgent(const EvalSetupOptions& o, EvalSetup& setup) {
  const auto features = bridge::AgentFactory::viewsNeeded(o.agent);
  if (!features) return;
  bridge::ObservationConfig config;
  config.render.width = features->width;
  config.render.height = features->height;
  config.render.vfov_deg = features->vfov_deg;
  config.features = features->extractor;
  setup.options.bridge.rendering = makeRendering(o, setup.episodes, config);
  if (std::abs(setup.body.camera_height_m - features->camera_height_m) > 1e-6) {
    std::fprintf(stderr,
                 "navbridge: note: the agent's views were rendered for a camera %.2f m high in "
                 "training; this body's camera is %.2f m high\n",
                 features->camera_height_m, setup.body.camera_height_m);
  }
}

namespace {

// Ranks on this machine, as OpenMPI tells them (1 when not under mpirun).
int localRanks() {
  const char* n = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  const int k = n ? std::atoi(n) : 1;
  return k > 0 ? k : 1;
}

}  // namespace

bridge::EvalSummary runEvalDistributed(const EvalSetup& setup, bridge::EvalOptions options,
                                       const std::string& out_dir, const MpiSession* mpi) {
  if (!mpi) return bridge::runEvaluation(setup.worlds, setup.episodes, options, out_dir);
  const MpiSession& session = *mpi;
  const int k = session.size();
  const int r = session.rank();
  options.shard = {r, k};
  if (options.threads == 0) {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    options.threads = std::max(1, cores / localRanks());
  }
  if (r != 0) options.progress = false;
  auto rankDir = [&](int i) {
    return (fs::path(out_dir) / "shards" /
            ("rank-" + std::to_string(i) + "-of-" + std::to_string(k)))
        .string();
  };
  if (!options.resume && fs::exists(fs::path(out_dir) / "episodes.jsonl")) {
    throw InputError((fs::path(out_dir) / "episodes.jsonl").string(), "",
                     "exists already: use --resume to continue that run, or another --out");
  }
  bridge::EvalSummary summary;
  try {
    summary = bridge::runEvaluation(setup.worlds, setup.episodes, options, rankDir(r));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "navbridge: rank %d of %d failed: %s\n", r, k, e.what());
    session.abort(dynamic_cast<const InputError*>(&e) ? 2 : 1);
  }
  session.barrier();
  if (r == 0) {
    std::vector<std::string> dirs;
    for (int i = 0; i < k; ++i) dirs.push_back(rankDir(i));
    summary = bridge::mergeRuns(dirs, out_dir);
  }
  session.barrier();
  return summary;
}

}  // namespace navbridge::tools
