#include "bridge/evaluation.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <unordered_map>

#include "bridge/agent_factory.h"
#include "bridge/nav_graph_view.h"
#include "bridge/world.h"
#include "sim/collision.h"
#include "sim/error.h"
#include "sim/json_input.h"
#include "sim/physics.h"
#include "sim/scene.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

void progressBar(std::size_t done, std::size_t total, double elapsed_s) {
  const double rate = elapsed_s > 0.0 ? static_cast<double>(done) / elapsed_s : 0.0;
  const double eta = rate > 0.0 ? static_cast<double>(total - done) / rate : 0.0;
  const int width = 30;
  const int fill = total ? static_cast<int>(width * done / total) : width;
  std::fprintf(stderr, "\r[%s%s] %zu/%zu episodes  %.1f ep/s  ETA %.0f s ",
               std::string(static_cast<std::size_t>(fill), '=').c_str(),
               std::string(static_cast<std::size_t>(width - fill), ' ').c_str(), done, total, rate,
               eta);
  std::fflush(stderr);
}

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
                                        bool need_physics) {
  EvalWorlds out;
  out.graphs_ = NavGraphSet::load(connectivity_dir);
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

const EmbodiedWorld& EvalWorlds::world(const std::string& scan) const {
  auto it = worlds_.find(scan);
  if (it == worlds_.end()) throw InputError("worlds", "", "unknown scan " + scan);
  return *it->second;
}

namespace {

// Keeps the complete, parseable lines of an existing episodes.jsonl (a kill can leave a cut
// line at the end) and returns the instruction ids they hold.
std::set<std::string> recoverRun(const std::string& path) {
  std::set<std::string> done;
  if (!fs::exists(path)) return done;
  const std::string text = readFileText(path);
  std::string kept;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) break;  // no newline: cut short
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    try {
      const Json j = Json::parse(line);
      done.insert(j.at("instr_id").get<std::string>());
      kept += line + "\n";
    } catch (const std::exception&) {
      break;
    }
  }
  if (kept.size() != text.size()) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << kept;
  }
  return done;
}

}  // namespace

EvalSummary runEvaluation(const EvalWorlds& worlds, const std::vector<Episode>& episodes,
                          const EvalOptions& options, const std::string& out_dir) {
  validateEpisodes(episodes, worlds.graphs());
  const AgentFactory agents(options.agent, episodes);
  fs::create_directories(out_dir);
  const std::string jsonl = (fs::path(out_dir) / "episodes.jsonl").string();
  std::set<std::string> done;
  if (options.resume) {
    done = recoverRun(jsonl);
  } else if (fs::exists(jsonl)) {
    throw InputError(jsonl, "",
                     "exists already: use --resume to continue that run, or another --out");
  }
  std::ofstream out(jsonl, std::ios::binary | std::ios::app);
  if (!out) throw InputError(jsonl, "", "cannot open for writing");

  std::vector<const Episode*> pending;
  for (const auto& e : episodes) {
    if (options.max_episodes >= 0 && static_cast<int>(pending.size()) >= options.max_episodes)
      break;
    pending.push_back(&e);
  }
  std::map<std::string, std::unique_ptr<EpisodeRunner>> runners;
  std::map<std::string, std::unique_ptr<NavGraphView>> views;
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t finished = 0;
  for (const Episode* e : pending) {
    if (done.count(e->instr_id)) {
      ++finished;
      continue;
    }
    const EmbodiedWorld& w = worlds.world(e->scan);
    auto& runner = runners[e->scan];
    if (!runner) runner = std::make_unique<EpisodeRunner>(w, options.bridge);
    auto& view = views[e->scan];
    if (!view) view = std::make_unique<NavGraphView>(*w.graph);
    std::unique_ptr<agent::Agent> a = agents.make(*e, *view);
    EpisodeRecord rec;
    const std::uint64_t seed = episodeSeed(options.seed, e->instr_id);
    try {
      rec = runner->run(*e, *a, seed);
    } catch (const std::exception& ex) {
      // A failure inside an episode is recorded, never dropped, and never ends the run.
      rec = EpisodeRecord{};
      rec.instr_id = e->instr_id;
      rec.scan = e->scan;
      rec.mode = bridgeModeName(options.bridge.mode);
      rec.agent = a->name();
      rec.end = "error";
      rec.error = ex.what();
      rec.first_failure = "error";
    }
    out << episodeRecordJson(rec) << '\n';
    out.flush();
    ++finished;
    if (options.progress) {
      progressBar(finished, pending.size(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  if (options.progress) std::fprintf(stderr, "\n");
  out.close();
  EvalSummary summary = summarizeRun(jsonl);
  std::ofstream(fs::path(out_dir) / "summary.json") << evalSummaryJson(summary, options);
  return summary;
}

EvalSummary summarizeRun(const std::string& episodes_jsonl) {
  EvalSummary s;
  const std::string text = readFileText(episodes_jsonl);
  std::map<std::string, double> dsum;
  std::map<std::string, double> csum;
  std::map<std::string, int> dcount;
  std::map<std::string, int> ccount;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    if (line.empty()) continue;
    const Json j = Json::parse(line);
    ++s.episodes;
    for (const auto& [k, v] : j.at("discrete").items()) {
      if (v.is_number()) {
        dsum[k] += v.get<double>();
        ++dcount[k];
      }
    }
    for (const auto& [k, v] : j.at("continuous").items()) {
      if (v.is_number() && !v.is_boolean()) {
        csum[k] += v.get<double>();
        ++ccount[k];
      }
    }
    for (const auto& a : j.at("actions")) {
      ++s.outcomes[a.at("outcome").get<std::string>()];
      if (a.at("off_graph").get<bool>()) ++s.outcomes["off-graph"];
    }
    if (j.at("end") == "error") ++s.outcomes["episode-error"];
    const bool ds = j["discrete"]["success"].get<double>() > 0.5;
    const bool cs = j["continuous"]["success"].get<double>() > 0.5;
    if (ds != cs) {
      ++s.success_disagreements;
      std::string cause = j.at("first_failure").get<std::string>();
      if (cause.empty()) cause = "final-position";
      ++s.disagreement_causes[cause];
    }
  }
  for (const auto& [k, v] : dsum) s.discrete[k] = v / dcount[k];
  for (const auto& [k, v] : csum) s.continuous[k] = v / ccount[k];
  return s;
}

std::string evalSummaryJson(const EvalSummary& s, const EvalOptions& options) {
  Json o = Json::object();
  o["episodes"] = s.episodes;
  o["mode"] = bridgeModeName(options.bridge.mode);
  o["agent"] = options.agent;
  o["robot"] = options.robot_name;
  o["seed"] = options.seed;
  o["discrete"] = s.discrete;
  o["continuous"] = s.continuous;
  o["outcomes"] = s.outcomes;
  o["success_disagreements"] = {{"count", s.success_disagreements},
                                {"by_cause", s.disagreement_causes}};
  return o.dump(2) + "\n";
}

}  // namespace navbridge::bridge
