#pragma once

// The comparison of two finished eval runs of the same episodes that differ only in their mode:
// VLN-PE's "flash" controller (teleport) against a physical one (physics, kinematic). Each
// metric's means come from the runs' summary.json; the difference B − A gets a 95 % percentile
// bootstrap interval over paths, paired: one draw of paths, with all their episodes, resamples
// both runs (bridge/run/bootstrap.h). `navbridge report RUN_A --compare RUN_B` shows it and
// writes it as report/comparison.json (docs/reports.md).
//
// Thread safety: none needed; it only reads the two run folders.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace navbridge::bridge {

/// One metric of the comparison. The means are summary.json's (a rate or score over every
/// episode, an errored or unreachable one counting 0; a distance over the episodes where it is
/// finite); `diff` is b − a.
struct ComparisonRow {
  std::string name;    ///< as the table shows it: "SR", "fall rate", ...
  std::string family;  ///< summary.json's object holding it: "continuous" or "episode_rates".
  std::string key;     ///< its key there: "success", "fall_rate", ...
  /// False when either summary.json lacks it (a run from before it was recorded): then the
  /// lacking run's mean, the difference and its interval are NaN, and the report says "not
  /// recorded" for that run.
  bool recorded = true;
  double a = std::numeric_limits<double>::quiet_NaN();
  double b = std::numeric_limits<double>::quiet_NaN();
  double diff = std::numeric_limits<double>::quiet_NaN();
  double lo = std::numeric_limits<double>::quiet_NaN();  ///< the 95 % interval of diff.
  double hi = std::numeric_limits<double>::quiet_NaN();
  int a_episodes = 0;  ///< episodes in the mean of a (fewer for a distance left out of some).
  int b_episodes = 0;
};

/// One run of the comparison, as its summary.json and run.json name it.
struct ComparedRun {
  std::string dir;
  std::string mode;  ///< teleport, kinematic or physics.
  int episodes = 0;
  int errored = 0;  ///< episodes that ended with end: error (failures in every mean).
};

struct RunComparison {
  ComparedRun a;
  ComparedRun b;
  int paths = 0;  ///< distinct paths (scan and reference path) of the episodes.
  int resamples = 0;
  std::uint64_t bootstrap_seed = 0;
  /// Whether both runs have run.json; without it only the settings summary.json holds were
  /// compared.
  bool settings_from_run_json = true;
  /// The settings that differ (only the mode and the controller file may), by name.
  std::vector<std::string> differing;
  std::vector<ComparisonRow> rows;  ///< SR, SPL, NE, TL, nDTW, SDTW, OSR, the rates, collisions.
};

/// The mode as the comparison names it: "teleport (flash)" for teleport, else the mode.
std::string comparedModeName(const std::string& mode);

/// Compares the eval runs in `run_a` and `run_b`. Throws InputError naming the file, the field
/// and both values when they cannot be compared: either is not a finished eval run (no
/// summary.json, or one that does not hold the records of episodes.jsonl), their episodes
/// differ (ids, scans, reference paths), or a setting other than the mode and the controller
/// file does (worlds, episode files, agent, robot, seed, noise, action space, ...). The
/// interval draws `resamples` sets of paths from a generator seeded with `bootstrap_seed`.
RunComparison compareRuns(const std::string& run_a, const std::string& run_b, int resamples = 1000,
                          std::uint64_t bootstrap_seed = 20231);

/// The comparison as report/comparison.json holds it (docs/reports.md); null for a number that
/// was not recorded.
std::string comparisonJson(const RunComparison& comparison);

}  // namespace navbridge::bridge
