#pragma once

// What eval and robustness share: the options that say which episodes run, in which worlds,
// with which body, agent and mode; loading them; and running a run folder on threads, a shard
// or MPI ranks.

#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bridge/episode/observations.h"
#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "sim/body_spec.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

struct EvalSetupOptions : WorldSourceOptions {
  std::vector<std::string> episodes;
  std::vector<std::string> episode_sets;
  std::string agent = "oracle";
  std::string mode = "physics";
  std::string robot;
  std::string planner;
  std::string controller;
  std::string noise;
  std::uint64_t seed = 1;
  int max_episodes = -1;
  int max_actions = 30;
  int threads = 0;
  std::string shard;
  bool mpi = false;
  std::vector<std::string> modes;   ///< with curves: every --mode.
  std::vector<std::string> robots;  ///< with curves: every --robot.
  bool quiet = false;
};

/// Registers the options of EvalSetupOptions on `app`. With `curves`, --mode and --robot are
/// repeatable, into `modes` and `robots` (robustness: one curve per mode and robot).
void addEvalSetupOptions(CLI::App& app, EvalSetupOptions& o, bool curves = false);

/// The loaded inputs of a run.
struct EvalSetup {
  bridge::EvalOptions options;
  sim::BodySpec body;
  std::vector<bridge::Episode> episodes;
  bridge::EvalWorlds worlds;
};

/// Loads everything (throws InputError naming the file or option for bad input).
EvalSetup loadEvalSetup(const EvalSetupOptions& o);

/// The scenes of `episodes`, rendered with `config` (from the worlds or --scenes).
std::shared_ptr<const bridge::ObservationRendering> makeRendering(
    const WorldSourceOptions& src, const std::vector<bridge::Episode>& episodes,
    const bridge::ObservationConfig& config);

/// Turns rendering on for an agent that needs views (marval:CHECKPOINT), with the settings it
/// was trained with; does nothing for other agents.
void renderForAgent(const EvalSetupOptions& o, EvalSetup& setup);

class MpiSession;

/// Runs `options` into `out_dir`, on this process's threads, or with `mpi` (non-null) as one
/// rank of an MPI job: each rank runs its shard into OUT/shards/rank-R-of-K/ and rank 0 merges
/// them into OUT. Returns the run's summary (on ranks other than 0: the rank's own).
bridge::EvalSummary runEvalDistributed(const EvalSetup& setup, bridge::EvalOptions options,
                                       const std::string& out_dir, const MpiSession* mpi);

}  // namespace navbridge::tools
