#pragma once

// The runs of `navbridge robustness`: the plan of eval runs of a noise sweep, running it with a
// caller's runner (the CLI passes its threads-or-MPI runner), and the rows of its table
// (aggregated, written and plotted by bridge/run/robustness.h, which has OUT's layout).

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "bridge/motion/noise.h"
#include "bridge/run/eval_setup.h"
#include "bridge/run/robustness.h"

namespace navbridge::bridge {

/// A sweep as the command line gives it (messages name the options).
struct RobustnessSettings {
  EvalSettings eval;                ///< the runs' settings; mode, robot and noise are per run.
  std::vector<std::string> modes;   ///< kinematic or physics (--mode): one curve per mode ...
  std::vector<std::string> robots;  ///< ... and robot YAML (--robot).
  std::vector<std::string> sweeps;  ///< "MODEL=L0,L1,..." (--sweep).
  int seeds = 5;                    ///< run seeds 1..seeds per level (--seeds), >= 1.
  std::string out;                  ///< OUT.
  bool resume = false;  ///< keep runs with a summary.json, resume the others (--resume).
  std::string command;  ///< the command line as given, for the report's settings table.
};

/// One eval run of a curve: the swept model at a level (every other model off), one run seed.
struct RobustnessRun {
  std::string model;  ///< "none" for level 0.
  double level = 0.0;
  int seed = 1;
};

/// The runs of every curve, in order: level 0 (model "none") for seeds 1..seeds, then for each
/// sweep in order, each nonzero level in order, seeds 1..seeds.
std::vector<RobustnessRun> robustnessRuns(const std::vector<NoiseSweep>& sweeps, int seeds);

/// A checked sweep and its runs.
struct RobustnessPlan {
  RobustnessSettings settings;
  std::vector<NoiseSweep> sweeps;   ///< settings.sweeps, parsed.
  NoiseConfig base;                 ///< magnitudes: the --noise profile, else locobotNoise().
  std::vector<RobustnessRun> runs;  ///< of each curve (robustnessRuns).
  /// Runs over all curves (runs x modes x robots).
  std::size_t total() const;
};

/// Checks `settings` and plans the runs. Throws InputError naming the option: --seeds below 1,
/// --shard (robustness splits with --mpi or --threads), a bad --sweep or noise model, a --mode
/// without a body, a bad --noise profile. Loads no world.
RobustnessPlan planRobustness(const RobustnessSettings& settings);

/// The noise of a run: `base`'s magnitudes with every multiplier 0 except run.model's, which is
/// run.level (level 0: all off).
NoiseConfig robustnessNoise(const NoiseConfig& base, const RobustnessRun& run);

/// The folder of a run: OUT/runs/<mode>-<robot name>/<levelName(model, level)>/seed-<seed>.
std::string robustnessRunDir(const std::string& out, const std::string& mode,
                             const std::string& robot_name, const RobustnessRun& run);

/// The settings table of the plan's report: agent, worlds, episodes, modes, robots, seeds, the
/// noise profile and each sweep's levels with their physical scales (noiseScales of `base`).
RobustnessInfo robustnessInfo(const RobustnessPlan& plan);

/// Runs one eval run into `dir` (runEvaluation, or a rank's share of it under MPI).
using RobustnessRunner =
    std::function<void(const EvalSetup& setup, EvalOptions options, const std::string& dir)>;

/// Runs the plan: for each mode, then robot, loads the setup (loadEvalSetup, with its
/// observation rendering) once and calls `run_one` for each run of the curve, in plan order,
/// with the setup's options and the run's seed, noise (robustnessNoise) and resume flag; with
/// resume, a run whose folder has a summary.json is skipped. `lead`: this process reports
/// ("[i/total] curve level seed k" lines on stderr unless quiet, progress bars when stderr is a
/// terminal) and aggregates; false on the other ranks of an MPI job, which get no rows.
/// Returns one row per curve, model and level (aggregateLevel over its seeds), sorted by
/// (curve, model, level). Throws InputError for bad input and what `run_one` throws.
std::vector<RobustnessRow> runRobustness(const RobustnessPlan& plan,
                                         const RobustnessRunner& run_one, bool lead = true);

/// The table the CLI prints: a header line, then one line per row with the success, spl and
/// ndtw means and 95 % intervals; every line ends with a newline.
std::string robustnessTableText(const std::vector<RobustnessRow>& rows);

}  // namespace navbridge::bridge
