#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/validation.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {
namespace {

namespace fs = std::filesystem;

// The scan a prediction runs in: its episode's, else the first graph holding its first viewpoint.
std::string predictionScan(const bridge::Prediction& p,
                           const std::map<std::string, std::string>& episode_scans,
                           const bridge::NavGraphSet& graphs, const std::string& source) {
  auto it = episode_scans.find(p.instr_id);
  if (it != episode_scans.end()) return it->second;
  for (const auto& scan : graphs.scanIds()) {
    if (graphs.scan(scan).find(p.viewpoints.front())) return scan;
  }
  throw InputError(
      source, p.field,
      "instr_id " + p.instr_id + ": viewpoint " + p.viewpoints.front() + " is in no loaded graph");
}

}  // namespace

Command addValidate(CLI::App& app) {
  struct Options : WorldSourceOptions {
    std::vector<std::string> robots;
    std::vector<std::string> episodes;
    std::string predictions;
    std::string trajectories;
    std::string planner;
    std::string out;
    bool directed = false;
    unsigned threads = 0;
    bool quiet = false;
  };
  auto o = std::make_shared<Options>();
  addWorldSourceOptions(app, *o);
  app.add_option("--robot", o->robots, "Robot body (configs/robots/*.yaml; repeatable)")
      ->required();
  app.add_option("--episodes", o->episodes,
                 "Episode files (R2R / RxR) whose reference paths are checked (repeatable)");
  app.add_option("--predictions", o->predictions,
                 "An R2R submission whose predicted trajectories are checked");
  app.add_option("--trajectories", o->trajectories,
                 "Continuous trajectories to sweep: an eval run's episodes.jsonl");
  app.add_option("--planner", o->planner, "Planner settings YAML (configs/planner/*.yaml)");
  app.add_flag("--directed", o->directed, "Validate every edge in both directions");
  app.add_option("--threads", o->threads,
                 "Worker threads (0: all cores; results do not depend on it)")
      ->default_val(0);
  app.add_option("--out", o->out, "Output folder: edges.jsonl, episodes.jsonl, summary.json")
      ->required();
  app.add_flag("--quiet", o->quiet, "No progress bar");
  app.footer(
      "Edge verdicts: free, detour, blocked, headroom, step, slope, no-floor (docs/validate.md).\n"
      "An episode or predicted trajectory is executable when all its edges are free or detour.");
  return [o] {
    bridge::checkWorldSource(*o);
    if (!o->connectivity.empty() && o->scenes.empty())
      throw InputError("--scenes", "", "required with --connectivity");
    bridge::ValidationConfig config;
    config.directed = o->directed;
    config.threads = o->threads;
    if (!o->planner.empty()) config.planner = bridge::loadPlannerConfig(o->planner);
    std::vector<sim::BodySpec> bodies;
    std::set<std::string> names;
    for (const auto& f : o->robots) {
      bodies.push_back(sim::loadBodySpec(f));
      if (!names.insert(bodies.back().name).second)
        throw InputError(f, "name", "robot name " + bodies.back().name + " given twice");
    }
    std::vector<bridge::Episode> episodes;
    std::vector<std::string> groups;  // per episode: its file's name
    for (const auto& f : o->episodes) {
      for (auto& e : bridge::loadEpisodes(f)) {
        episodes.push_back(std::move(e));
        groups.push_back(fs::path(f).filename().string());
      }
    }
    std::vector<bridge::Prediction> predictions;
    if (!o->predictions.empty()) predictions = bridge::loadPredictions(o->predictions);
    std::vector<bridge::Trajectory> trajectories;
    if (!o->trajectories.empty()) trajectories = bridge::loadTrajectories(o->trajectories);

    // Scenes are loaded once and shared by every robot (collision queries take the body).
    bridge::EvalWorlds worlds;
    std::map<std::string, std::vector<bridge::SceneObjectInfo>> objects;
    if (!o->worlds.empty()) {
      worlds = bridge::EvalWorlds::fromWorldDirs(o->worlds, bodies.front(), true, false);
      for (const auto& dir : o->worlds) {
        bridge::WorldLoadOptions wo;
        wo.load_mesh = false;
        bridge::World w = bridge::loadWorld(dir, wo);
        objects[w.name()] = std::move(w.objects);
      }
    } else {
      std::vector<std::string> scans;
      for (const auto& e : episodes) scans.push_back(e.scan);
      for (const auto& t : trajectories) scans.push_back(t.scan);
      if (scans.empty()) scans = bridge::NavGraphSet::load(o->connectivity).scanIds();
      worlds = bridge::EvalWorlds::fromConnectivity(o->connectivity, o->scenes, o->scene_up, scans,
                                                    bodies.front(), true, false);
    }
    const bridge::NavGraphSet& graphs = worlds.graphs();
    bridge::validateEpisodes(episodes, graphs);
    for (std::size_t i = 0; i < trajectories.size(); ++i) {
      if (!graphs.find(trajectories[i].scan))
        throw InputError(o->trajectories, "",
                         "instr_id " + trajectories[i].instr_id + ": scan " + trajectories[i].scan +
                             " is not loaded");
    }
    std::map<std::string, std::string> episode_scans;
    for (const auto& e : episodes) episode_scans[e.instr_id] = e.scan;
    std::vector<std::string> prediction_scans;
    for (const auto& p : predictions)
      prediction_scans.push_back(predictionScan(p, episode_scans, graphs, o->predictions));

    // The scans to validate: every world, or the scans the episodes and predictions use.
    std::set<std::string> scans;
    if (!o->worlds.empty() || (episodes.empty() && predictions.empty() && trajectories.empty())) {
      scans.insert(graphs.scanIds().begin(), graphs.scanIds().end());
    } else {
      for (const auto& e : episodes) scans.insert(e.scan);
      scans.insert(prediction_scans.begin(), prediction_scans.end());
      for (const auto& t : trajectories) scans.insert(t.scan);
    }
    const std::vector<bridge::SceneObjectInfo> no_objects;
    std::size_t edge_count = 0;
    for (const auto& scan : scans) {
      const bridge::NavGraph& g = graphs.scan(scan);
      for (int i = 0; i < g.size(); ++i) {
        for (int j : g.neighbours(i)) edge_count += (o->directed || j > i) ? 1 : 0;
      }
    }
    bridge::ProgressBar progress(edge_count * bodies.size(), "edges", o->quiet);
    config.progress = &progress;
    std::vector<bridge::RobotValidation> results;
    for (const auto& body : bodies) {
      bridge::RobotValidation r;
      r.robot = body.name;
      std::map<std::string, std::size_t> by_scan;
      for (const auto& scan : scans) {
        const bridge::EmbodiedWorld& w = worlds.world(scan);
        if (w.collision == nullptr)
          throw InputError("--scenes", "", "no scene mesh loaded for scan " + scan);
        by_scan[scan] = r.graphs.size();
        auto it = objects.find(scan);
        r.graphs.push_back(bridge::validateGraph(*w.collision, *w.graph, body, config,
                                                 it == objects.end() ? no_objects : it->second));
      }
      for (std::size_t i = 0; i < episodes.size(); ++i) {
        const bridge::Episode& e = episodes[i];
        bridge::PathValidation p =
            bridge::validatePath(r.graphs[by_scan.at(e.scan)], graphs.scan(e.scan), e.path);
        p.instr_id = e.instr_id;
        p.group = groups[i];
        r.paths.push_back(std::move(p));
      }
      for (std::size_t i = 0; i < predictions.size(); ++i) {
        const std::string& scan = prediction_scans[i];
        bridge::PathValidation p = bridge::validatePath(
            r.graphs[by_scan.at(scan)], graphs.scan(scan), predictions[i].viewpoints);
        p.instr_id = predictions[i].instr_id;
        p.group = "predictions";
        r.paths.push_back(std::move(p));
      }
      for (const auto& t : trajectories) {
        auto it = objects.find(t.scan);
        r.trajectories.push_back(
            bridge::validateTrajectory(*worlds.world(t.scan).collision, body, t,
                                       it == objects.end() ? no_objects : it->second));
      }
      results.push_back(std::move(r));
    }
    progress.finish();
    bridge::writeValidation(results, graphs, o->out);
    // What `navbridge report` needs to draw the verdicts over the meshes.
    std::map<std::string, std::string> robot_files;
    for (std::size_t i = 0; i < bodies.size(); ++i) robot_files[bodies[i].name] = o->robots[i];
    recordRunInputs((fs::path(o->out) / "summary.json").string(), o->worlds, robot_files);
    std::printf("%s", bridge::validationTable(results).c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
