#include "bridge/run/evaluation.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <unordered_map>

#include "bridge/run/agent_factory.h"
#include "bridge/run/nav_graph_view.h"
#include "bridge/run/run_folder.h"
#include "bridge/run/run_inputs.h"
#include "bridge/world/world.h"
#include "sim/collision.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/progress.h"
#include "sim/physics.h"
#include "sim/scene.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

}  // namespace

struct EvalWorlds::SceneData {
  std::unique_ptr<sim::CollisionWorld> collision;
  std::unique_ptr<sim::PhysicsScene> physics;
};

EvalWorlds::EvalWorlds() = default;
EvalWorlds::~EvalWorlds() = default;
EvalWorlds::EvalWorlds(EvalWorlds&&) noexcept = default;
EvalWorlds& EvalWorlds::operator=(EvalWorlds&&) noexcept = default;

void EvalWorlds::addScene(const std::string& scan, sim::Scene scene, const sim::BodySpec& body,
                          bool need_physics) {
  auto data = std::make_unique<SceneData>();
  data->collision = std::make_unique<sim::CollisionWorld>(scene);
  if (need_physics) data->physics = std::make_unique<sim::PhysicsScene>(scene);
  auto w = std::make_unique<EmbodiedWorld>();
  w->name = scan;
  w->graph = &graphs_.scan(scan);
  w->collision = data->collision.get();
  w->physics = data->physics.get();
  w->body = body;
  scenes_[scan] = std::move(data);
  worlds_[scan] = std::move(w);
}

EvalWorlds EvalWorlds::fromWorldDirs(const std::vector<std::string>& dirs,
                                     const sim::BodySpec& body, bool need_scene,
                                     bool need_physics) {
  EvalWorlds out;
  for (const auto& dir : dirs) {
    WorldLoadOptions wo;
    wo.load_mesh = need_scene;
    World w = loadWorld(dir, wo);
    addWorldGraph(out.graphs_, w);
    if (need_scene) {
      out.addScene(w.name(), std::move(*w.scene), body, need_physics);
    } else {
      auto ew = std::make_unique<EmbodiedWorld>();
      ew->name = w.name();
      ew->graph = &out.graphs_.scan(w.name());
      ew->body = body;
      out.worlds_[w.name()] = std::move(ew);
    }
  }
  return out;
}

EvalWorlds EvalWorlds::fromConnectivity(const std::string& connectivity_dir,
                                        const std::string& scenes_dir, const std::string& up_axis,
                                        const std::vector<std::string>& scans,
                                        const sim::BodySpec& body, bool need_scene,
                                        bool need_physics, bool only_these_graphs) {
  EvalWorlds out;
  out.graphs_ =
      NavGraphSet::load(connectivity_dir, only_these_graphs ? scans : std::vector<std::string>{});
  sim::SceneLoadOptions so;
  so.up_axis = sim::parseUpAxis(up_axis, "--scene-up", "");
  for (const auto& scan : out.graphs_.scanIds()) {
    const bool wanted = std::find(scans.begin(), scans.end(), scan) != scans.end();
    if (need_scene && wanted) {
      if (scenes_dir.empty()) throw InputError("--scenes", "", "this mode needs scene meshes");
      std::string mesh;
      for (const char* ext : {".glb", ".gltf", ".obj", ".ply"}) {
        const fs::path p = fs::path(scenes_dir) / scan / (scan + ext);
        if (fs::exists(p)) {
          mesh = p.string();
          break;
        }
      }
      if (mesh.empty()) {
        throw InputError(scenes_dir, "", "no mesh " + scan + "/" + scan + ".glb (or .obj, .ply)");
      }
      out.addScene(scan, sim::loadScene(mesh, so), body, need_physics);
    } else {
      auto ew = std::make_unique<EmbodiedWorld>();
      ew->name = scan;
      ew->graph = &out.graphs_.scan(scan);
      ew->body = body;
      out.worlds_[scan] = std::move(ew);
    }
  }
  return out;
}

void EvalWorlds::addGraphs(const std::string& connectivity_dir,
                           const std::vector<std::string>& scans, const sim::BodySpec& body) {
  const NavGraphSet more = NavGraphSet::load(connectivity_dir, scans);
  for (const auto& scan : more.scanIds()) {
    if (graphs_.find(scan) != nullptr) {
      throw InputError((fs::path(connectivity_dir) / (scan + "_connectivity.json")).string(), "",
                       "a graph named " + scan + " is already loaded (a world folder)");
    }
    const NavGraph& g = more.scan(scan);
    graphs_.add(std::make_unique<NavGraph>(g.scanId(), g.records(), g.source()));
    auto ew = std::make_unique<EmbodiedWorld>();
    ew->name = scan;
    ew->graph = &graphs_.scan(scan);
    ew->body = body;
    worlds_[scan] = std::move(ew);
  }
}

const EmbodiedWorld& EvalWorlds::world(const std::string& scan) const {
  auto it = worlds_.find(scan);
  if (it == worlds_.end()) throw InputError("worlds", "", "unknown scan " + scan);
  return *it->second;
}

namespace {

int resolveThreads(int threads) {
  if (threads > 0) return threads;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

// The record of episode `e` after `message` escaped it: from `runner` (null when none could be
// made), else, when the runner fails again, from the start node alone.
EpisodeRecord failedEpisodeRecord(const EvalWorlds& worlds, EpisodeRunner* runner, const Episode& e,
                                  std::uint64_t seed, const std::string& agent_name,
                                  const std::string& message, const EvalOptions& options) {
  if (runner) {
    try {
      return runner->abort(e, seed, agent_name, message);
    } catch (const std::exception&) {
      // The bridge cannot place the body either: measured from the start node below.
    }
  }
  return errorRecordAtStart(*worlds.world(e.scan).graph, e, options.bridge.mode, agent_name,
                            message);
}

}  // namespace

EvalSummary runEvaluation(const EvalWorlds& worlds, const std::vector<Episode>& episodes,
                          const EvalOptions& options, const std::string& out_dir) {
  validateEpisodes(episodes, worlds.graphs());
  // The spec's agents, unless the caller makes them (make_agent).
  std::optional<AgentFactory> factory;
  if (!options.make_agent) factory.emplace(options.agent, episodes, options.agent_processes);
  const AgentMaker make_agent =
      options.make_agent ? options.make_agent
                         : AgentMaker([&factory](const Episode& e, const agent::GraphView& g) {
                             return factory->make(e, g);
                           });
  // One process owns the folder for the run's life; its files are never written through links.
  const RunFolderLock folder_lock(out_dir);
  refuseSymlinkedRunFiles(out_dir);
  const std::string jsonl = (fs::path(out_dir) / "episodes.jsonl").string();
  const RunSettings settings = runSettings(options);
  std::set<std::string> done;
  if (options.resume) {
    // Records first: a file that is no run's is named as such, whatever its settings.
    done = recoverRun(jsonl);
    checkResumeSettings(out_dir, settings);
  } else if (fs::exists(jsonl)) {
    throw InputError(jsonl, "",
                     "exists already: use --resume to continue that run, or another --out");
  }
  writeRunSettings(out_dir, settings);
  std::ofstream out(jsonl, std::ios::binary | std::ios::app);
  if (!out) throw InputError(jsonl, "", "cannot open for writing");

  // This process's episodes: its shard, up to max_episodes of them, minus those already done.
  std::vector<const Episode*> pending;
  std::size_t total = 0;
  for (const auto& e : episodes) {
    if (!inShard(e.instr_id, options.shard)) continue;
    if (options.max_episodes >= 0 && static_cast<int>(total) >= options.max_episodes) break;
    ++total;
    if (!done.count(e.instr_id)) pending.push_back(&e);
  }
  // One read-only graph view per scan, shared by the workers (NavGraph is thread-safe).
  std::map<std::string, std::unique_ptr<NavGraphView>> views;
  for (const Episode* e : pending) {
    auto& view = views[e->scan];
    if (!view) view = std::make_unique<NavGraphView>(*worlds.world(e->scan).graph);
  }

  std::atomic<std::size_t> next{0};
  std::atomic<bool> interrupted{false};  // an agent threw RunInterrupted
  auto stopping = [&] { return interrupted || (options.stop && options.stop->load()); };
  std::mutex out_mutex;
  std::size_t finished = total - pending.size();
  ProgressBar progress(total, "episodes", !options.progress);
  progress.update(finished);
  // A worker owns its runners (one dynamics world per scan) and takes episodes in turn. Every
  // record depends only on the episode and the run seed, never on the worker that ran it.
  auto work = [&] {
    std::map<std::string, std::unique_ptr<EpisodeRunner>> runners;
    for (std::size_t i = next++; i < pending.size() && !stopping(); i = next++) {
      const Episode& e = *pending[i];
      EpisodeRecord rec;
      std::string agent_name = options.agent;
      const std::uint64_t seed = episodeSeed(options.seed, e.instr_id);
      EpisodeRunner* runner = nullptr;
      try {
        const EmbodiedWorld& w = worlds.world(e.scan);
        auto& owned = runners[e.scan];
        if (!owned) owned = std::make_unique<EpisodeRunner>(w, options.bridge);
        runner = owned.get();
        std::unique_ptr<agent::Agent> a = make_agent(e, *views.at(e.scan));
        agent_name = a->name();
        rec = runner->run(e, *a, seed);
      } catch (const RunInterrupted&) {
        // Not this episode's failure: it is left unrecorded for a resume to run.
        interrupted = true;
        break;
      } catch (const std::exception& ex) {
        // A failure inside an episode is recorded, never dropped, and never ends the run. It
        // scores as a failure, measured from the body's last true pose (docs/metrics.md).
        rec = failedEpisodeRecord(worlds, runner, e, seed, agent_name, ex.what(), options);
      }
      // Summaries group by it (by_split); an episode made in memory has no file and no split.
      if (!e.source.empty()) rec.split = splitOfFile(e.source);
      const std::string line = recordToJson(rec) + "\n";
      std::lock_guard<std::mutex> lock(out_mutex);
      out << line;
      out.flush();
      ++finished;
      progress.update(finished);
    }
  };
  const int threads = std::min<int>(resolveThreads(options.threads),
                                    std::max<int>(1, static_cast<int>(pending.size())));
  if (threads <= 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(work);
    for (auto& t : pool) t.join();
  }
  progress.finish();
  out.close();
  if (finished < total && stopping()) {
    throw RunInterrupted(fmt::format(
        "the run was stopped: {} of {} episodes recorded in {}; resume it to run the rest",
        finished, total, jsonl));
  }
  std::map<std::string, std::string> lines;
  readRecordLines(jsonl, lines);
  writeSortedRecords(jsonl, lines);
  EvalSummary summary = summarizeLines(lines, jsonl);
  writeSummary(out_dir, summary, options);
  return summary;
}

EvalSummary mergeRuns(const std::vector<std::string>& run_dirs, const std::string& out_dir) {
  if (run_dirs.empty()) throw InputError("merge", "", "no run folders given");
  std::map<std::string, std::string> lines;
  Json first;
  std::string first_path;
  RunSettings first_run;
  std::string first_run_path;
  for (const auto& dir : run_dirs) {
    const std::string summary_path = (fs::path(dir) / "summary.json").string();
    const std::string jsonl = (fs::path(dir) / "episodes.jsonl").string();
    if (!fs::exists(jsonl)) throw InputError(jsonl, "", "missing: not a finished run folder");
    if (!fs::exists(summary_path)) {
      throw InputError(summary_path, "", "missing: the run has not finished (resume it first)");
    }
    const Json s = parseJson(readFileText(summary_path), summary_path);
    if (first_path.empty()) {
      first = s;
      first_path = summary_path;
    } else {
      for (const char* key : {"mode", "agent", "robot", "seed", "noise"}) {
        if (s.value(key, Json()) != first.value(key, Json())) {
          throw InputError(summary_path, key,
                           "differs from " + first_path +
                               ": runs of different settings cannot "
                               "be merged");
        }
      }
    }
    RunSettings run;
    if (readRunSettings(dir, run)) {
      const std::string run_path = (fs::path(dir) / "run.json").string();
      if (first_run_path.empty()) {
        first_run = run;
        first_run_path = run_path;
      } else {
        checkSameRunSettings(run_path, run, first_run_path, first_run);
      }
    }
    readRecordLines(jsonl, lines);
  }
  const RunFolderLock folder_lock(out_dir);
  refuseSymlinkedRunFiles(out_dir);
  const std::string jsonl = (fs::path(out_dir) / "episodes.jsonl").string();
  writeSortedRecords(jsonl, lines);
  EvalSummary summary = summarizeLines(lines, jsonl);
  EvalOptions options;
  options.bridge.mode = parseBridgeMode(first.value("mode", "physics"), first_path);
  options.agent = first.value("agent", "");
  options.robot_name = first.value("robot", "");
  options.seed = first.value("seed", std::uint64_t{1});
  if (first.contains("worlds")) options.worlds = first["worlds"].get<std::vector<std::string>>();
  options.robot_file = first.value("robot_file", "");
  if (first.contains("noise")) {
    const Json& n = first["noise"];
    NoiseConfig& c = options.bridge.noise;
    c.name = n.value("profile", "");
    c.actuation = n.value("actuation", 0.0);
    c.slip = n.value("slip", 0.0);
    c.drift = n.value("drift", 0.0);
    c.localisation = n.value("localisation", 0.0);
    c.start = n.value("start", 0.0);
  }
  // The rules the rates were counted with are the runs' own, not the defaults.
  if (first.contains("episode_rates") && first["episode_rates"].is_object()) {
    const Json& r = first["episode_rates"];
    if (r.contains("fall_rule"))
      options.bridge.controller.fall_drop_m = r["fall_rule"].value("drop_m", 0.5);
    if (r.contains("stuck_rule")) {
      StuckConfig& st = options.bridge.stuck;
      const Json& rule = r["stuck_rule"];
      st.window_actions = rule.value("window_actions", st.window_actions);
      st.distance_m = rule.value("distance_m", st.distance_m);
      st.angle_rad = rule.value("angle_deg", st.angle_rad * 180.0 / 3.141592653589793) *
                     3.141592653589793 / 180.0;
    }
  }
  writeSummary(out_dir, summary, options);
  return summary;
}

}  // namespace navbridge::bridge
