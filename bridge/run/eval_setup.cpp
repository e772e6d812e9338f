#include "bridge/run/eval_setup.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "bridge/features/feature_file.h"
#include "bridge/graph/vlnce_episodes.h"
#include "bridge/run/agent_factory.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/render/render.h"
#include "sim/scene.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

namespace {

std::string absolutePath(const std::string& p) {
  return fs::absolute(p).lexically_normal().string();
}

// A settings file as run.json records it: where it is and what it held (FNV-1a of its bytes),
// so that a resume notices a file edited in between.
std::string fileSetting(const std::string& p) {
  std::uint64_t h = 14695981039346656037ull;
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) {
    for (const char c : readFileText(p)) {
      h ^= static_cast<unsigned char>(c);
      h *= 1099511628211ull;
    }
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return absolutePath(p) + " (fnv1a " + hex + ")";
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& i : items) out += (out.empty() ? "" : ", ") + i;
  return out;
}

// What decides the records beyond EvalOptions' own fields (run.json, bridge/run/run_folder.h).
std::map<std::string, std::string> runInputs(const EvalSettings& o) {
  std::map<std::string, std::string> in;
  std::vector<std::string> files;
  for (const auto& f : o.episodes) files.push_back(fileSetting(f));
  in["episodes"] = joined(files);
  in["episode_sets"] = joined(o.episode_sets);
  std::vector<std::string> worlds;
  for (const auto& w : o.worlds) worlds.push_back(absolutePath(w));
  in["worlds"] = joined(worlds);
  in["connectivity"] = o.connectivity.empty() ? "" : absolutePath(o.connectivity);
  in["scenes"] = o.scenes.empty() ? "" : absolutePath(o.scenes);
  in["scene_up"] = o.connectivity.empty() ? "" : o.scene_up;
  in["robot_file"] = o.robot.empty() ? "" : fileSetting(o.robot);
  in["planner"] = o.planner.empty() ? "" : fileSetting(o.planner);
  in["controller"] = o.controller.empty() ? "" : fileSetting(o.controller);
  in["noise_file"] = o.noise.empty() ? "" : fileSetting(o.noise);
  in["render"] = o.render ? "on" : "";
  in["render_config"] = o.render_config.empty() ? "" : fileSetting(o.render_config);
  in["features"] = o.features;
  // Only when given, so that run.json of runs made before these options reads the same.
  if (!o.observations.empty()) in["observations"] = o.observations;
  if (!o.feature_file.empty()) in["feature_file"] = fileSetting(o.feature_file);
  if (!o.candidates.empty()) in["candidates"] = o.candidates;
  return in;
}

// Episodes of several files (a worldgen world's sets and `navbridge sample` both number paths
// from 0) must not share an id: found here, before anything runs, naming both files.
void addEpisodes(std::vector<Episode>& episodes, std::map<std::string, std::string>& origin,
                 const std::string& file, std::vector<Episode> loaded) {
  for (auto& e : loaded) {
    const auto [it, added] = origin.emplace(e.instr_id, file);
    if (!added) {
      throw InputError(
          file, "instr_id " + e.instr_id,
          it->second == file
              ? "appears twice (the file holds it twice, or is given twice): episode ids must be "
                "unique"
              : "is also in " + it->second +
                    ": episode ids must be unique across the episode files of a "
                    "run (renumber one, e.g. with navbridge sample --first-id)");
    }
    episodes.push_back(std::move(e));
  }
}

}  // namespace

EvalOptions evalOptions(const EvalSettings& o, sim::BodySpec& body) {
  EvalOptions eo;
  eo.bridge.mode = parseBridgeMode(o.mode);
  eo.bridge.max_actions = o.max_actions;
  // A MARVAL checkpoint sees its candidates as it was trained to (docs/eval.md, "Candidates").
  if (const auto trained = AgentFactory::viewsNeeded(o.agent)) {
    eo.bridge.candidates = parseCandidateOrigin(trained->candidates, o.agent);
    if (!o.candidates.empty() && o.candidates != trained->candidates) {
      throw InputError("--candidates", "",
                       o.agent + " was trained with candidates from the " + trained->candidates +
                           ", not the " + o.candidates + ": leave --candidates out");
    }
  } else if (!o.candidates.empty()) {
    if (o.candidates != "graph-camera" && o.candidates != "body-camera") {
      throw InputError("--candidates", "",
                       "expected graph-camera or body-camera, got '" + o.candidates + "'");
    }
    eo.bridge.candidates = parseCandidateOrigin(o.candidates, "--candidates");
  }
  eo.agent = o.agent;
  agent::ActionSpace space = AgentFactory::actionSpaceOf(o.agent);
  // An external agent names its space (and the images it wants) in its hello: its first
  // process is started now and kept for the first episode. When it cannot start, it is run as
  // a graph agent and its episodes fail as it did (docs/agent-protocol.md).
  eo.agent_processes = AgentFactory::externalProcesses(o.agent);
  if (eo.agent_processes) {
    try {
      const agent::AgentRequests hello = eo.agent_processes->requests();
      space = hello.space;
      eo.bridge.image_channels =
          (hello.rgb ? unsigned{sim::kRgb} : 0u) | (hello.depth ? unsigned{sim::kDepth} : 0u);
    } catch (const agent::ExternalAgentError&) {
      space = agent::ActionSpace::kGraph;
    }
    if (eo.bridge.image_channels != 0 && observationSource(o) != ObservationSource::kRendered) {
      throw InputError("--observations", "",
                       "the external agent " + o.agent +
                           " asked for \"images\" in its hello, but this run renders none: run "
                           "it with --observations rendered (or --render)");
    }
  }
  eo.action_space = agent::actionSpaceName(space);
  if (o.max_moves < 1 || o.max_moves > 100000) {
    throw InputError("--max-moves", "",
                     "must be 1 to 100000 actions per episode, got " + std::to_string(o.max_moves));
  }
  if (!(o.waypoint_max_m > 0.0 && o.waypoint_max_m <= 100.0)) {
    throw InputError("--waypoint-max", "",
                     "must be a distance in (0, 100] m, got " + std::to_string(o.waypoint_max_m));
  }
  if (o.stuck_window < 1 || o.stuck_window > 10000) {
    throw InputError("--stuck-window", "",
                     "must be 1 to 10000 actions, got " + std::to_string(o.stuck_window));
  }
  eo.bridge.max_moves = o.max_moves;
  eo.bridge.sliding = o.sliding;
  eo.bridge.waypoint_max_m = o.waypoint_max_m;
  eo.bridge.stuck.window_actions = o.stuck_window;
  eo.seed = o.seed;
  eo.max_episodes = o.max_episodes;
  eo.threads = o.threads;
  if (o.threads < 0) throw InputError("--threads", "", "must be 0 (all cores) or more");
  if (o.threads > 256) {
    throw InputError("--threads", "", "must be at most 256, got " + std::to_string(o.threads));
  }
  if (o.max_actions < 1 || o.max_actions > 10000) {
    throw InputError(
        "--max-actions", "",
        "must be 1 to 10000 actions per episode, got " + std::to_string(o.max_actions));
  }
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
  if (space != agent::ActionSpace::kGraph && o.robot.empty())
    throw InputError("--robot", "",
                     std::string("required for agents of the ") + agent::actionSpaceName(space) +
                         " action space (" + o.agent + "), in every mode");
  if (!o.robot.empty()) body = sim::loadBodySpec(o.robot);
  eo.robot_name = body.name;
  // What `navbridge report` needs to draw maps of the run.
  for (const auto& w : o.worlds) eo.worlds.push_back(fs::absolute(w).lexically_normal().string());
  if (!o.robot.empty()) eo.robot_file = fs::absolute(o.robot).lexically_normal().string();
  eo.inputs = runInputs(o);
  return eo;
}

EvalSetup loadEvalSetup(const EvalSettings& o) {
  EvalSetup s;
  s.options = evalOptions(o, s.body);
  checkWorldSource(o);
  // Each file in order: graph episodes, or VLN-CE episodes, which become graph episodes once
  // the graphs are loaded (graphEpisodesFromVlnce).
  struct Loaded {
    std::string file;
    std::vector<Episode> episodes;
    std::optional<VlnceEpisodeFile> vlnce;
  };
  std::vector<Loaded> loaded;
  std::vector<std::string> files = o.episodes;
  for (auto& f : episodeSetFiles(o.worlds, o.episode_sets, "--episode-set"))
    files.push_back(std::move(f));
  std::vector<std::string> scans;
  for (const auto& f : files) {
    Loaded l;
    l.file = f;
    const std::string text = readFileText(f);
    const std::string source = fs::path(f).filename().string();
    l.vlnce = vlnceEpisodesIn(text, source);
    if (!l.vlnce) l.episodes = parseEpisodes(text, source);
    for (const auto& e : l.episodes) scans.push_back(e.scan);
    if (l.vlnce) {
      for (const auto& e : l.vlnce->episodes) scans.push_back(e.scan);
    }
    loaded.push_back(std::move(l));
  }
  if (scans.empty()) throw InputError("--episodes", "", "no episodes given (or none in the sets)");
  // Agents off the graph move the body on the scene in every mode.
  const bool embodied = s.options.bridge.mode != BridgeMode::kTeleport ||
                        s.options.action_space != std::string("graph");
  const bool physics = s.options.bridge.mode == BridgeMode::kPhysics;
  if (!o.worlds.empty()) {
    s.worlds = EvalWorlds::fromWorldDirs(o.worlds, s.body, embodied, physics);
  } else {
    s.worlds = EvalWorlds::fromConnectivity(o.connectivity, o.scenes, o.scene_up, scans, s.body,
                                            embodied, physics);
  }
  std::map<std::string, std::string> origin;  // instruction id -> its episode file
  for (auto& l : loaded) {
    if (l.vlnce)
      l.episodes =
          graphEpisodesFromVlnce(*l.vlnce, s.worlds.graphs(), fs::path(l.file).filename().string());
    addEpisodes(s.episodes, origin, l.file, std::move(l.episodes));
  }
  // A reference hop that is not an edge would be scored as if it were: refused before running.
  validateEpisodes(s.episodes, s.worlds.graphs());
  validateReferenceHops(s.episodes, s.worlds.graphs());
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

ObservationSource observationSource(const EvalSettings& o) {
  ObservationSource source = ObservationSource::kNone;
  const bool needs_views = AgentFactory::viewsNeeded(o.agent).has_value();
  if (!o.observations.empty()) {
    source = parseObservationSource(o.observations, "--observations");
    if (o.render && source != ObservationSource::kRendered) {
      throw InputError(
          "--render", "",
          "is --observations rendered; it contradicts --observations " + o.observations);
    }
  } else if (o.render || needs_views) {
    source = ObservationSource::kRendered;
  }
  if (source == ObservationSource::kNone && needs_views) {
    throw InputError("--observations", "",
                     o.agent +
                         " needs views: --observations rendered (the default for it) or "
                         "lookup --feature-file PATH");
  }
  if (source != ObservationSource::kRendered) {
    const std::string why = source == ObservationSource::kLookup
                                ? "lookup features come from --feature-file"
                                : "needs --render (or --observations rendered)";
    if (!o.render_config.empty()) throw InputError("--render-config", "", why);
    if (!o.features.empty()) throw InputError("--features", "", why);
  }
  if (source == ObservationSource::kLookup && o.feature_file.empty()) {
    throw InputError("--observations", "", "lookup needs --feature-file PATH");
  }
  if (source != ObservationSource::kLookup && !o.feature_file.empty()) {
    throw InputError("--feature-file", "", "needs --observations lookup");
  }
  return source;
}

std::shared_ptr<const FeatureLookup> observationLookup(const EvalSettings& o,
                                                       const std::vector<Episode>& episodes,
                                                       const NavGraphSet& graphs) {
  if (observationSource(o) != ObservationSource::kLookup) return nullptr;
  FeatureFileInfo info;
  auto lookup = loadFeatureLookup(o.feature_file, "--feature-file", &info);
  std::set<std::string> scans;
  for (const auto& e : episodes) scans.insert(e.scan);
  for (const auto& scan : scans) {
    const NavGraph& g = graphs.scan(scan);
    std::vector<std::string> nodes;
    for (int i = 0; i < g.size(); ++i) {
      if (g.included(i)) nodes.push_back(g.viewpointId(i));
    }
    lookup->requireNodes(scan, nodes);
  }
  if (const auto trained = AgentFactory::viewsNeeded(o.agent)) {
    const int size = makeFeatureExtractor(trained->extractor, o.agent)->size();
    if (lookup->featureSize() != size) {
      throw InputError("--feature-file " + o.feature_file, "",
                       fmt::format("has {} floats a view; {} was trained on {} ('{}' features)",
                                   lookup->featureSize(), o.agent, size, trained->extractor));
    }
    if (!info.extractor.empty() && info.extractor != trained->extractor) {
      throw InputError("--feature-file " + o.feature_file, "extractor",
                       "is '" + info.extractor + "'; " + o.agent + " was trained on '" +
                           trained->extractor + "' features");
    }
  }
  return lookup;
}

std::shared_ptr<const ObservationRendering> observationRendering(
    const EvalSettings& o, const std::vector<Episode>& episodes, const sim::BodySpec& body) {
  if (observationSource(o) != ObservationSource::kRendered) return nullptr;
  const auto features = AgentFactory::viewsNeeded(o.agent);
  if (!features) {
    ObservationConfig config;
    if (!o.render_config.empty()) config.render = sim::loadRenderConfig(o.render_config);
    config.features = o.features.empty() ? "builtin" : o.features;
    return makeRendering(o, episodes, config);
  }
  // The agent reads the views it was trained on: another size, field of view or extractor would
  // change its scores without a word, so a request for one is refused.
  ObservationConfig config;
  config.render.width = features->width;
  config.render.height = features->height;
  config.render.vfov_deg = features->vfov_deg;
  config.features = features->extractor;
  if (!o.features.empty() && o.features != features->extractor) {
    throw InputError("--features", "",
                     o.agent + " was trained on '" + features->extractor + "' features, not '" +
                         o.features + "': leave --features out (the checkpoint's are used)");
  }
  if (!o.render_config.empty()) {
    const sim::RenderConfig asked = sim::loadRenderConfig(o.render_config);
    const sim::RenderConfig& trained = config.render;
    const bool same = asked.width == trained.width && asked.height == trained.height &&
                      asked.vfov_deg == trained.vfov_deg && asked.near_m == trained.near_m &&
                      asked.far_m == trained.far_m && asked.panorama == trained.panorama &&
                      asked.cube_face_px == trained.cube_face_px &&
                      asked.equirect_width == trained.equirect_width &&
                      asked.cull_back_faces == trained.cull_back_faces &&
                      asked.textures == trained.textures;
    if (!same) {
      throw InputError(o.render_config, "",
                       fmt::format("{} was trained on {}x{} views ({} deg vertical field of view, "
                                   "the renderer's other defaults), this file asks for other "
                                   "settings ({}x{}, {} deg): leave --render-config out (the "
                                   "checkpoint's views are used)",
                                   o.agent, trained.width, trained.height, trained.vfov_deg,
                                   asked.width, asked.height, asked.vfov_deg));
    }
  }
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
