#pragma once

// `navbridge robustness`: metrics against noise magnitude. A sweep runs every level of one noise
// model (the others off) for several run seeds, each an ordinary eval run folder; this file
// turns those runs into a table of means with 95 % bootstrap confidence intervals, and plots.
//
// Layout of OUT (docs/robustness.md):
//   runs/<curve>/<model>-<level>/seed-<k>/   eval run folders (episodes.jsonl, summary.json);
//                                            level 0 of every model is one run: none-0
//   robustness.csv, robustness.json         the table (the JSON also has the run's settings)
//   plots/<model>_<metric>.svg              one curve per (mode, robot) (bridge/report/)
//   report/index.html                       the report (bridge/report/robustness_report.h)

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "bridge/motion/noise.h"

namespace navbridge::bridge {

/// `--sweep MODEL=L0,L1,...`: multipliers of one noise model.
struct NoiseSweep {
  std::string model;
  std::vector<double> levels;
};

/// Parses "actuation=0,0.5,1,2"; throws InputError naming `source`. Levels must be >= 0 and
/// distinct; 0 is added when absent (every curve starts at the noise-free run).
NoiseSweep parseNoiseSweep(const std::string& text, const std::string& source = "--sweep");

/// The run folder name of a level: "none-0" for level 0, else "<model>-<level>".
std::string levelName(const std::string& model, double level);

/// A metric's mean over a level's episodes, with a 95 % percentile-bootstrap interval.
struct MetricEstimate {
  double mean = 0.0;
  double lo = 0.0;
  double hi = 0.0;
};

/// One row of the table: a curve (mode and robot), a model and a level, over all seeds.
struct RobustnessRow {
  std::string curve;  ///< "<mode>/<robot>"
  std::string model;
  double level = 0.0;
  int seeds = 0;
  int episodes = 0;  ///< distinct episodes.
  std::map<std::string, MetricEstimate> metrics;
  std::vector<std::string> runs;  ///< the seeds' run folders, relative to OUT.
};

/// A physical scale of a noise model's multiplier: at multiplier k the model's `caption`
/// quantity is k * per_level `unit` ("σ x,y", 0.2, "m" for localisation).
struct NoiseScale {
  std::string caption;
  double per_level = 0.0;
  std::string unit;
};

/// The physical magnitudes of `model` at multiplier 1 in `base` (docs/robustness.md):
/// actuation: σ along and σ yaw per forward step; slip: σ of the linear velocity (%); drift:
/// the yaw bias (°/m); localisation: σ per axis and σ yaw; start: the radius and σ yaw. Angles
/// in degrees. Throws InputError for an unknown model.
std::vector<NoiseScale> noiseScales(const NoiseConfig& base, const std::string& model);

/// "σ x,y 0.4 m, σ yaw 10°": the scales at `level` ("no noise" at 0).
std::string noiseLevelText(const std::vector<NoiseScale>& scales, double level);

/// One --sweep as run: its model, levels (0 included) and physical scales.
struct RobustnessSweepInfo {
  std::string model;
  std::vector<double> levels;
  std::vector<NoiseScale> scales;
};

/// What a robustness run was run with: the report's settings table.
struct RobustnessInfo {
  std::string agent;
  std::vector<std::string> worlds;  ///< world folders, or
  std::string connectivity;         ///< a connectivity folder.
  std::vector<std::string> episode_sets;
  std::vector<std::string> episode_files;
  int max_episodes = -1;  ///< < 0: all.
  int max_actions = 0;
  std::vector<std::string> modes;
  std::vector<std::string> robots;  ///< robot files.
  int seeds = 0;
  std::string noise_profile;  ///< the --noise file, or "" for the built-in LoCoBot profile.
  std::vector<RobustnessSweepInfo> sweeps;
  std::string command;  ///< the command line, as given.
};

/// The table and settings of a robustness run, as robustness.json holds them.
struct RobustnessTable {
  RobustnessInfo info;
  bool has_info = false;  ///< false for a robustness.json from before settings were written.
  std::vector<RobustnessRow> rows;
};

/// Reads OUT/robustness.json. Throws InputError naming the file and field when malformed.
RobustnessTable readRobustnessTable(const std::string& out_dir);

/// The metrics of the table: the continuous family ("success", "spl", "ndtw",
/// "navigation_error", "collisions") and the discrete ("discrete_success", ...).
const std::vector<std::string>& robustnessMetrics();

/// Aggregates the eval runs of one level (one folder per seed). The mean is over episodes of
/// each episode's mean over seeds; the interval resamples episodes (with all their seeds)
/// `resamples` times from a generator seeded with `bootstrap_seed`, so it is deterministic.
RobustnessRow aggregateLevel(const std::vector<std::string>& run_dirs, int resamples = 1000,
                             std::uint64_t bootstrap_seed = 20231);

/// Writes robustness.csv (rows in table order, full precision, for machines) and
/// robustness.json (the rows with their run folders, and `info` as "settings") into `out_dir`.
void writeRobustnessTable(const std::vector<RobustnessRow>& rows, const std::string& out_dir,
                          const RobustnessInfo& info = {});

/// Sorts rows into table order: by curve; in each, the noise-free row (model "none") first,
/// then the models in `model_order` (others after, by name), each by level.
void sortRobustnessRows(std::vector<RobustnessRow>& rows,
                        const std::vector<std::string>& model_order);

}  // namespace navbridge::bridge
