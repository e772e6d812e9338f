#pragma once

// `navbridge validate` as a library call: loads the robots, episodes, predictions, trajectories
// and worlds of a request, validates the graphs, paths and trajectories for every robot
// (bridge/run/validation.h) and writes the run folder (docs/validate.md).

#include <map>
#include <set>
#include <string>
#include <vector>

#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/validation.h"
#include "bridge/world/world_source.h"
#include "sim/body_spec.h"

namespace navbridge::bridge {

/// The inputs of a validation run, as the command line gives them (messages name the options:
/// --scenes, --trajectories, ...).
struct ValidateRequest : WorldSource {
  std::vector<std::string> robots;    ///< robot YAML files (--robot), at least one.
  std::vector<std::string> episodes;  ///< episode files whose reference paths are checked.
  /// Episode sets of the worlds by name (--episode-set), checked as their files are.
  std::vector<std::string> episode_sets;
  std::string predictions;   ///< an R2R submission, or empty.
  std::string trajectories;  ///< an eval run's episodes.jsonl, or empty.
  std::string planner;       ///< planner settings YAML, or empty (defaults).
  bool directed = false;     ///< every edge in both directions.
  unsigned threads = 0;      ///< 0: all cores; results do not depend on it.
  /// The run folder: edges.jsonl, episodes.jsonl, summary.json (with the worlds and robot files
  /// `navbridge report` needs), trajectories.jsonl, PNGs. Empty: nothing is written.
  std::string out;
  bool quiet = false;  ///< no progress bar on stderr.
};

/// Runs the validation of `request`: one RobotValidation per robot, in --robot order. The scans
/// validated are every loaded graph with world folders (or when there are no episodes,
/// predictions nor trajectories), else the scans the episodes, predictions (their episode's
/// scan, else the first graph holding their first viewpoint) and trajectories use; with
/// --connectivity only those scans' meshes are loaded. Paths are episodes (group: the file's
/// name) then predictions (group "predictions"). Throws InputError naming the option or file
/// for bad input (before any edge is validated). Scenes are shared by every robot; edges run on
/// request.threads threads.
std::vector<RobotValidation> runValidation(const ValidateRequest& request);

/// What runValidation loads from a request before it validates anything: commands that build on
/// the verdicts (`navbridge convert`) load once and use the same worlds and episodes.
struct ValidationInputs {
  ValidationConfig config;            ///< from --planner, --directed, --threads.
  std::vector<sim::BodySpec> bodies;  ///< one per --robot, in order.
  std::vector<Episode> episodes;      ///< --episodes files, then --episode-set files.
  std::vector<std::string> groups;    ///< per episode: its file's name.
  std::vector<std::string> splits;    ///< per episode: splitOfFile of its file.
  std::vector<Prediction> predictions;
  std::vector<std::string> prediction_scans;  ///< per prediction: the scan it runs in.
  std::vector<Trajectory> trajectories;
  EvalWorlds worlds;  ///< graphs and collision worlds (no physics).
  std::map<std::string, std::vector<SceneObjectInfo>> objects;  ///< per scan, from world folders.
  std::set<std::string> scans;                                  ///< the scans to validate.
};

/// Loads and checks the inputs of `request` as runValidation does (same errors).
ValidationInputs loadValidationInputs(const ValidateRequest& request);

/// Validates loaded inputs: one RobotValidation per body (the results of runValidation, which
/// this is, less the writing of request.out). Ticks a progress bar unless request.quiet.
std::vector<RobotValidation> validateInputs(const ValidationInputs& inputs, bool quiet);

}  // namespace navbridge::bridge
