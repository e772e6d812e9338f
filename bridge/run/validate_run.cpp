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

ValidationInputs loadValidationInputs(const ValidateRequest& request) {
  const ValidateRequest& o = request;
  checkWorldSource(o);
  if (!o.connectivity.empty() && o.scenes.empty())
    throw InputError("--scenes", "", "required with --connectivity");
  if (o.robots.empty()) throw InputError("--robot", "", "give at least one robot");
  ValidationInputs in;
  in.config.directed = o.directed;
  in.config.threads = o.threads;
  if (!o.planner.empty()) in.config.planner = loadPlannerConfig(o.planner);
  std::set<std::string> names;
  for (const auto& f : o.robots) {
    in.bodies.push_back(sim::loadBodySpec(f));
    if (!names.insert(in.bodies.back().name).second)
      throw InputError(f, "name", "robot name " + in.bodies.back().name + " given twice");
  }
  std::vector<Episode>& episodes = in.episodes;
  std::vector<std::string> files = o.episodes;
  for (auto& f : episodeSetFiles(o.worlds, o.episode_sets, "--episode-set"))
    files.push_back(std::move(f));
  for (const auto& f : files) {
    for (auto& e : loadEpisodes(f)) {
      episodes.push_back(std::move(e));
      in.groups.push_back(fs::path(f).filename().string());
      in.splits.push_back(splitOfFile(f));
    }
  }
  std::vector<Prediction>& predictions = in.predictions;
  if (!o.predictions.empty()) predictions = loadPredictions(o.predictions);
  std::vector<Trajectory>& trajectories = in.trajectories;
  if (!o.trajectories.empty()) trajectories = loadTrajectories(o.trajectories);

  // Scenes are loaded once and shared by every robot (collision queries take the body).
  if (!o.worlds.empty()) {
    in.worlds = EvalWorlds::fromWorldDirs(o.worlds, in.bodies.front(), true, false);
    for (const auto& dir : o.worlds) {
      WorldLoadOptions wo;
      wo.load_mesh = false;
      World w = loadWorld(dir, wo);
      in.objects[w.name()] = std::move(w.objects);
    }
  } else {
    std::vector<std::string> scans;
    for (const auto& e : episodes) scans.push_back(e.scan);
    for (const auto& t : trajectories) scans.push_back(t.scan);
    if (scans.empty()) scans = NavGraphSet::load(o.connectivity).scanIds();
    in.worlds = EvalWorlds::fromConnectivity(o.connectivity, o.scenes, o.scene_up, scans,
                                             in.bodies.front(), true, false);
  }
  const NavGraphSet& graphs = in.worlds.graphs();
  validateEpisodes(episodes, graphs);
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    if (!graphs.find(trajectories[i].scan))
      throw InputError(o.trajectories, "",
                       "instr_id " + trajectories[i].instr_id + ": scan " + trajectories[i].scan +
                           " is not loaded");
  }
  std::map<std::string, std::string> episode_scans;
  for (const auto& e : episodes) episode_scans[e.instr_id] = e.scan;
  for (const auto& p : predictions)
    in.prediction_scans.push_back(predictionScan(p, episode_scans, graphs, o.predictions));

  // The scans to validate: every world, or the scans the episodes and predictions use.
  if (!o.worlds.empty() || (episodes.empty() && predictions.empty() && trajectories.empty())) {
    in.scans.insert(graphs.scanIds().begin(), graphs.scanIds().end());
  } else {
    for (const auto& e : episodes) in.scans.insert(e.scan);
    in.scans.insert(in.prediction_scans.begin(), in.prediction_scans.end());
    for (const auto& t : trajectories) in.scans.insert(t.scan);
  }
  for (const auto& scan : in.scans) {
    if (in.worlds.world(scan).collision == nullptr)
      throw InputError("--scenes", "", "no scene mesh loaded for scan " + scan);
  }
  return in;
}

std::vector<RobotValidation> validateInputs(const ValidationInputs& in, bool quiet) {
  const NavGraphSet& graphs = in.worlds.graphs();
  ValidationConfig config = in.config;
  const std::vector<SceneObjectInfo> no_objects;
  std::size_t edge_count = 0;
  for (const auto& scan : in.scans) {
    const NavGraph& g = graphs.scan(scan);
    for (int i = 0; i < g.size(); ++i) {
      for (int j : g.neighbours(i)) edge_count += (config.directed || j > i) ? 1 : 0;
    }
  }
  ProgressBar progress(edge_count * in.bodies.size(), "edges", quiet);
  config.progress = &progress;
  std::vector<RobotValidation> results;
  for (const auto& body : in.bodies) {
    RobotValidation r;
    r.robot = body.name;
    std::map<std::string, std::size_t> by_scan;
    for (const auto& scan : in.scans) {
      const EmbodiedWorld& w = in.worlds.world(scan);
      by_scan[scan] = r.graphs.size();
      auto it = in.objects.find(scan);
      r.graphs.push_back(validateGraph(*w.collision, *w.graph, body, config,
                                       it == in.objects.end() ? no_objects : it->second));
    }
    for (std::size_t i = 0; i < in.episodes.size(); ++i) {
      const Episode& e = in.episodes[i];
      PathValidation p = validatePath(r.graphs[by_scan.at(e.scan)], graphs.scan(e.scan), e.path);
      p.instr_id = e.instr_id;
      p.group = in.groups[i];
      p.split = in.splits[i];
      r.paths.push_back(std::move(p));
    }
    for (std::size_t i = 0; i < in.predictions.size(); ++i) {
      const std::string& scan = in.prediction_scans[i];
      PathValidation p =
          validatePath(r.graphs[by_scan.at(scan)], graphs.scan(scan), in.predictions[i].viewpoints);
      p.instr_id = in.predictions[i].instr_id;
      p.group = "predictions";
      p.split = "predictions";
      r.paths.push_back(std::move(p));
    }
    for (const auto& t : in.trajectories) {
      auto it = in.objects.find(t.scan);
      r.trajectories.push_back(
          validateTrajectory(*in.worlds.world(t.scan).collision, body, t,
                             it == in.objects.end() ? no_objects : it->second));
    }
    results.push_back(std::move(r));
  }
  progress.finish();
  return results;
}

std::vector<RobotValidation> runValidation(const ValidateRequest& request) {
  const ValidationInputs inputs = loadValidationInputs(request);
  std::vector<RobotValidation> results = validateInputs(inputs, request.quiet);
  if (!request.out.empty()) {
    writeValidation(results, inputs.worlds.graphs(), request.out);
    // What `navbridge report` needs to draw the verdicts over the meshes.
    std::map<std::string, std::string> robot_files;
    for (std::size_t i = 0; i < inputs.bodies.size(); ++i)
      robot_files[inputs.bodies[i].name] = request.robots[i];
    recordRunInputs((fs::path(request.out) / "summary.json").string(), request.worlds, robot_files);
  }
  return results;
}

}  // namespace navbridge::bridge
