#pragma once

// What eval and robustness share on the command line: the options of a run (loaded by
// bridge/run/eval_setup.h), and running a run folder on threads, a shard or MPI ranks.

#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bridge/run/eval_setup.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

/// The eval options as the command line has them; with curves (robustness), every --mode
/// and --robot.
struct EvalSetupOptions : bridge::EvalSettings {
  std::vector<std::string> modes;   ///< with curves: every --mode.
  std::vector<std::string> robots;  ///< with curves: every --robot.
};

/// Registers the options of EvalSetupOptions on `app`. With `curves`, --mode and --robot are
/// repeatable, into `modes` and `robots` (robustness: one curve per mode and robot).
void addEvalSetupOptions(CLI::App& app, EvalSetupOptions& o, bool curves = false);

class MpiSession;

/// Runs `options` into `out_dir`, on this process's threads, or with `mpi` (non-null) as one
/// rank of an MPI job: each rank runs its shard into OUT/shards/rank-R-of-K/ and rank 0 merges
/// them into OUT. Returns the run's summary (on ranks other than 0: the rank's own).
bridge::EvalSummary runEvalDistributed(const bridge::EvalSetup& setup, bridge::EvalOptions options,
                                       const std::string& out_dir, const MpiSession* mpi);

}  // namespace navbridge::tools
