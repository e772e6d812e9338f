#include "bridge/run/validate_run.h"

#include <filesystem>
#include <map>
#include <set>

#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/run_inputs.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"
#include "sim/core/progress.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

// The scan a prediction runs in: its episode's, else the first graph holding its first viewpoint.
std::string predictionScan(const Prediction& p,
                           const std::map<std::string, std::string>& episode_scans,
                           const NavGraphSet& graphs, const std::string& source) {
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

std::vector<RobotValidation> runValidation(const ValidateRequest& request) {
  const ValidateRequest& o = request;
  checkWorldSource(o);
  if (!o.connectivity.empty() && o.scenes.empty())
    throw InputError("--scenes", "", "required with --connectivity");
  if (o.robots.empty()) throw InputError("--robot", "", "give at least one robot");
  ValidationConfig config;
  config.directed = o.directed;
  config.threads = o.threads;
  if (!o.planner.empty()) config.planner = loadPlannerConfig(o.planner);
  std::vector<sim::BodySpec> bodies;
  std::set<std::string> names;
  for (const auto& f : o.robots) {
    bodies.push_back(sim::loadBodySpec(f));
    if (!names.insert(bodies.back().name).second)
      throw InputError(f, "name", "robot name " + bodies.back().name + " given twice");
  }
  std::vector<Episode> episodes;
  std::vector<std::string> groups;  // per episode: its file's name
  std::vector<std::string> splits;  // per episode: its file's split
  std::vector<std::string> files = o.episodes;
  for (auto& f : episodeSetFiles(o.worlds, o.episode_sets, "--episode-set"))
    files.push_back(std::move(f));
  for (const auto& f : files) {
    for (auto& e : loadEpisodes(f)) {
      episodes.push_back(std::move(e));
      groups.push_back(fs::path(f).filename().string());
      splits.push_back(splitOfFile(f));
    }
  }
  std::vector<Prediction> predictions;
  if (!o.predictions.empty()) predictions = loadPredictions(o.predictions);
  std::vector<Trajectory> trajectories;
  if (!o.trajectories.empty()) trajectories = loadTrajectories(o.trajectories);

  // Scenes are loaded once and shared by every robot (collision queries take the body).
  EvalWorlds worlds;
  std::map<std::string, std::vector<SceneObjectInfo>> objects;
  if (!o.worlds.empty()) {
    worlds = EvalWorlds::fromWorldDirs(o.worlds, bodies.front(), true, false);
    for (const auto& dir : o.worlds) {
      WorldLoadOptions wo;
      wo.load_mesh = false;
      World w = loadWorld(dir, wo);
      objects[w.name()] = std::move(w.objects);
    }
  } else {
    std::vector<std::string> scans;
    for (const auto& e : episodes) scans.push_back(e.scan);
    for (const auto& t : trajectories) scans.push_back(t.scan);
    if (scans.empty()) scans = NavGraphSet::load(o.connectivity).scanIds();
    worlds = EvalWorlds::fromConnectivity(o.connectivity, o.scenes, o.scene_up, scans,
                                          bodies.front(), true, false);
  }
  const NavGraphSet& graphs = worlds.graphs();
  validateEpisodes(episodes, graphs);
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    if (!graphs.find(trajectories[i].scan))
      throw InputError(o.trajectories, "",
                       "instr_id " + trajectories[i].instr_id + ": scan " + trajectories[i].scan +
                           " is not loaded");
  }
  std::map<std::string, std::string> episode_scans;
  for (const auto& e : episodes) episode_scans[e.instr_id] = e.scan;
  std::vector<std::string> prediction_scans;
  for (const auto& p : predictions)
    prediction_scans.push_back(predictionScan(p, episode_scans, graphs, o.predictions));

  // The scans to validate: every world, or the scans the episodes and predictions use.
  std::set<std::string> scans;
  if (!o.worlds.empty() || (episodes.empty() && predictions.empty() && trajectories.empty())) {
    scans.insert(graphs.scanIds().begin(), graphs.scanIds().end());
  } else {
    for (const auto& e : episodes) scans.insert(e.scan);
    scans.insert(prediction_scans.begin(), prediction_scans.end());
    for (const auto& t : trajectories) scans.insert(t.scan);
  }
  const std::vector<SceneObjectInfo> no_objects;
  std::size_t edge_count = 0;
  for (const auto& scan : scans) {
    const NavGraph& g = graphs.scan(scan);
    for (int i = 0; i < g.size(); ++i) {
      for (int j : g.neighbours(i)) edge_count += (o.directed || j > i) ? 1 : 0;
    }
  }
  ProgressBar progress(edge_count * bodies.size(), "edges", o.quiet);
  config.progress = &progress;
  std::vector<RobotValidation> results;
  for (const auto& body : bodies) {
    RobotValidation r;
    r.robot = body.name;
    std::map<std::string, std::size_t> by_scan;
    for (const auto& scan : scans) {
      const EmbodiedWorld& w = worlds.world(scan);
      if (w.collision == nullptr)
        throw InputError("--scenes", "", "no scene mesh loaded for scan " + scan);
      by_scan[scan] = r.graphs.size();
      auto it = objects.find(scan);
      r.graphs.push_back(validateGraph(*w.collision, *w.graph, body, config,
                                       it == objects.end() ? no_objects : it->second));
    }
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      const Episode& e = episodes[i];
      PathValidation p = validatePath(r.graphs[by_scan.at(e.scan)], graphs.scan(e.scan), e.path);
      p.instr_id = e.instr_id;
      p.group = groups[i];
      p.split = splits[i];
      r.paths.push_back(std::move(p));
    }
    for (std::size_t i = 0; i < predictions.size(); ++i) {
      const std::string& scan = prediction_scans[i];
      PathValidation p =
          validatePath(r.graphs[by_scan.at(scan)], graphs.scan(scan), predictions[i].viewpoints);
      p.instr_id = predictions[i].instr_id;
      p.group = "predictions";
      p.split = "predictions";
      r.paths.push_back(std::move(p));
    }
    for (const auto& t : trajectories) {
      auto it = objects.find(t.scan);
      r.trajectories.push_back(validateTrajectory(*worlds.world(t.scan).collision, body, t,
                                                  it == objects.end() ? no_objects : it->second));
    }
    results.push_back(std::move(r));
  }
  progress.finish();
  if (!o.out.empty()) {
    writeValidation(results, graphs, o.out);
    // What `navbridge report` needs to draw the verdicts over the meshes.
    std::map<std::string, std::string> robot_files;
    for (std::size_t i = 0; i < bodies.size(); ++i) robot_files[bodies[i].name] = o.robots[i];
    recordRunInputs((fs::path(o.out) / "summary.json").string(), o.worlds, robot_files);
  }
  return results;
}

}  // namespace navbridge::bridge
