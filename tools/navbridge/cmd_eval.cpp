#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include "bridge/episodes.h"
#include "bridge/evaluation.h"
#include "bridge/observations.h"
#include "bridge/world.h"
#include "sim/body_spec.h"
#include "sim/error.h"
#include "sim/render.h"
#include "sim/scene.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {
namespace {

void printSummary(const bridge::EvalSummary& s) {
  std::printf("%s\n",
              fmt::format("{:<20} {:>12} {:>12}", "metric", "discrete", "continuous").c_str());
  for (const char* m : {"success", "spl", "ndtw", "navigation_error", "trajectory_length"}) {
    auto get = [&](const std::map<std::string, double>& x) {
      auto it = x.find(m);
      return it == x.end() ? std::string("-") : fmt::format("{:.4f}", it->second);
    };
    std::printf("%s\n",
                fmt::format("{:<20} {:>12} {:>12}", m, get(s.discrete), get(s.continuous)).c_str());
  }
  auto it = s.continuous.find("collisions");
  std::printf("%s\n", fmt::format("{:<20} {:>12} {:>12}", "collisions", "-",
                                  it == s.continuous.end() ? std::string("-")
                                                           : fmt::format("{:.4f}", it->second))
                          .c_str());
  std::printf("episodes: %d; discrete and continuous success differ in %d\n", s.episodes,
              s.success_disagreements);
  for (const auto& [cause, n] : s.disagreement_causes)
    std::printf("  %-20s %d\n", cause.c_str(), n);
  std::printf("action outcomes:");
  for (const auto& [k, n] : s.outcomes) std::printf(" %s %d", k.c_str(), n);
  std::printf("\n");
}

// The scenes to render, loaded here (EvalWorlds keeps only collision and physics structures).
std::shared_ptr<const bridge::ObservationRendering> makeRendering(
    const WorldSourceOptions& src, const std::vector<bridge::Episode>& episodes,
    const std::string& render_config, const std::string& features) {
  bridge::ObservationConfig config;
  if (!render_config.empty()) config.render = sim::loadRenderConfig(render_config);
  config.features = features;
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

}  // namespace

Command addEval(CLI::App& app) {
  struct Options : WorldSourceOptions {
    std::vector<std::string> episodes;
    std::vector<std::string> episode_sets;
    std::string agent = "oracle";
    std::string mode = "physics";
    std::string robot;
    std::string planner;
    std::string controller;
    std::string out;
    bool resume = false;
    std::uint64_t seed = 1;
    int max_episodes = -1;
    int max_actions = 30;
    bool quiet = false;
    bool render = false;
    std::string render_config;
    std::string features = "builtin";
  };
  auto o = std::make_shared<Options>();
  addWorldSourceOptions(app, *o);
  app.add_option("--episodes", o->episodes, "Episode files (R2R / RxR JSON or JSON Lines)");
  app.add_option("--episode-set", o->episode_sets,
                 "Episode sets of the worlds by name (e.g. val_seen_r2r), from world.yaml");
  app.add_option("--agent", o->agent,
                 "oracle, random, noisy:P (the oracle with a wrong move at probability P) or "
                 "replay:FILE (an R2R submission)")
      ->default_val("oracle");
  app.add_option("--mode", o->mode, "teleport, kinematic or physics")->default_val("physics");
  app.add_option("--robot", o->robot,
                 "Robot body (configs/robots/*.yaml); required unless teleport");
  app.add_option("--planner", o->planner, "Planner settings YAML (configs/planner/*.yaml)");
  app.add_option("--controller", o->controller,
                 "Controller settings YAML (configs/controller/*.yaml)");
  app.add_option("--out", o->out, "Run folder: episodes.jsonl and summary.json")->required();
  app.add_flag("--resume", o->resume, "Continue the run in --out, skipping finished episodes");
  app.add_option("--seed", o->seed, "Run seed (every draw is seeded from it and the episode id)")
      ->default_val(1);
  app.add_option("--max-episodes", o->max_episodes, "Run at most this many episodes");
  app.add_option("--max-actions", o->max_actions, "Agent actions per episode before it is stopped")
      ->default_val(30);
  app.add_flag("--quiet", o->quiet, "No progress bar");
  app.add_flag("--render", o->render,
               "Render the 36 views and the candidates' views at the true pose into each "
               "observation (off by default; docs/rendering.md)");
  app.add_option("--render-config", o->render_config,
                 "Renderer settings with --render (configs/render/*.yaml)");
  app.add_option("--features", o->features,
                 "View features with --render: builtin or onnx:PATH (an ONNX image encoder)")
      ->default_val("builtin");
  app.footer(
      "Modes: teleport jumps to the chosen node (Matterport3D); kinematic follows the planned,\n"
      "collision-checked path exactly; physics drives the Bullet body along it. Discrete metrics\n"
      "are computed on the localised node path, continuous ones on the true trajectory\n"
      "(docs/eval.md).");
  return [o] {
    bridge::EvalOptions eo;
    eo.bridge.mode = bridge::parseBridgeMode(o->mode);
    eo.bridge.max_actions = o->max_actions;
    eo.agent = o->agent;
    eo.seed = o->seed;
    eo.resume = o->resume;
    eo.max_episodes = o->max_episodes;
    eo.progress = !o->quiet && isatty(2);
    if (!o->planner.empty()) eo.bridge.planner = bridge::loadPlannerConfig(o->planner);
    if (!o->controller.empty()) eo.bridge.controller = bridge::loadControllerConfig(o->controller);
    const bool embodied = eo.bridge.mode != bridge::BridgeMode::kTeleport;
    if (embodied && o->robot.empty())
      throw InputError("--robot", "", "required in " + o->mode + " mode");
    sim::BodySpec body;
    if (!o->robot.empty()) body = sim::loadBodySpec(o->robot);
    eo.robot_name = body.name;
    checkWorldSource(*o);
    std::vector<bridge::Episode> episodes;
    for (const auto& f : o->episodes) {
      auto more = bridge::loadEpisodes(f);
      episodes.insert(episodes.end(), more.begin(), more.end());
    }
    for (const auto& set : o->episode_sets) {
      if (o->worlds.empty()) throw InputError("--episode-set", "", "needs --world");
      for (const auto& dir : o->worlds) {
        bridge::WorldLoadOptions wo;
        wo.load_mesh = false;
        const bridge::World w = bridge::loadWorld(dir, wo);
        if (!w.spec.episodes.count(set)) continue;
        auto more = bridge::loadEpisodes(w.episodesPath(set));
        episodes.insert(episodes.end(), more.begin(), more.end());
      }
    }
    if (episodes.empty())
      throw InputError("--episodes", "", "no episodes given (or none in the sets)");
    bridge::EvalWorlds worlds;
    if (!o->worlds.empty()) {
      worlds = bridge::EvalWorlds::fromWorldDirs(o->worlds, body, embodied,
                                                 eo.bridge.mode == bridge::BridgeMode::kPhysics);
    } else {
      std::vector<std::string> scans;
      for (const auto& e : episodes) scans.push_back(e.scan);
      worlds = bridge::EvalWorlds::fromConnectivity(o->connectivity, o->scenes, o->scene_up, scans,
                                                    body, embodied,
                                                    eo.bridge.mode == bridge::BridgeMode::kPhysics);
    }
    if (o->render) {
      eo.bridge.rendering = makeRendering(*o, episodes, o->render_config, o->features);
    } else if (!o->render_config.empty()) {
      throw InputError("--render-config", "", "needs --render");
    }
    const auto summary = bridge::runEvaluation(worlds, episodes, eo, o->out);
    printSummary(summary);
    return 0;
  };
}

}  // namespace navbridge::tools
