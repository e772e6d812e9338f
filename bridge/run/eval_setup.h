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
  int threads = 0;                        ///< 0: all cores (--threads).
  std::string shard;                      ///< "i/K", or empty (--shard).
  bool mpi = false;                       ///< one rank of an MPI job chooses the shards (--mpi).
  bool quiet = false;                     ///< no progress bar (--quiet).
  bool render = false;                    ///< rendered views in the observations (--render).
  std::string render_config;              ///< renderer settings YAML with render.
  std::string features = "builtin";       ///< view features with render: builtin, onnx:PATH.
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
/// with the checks the command line makes. InputError naming the option or file.
EvalOptions evalOptions(const EvalSettings& settings, sim::BodySpec& body);

/// Loads everything: evalOptions, the episodes, the worlds (InputError for bad input). No
/// rendering: see observationRendering.
EvalSetup loadEvalSetup(const EvalSettings& settings);

/// The scenes of `episodes` (from the worlds, or --scenes), rendered with `config`.
std::shared_ptr<const ObservationRendering> makeRendering(const WorldSource& source,
                                                          const std::vector<Episode>& episodes,
                                                          const ObservationConfig& config);

/// The rendered observations a run needs: with `render`, as render_config and features say;
/// for an agent that needs views (marval:CHECKPOINT), as it was trained (with a note on stderr
/// when the body's camera height differs from the training one's); otherwise null.
std::shared_ptr<const ObservationRendering> observationRendering(
    const EvalSettings& settings, const std::vector<Episode>& episodes, const sim::BodySpec& body);

}  // namespace navbridge::bridge
