#pragma once

// A run from its settings: the options of `navbridge eval` (and robustness, and Python's
// run_eval) as plain values, loaded into what runEvaluation needs. Messages name the options
// as the command line spells them (--robot, --noise, ...).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bridge/episode/observations.h"
#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "bridge/world/world_source.h"
#include "sim/body_spec.h"

namespace navbridge::bridge {

/// The settings of a run (docs/eval.md has what each means).
struct EvalSettings : WorldSource {
  std::vector<std::string> episodes;      ///< episode files (--episodes).
  std::vector<std::string> episode_sets;  ///< episode sets of the worlds (--episode-set).
  std::string agent = "oracle";           ///< an AgentFactory spec (--agent).
  std::string mode = "physics";           ///< teleport, kinematic or physics (--mode).
  std::string robot;                      ///< robot YAML; required unless teleport (--robot).
  std::string planner;                    ///< planner settings YAML, or empty (--planner).
  std::string controller;                 ///< controller settings YAML, or empty (--controller).
  std::string noise;                      ///< noise profile YAML, or empty (--noise).
  std::uint64_t seed = 1;                 ///< run seed (--seed).
  int max_episodes = -1;                  ///< < 0: all (--max-episodes).
  int max_actions = 30;                   ///< per episode (--max-actions).
  int max_moves = 500;                    ///< per episode, agents off the graph (--max-moves).
  bool sliding = true;          ///< discrete moves slide along obstacles (--no-sliding: off).
  double waypoint_max_m = 3.0;  ///< waypoint distance cap (--waypoint-max).
  int stuck_window = 10;        ///< actions of the stuck window (--stuck-window).
  int threads = 0;              ///< 0: all cores (--threads).
  std::string shard;            ///< "i/K", or empty (--shard).
  bool mpi = false;             ///< one rank of an MPI job chooses the shards (--mpi).
  bool quiet = false;           ///< no progress bar (--quiet).
  bool render = false;          ///< rendered views: --render, the same as observations "rendered".
  /// none, rendered or lookup (--observations); empty: the default, rendered for an agent that
  /// needs views (marval:) or with `render`, else none. docs/eval.md, "Observations".
  std::string observations;
  std::string render_config;  ///< renderer settings YAML with rendered observations.
  /// View features with rendered observations: builtin (empty: the default), semantic,
  /// onnx:PATH.
  std::string features;
  std::string feature_file;  ///< the feature file of lookup observations (--feature-file).
  /// Where candidates are measured from: graph-camera or body-camera (--candidates); empty: the
  /// agent's (a marval: checkpoint's trained origin), else graph-camera. docs/eval.md.
  std::string candidates;
  /// Exit 0 even when episodes errored (--allow-errors; eval only): they are still failures in
  /// the summary. Without it `navbridge eval` exits 1 after writing everything.
  bool allow_errors = false;
};

/// The loaded inputs of a run.
struct EvalSetup {
  EvalOptions options;
  sim::BodySpec body;
  std::vector<Episode> episodes;
  EvalWorlds worlds;
};

/// The run's options from the settings, without worlds or episodes: mode, actions, agent,
/// seed, threads, shard, planner, controller, noise and the robot (into `body`, when given),
/// with the checks the command line makes, and `inputs` (what else decides the records, for
/// run.json: episode files and sets, worlds, settings files with a digest of their bytes).
/// InputError naming the option or file.
EvalOptions evalOptions(const EvalSettings& settings, sim::BodySpec& body);

/// Loads everything: evalOptions, the episodes, the worlds (InputError for bad input; an
/// instruction id in two episode files, or twice in one, names both). No rendering: see
/// observationRendering.
EvalSetup loadEvalSetup(const EvalSettings& settings);

/// The scenes of `episodes` (from the worlds, or --scenes), rendered with `config`.
std::shared_ptr<const ObservationRendering> makeRendering(const WorldSource& source,
                                                          const std::vector<Episode>& episodes,
                                                          const ObservationConfig& config);

/// Where the run's observations come from, from `observations`, `render` and the agent, with
/// the checks of every combination: InputError naming the option for a conflict (--render with
/// another --observations; --features or --render-config without rendered observations;
/// --feature-file without lookup, lookup without it; none for an agent that needs views).
ObservationSource observationSource(const EvalSettings& settings);

/// The feature file of lookup observations, loaded and checked against the run: every included
/// node of every scan of `episodes` (on `graphs`) must be in it, and an agent that needs views
/// (marval:) needs its trained feature size (and extractor, where the file names one).
/// InputError naming --feature-file and the node or size; null unless the source is lookup.
std::shared_ptr<const FeatureLookup> observationLookup(const EvalSettings& settings,
                                                       const std::vector<Episode>& episodes,
                                                       const NavGraphSet& graphs);

/// The rendered observations a run needs (null unless observationSource is rendered): with
/// `render`, as render_config and features say; for an agent that needs views (marval:CHECKPOINT),
/// as it was trained, with or without `render` (with a note on stderr when the body's camera height
/// differs from the training one's): `features` or a render_config that differ from its training
/// views are an InputError naming the checkpoint, never silently used; otherwise null.
std::shared_ptr<const ObservationRendering> observationRendering(
    const EvalSettings& settings, const std::vector<Episode>& episodes, const sim::BodySpec& body);

}  // namespace navbridge::bridge
