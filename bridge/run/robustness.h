#pragma once

// `navbridge robustness`: metrics against noise magnitude. A sweep runs every level of one noise
// model (the others off) for several run seeds, each an ordinary eval run folder; this file
// turns those runs into a table of means with 95 % bootstrap confidence intervals, and plots.
//
// Layout of OUT (docs/robustness.md):
//   runs/<curve>/<model>-<level>/seed-<k>/   eval run folders (episodes.jsonl, summary.json);
//                                            level 0 of every model is one run: none-0
//   robustness.csv, robustness.json         the table
//   plots/<model>_<metric>.png              one curve per (mode, robot)

#include <cstdint>
#include <map>
#include <string>
#include <vector>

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
};

/// The metrics of the table: the continuous family ("success", "spl", "ndtw",
/// "navigation_error", "collisions") and the discrete ("discrete_success", ...).
const std::vector<std::string>& robustnessMetrics();

/// Aggregates the eval runs of one level (one folder per seed). The mean is over episodes of
/// each episode's mean over seeds; the interval resamples episodes (with all their seeds)
/// `resamples` times from a generator seeded with `bootstrap_seed`, so it is deterministic.
RobustnessRow aggregateLevel(const std::vector<std::string>& run_dirs, int resamples = 1000,
                             std::uint64_t bootstrap_seed = 20231);

/// Writes robustness.csv and robustness.json into `out_dir`.
void writeRobustnessTable(const std::vector<RobustnessRow>& rows, const std::string& out_dir);

/// Writes plots/<model>_<metric>.png for the plotted metrics (success, spl, ndtw, collisions):
/// the metric against the level, one curve per `curve`, with the intervals as error bars.
std::vector<std::string> writeRobustnessPlots(const std::vector<RobustnessRow>& rows,
                                              const std::string& out_dir);

}  // namespace navbridge::bridge
