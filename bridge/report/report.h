#pragma once

// Static HTML reports of runs (`navbridge report RUN_DIR`, docs/reports.md).
//
// writeReport reads what a run folder holds and writes RUN_DIR/report/index.html with its
// pictures beside it (report/images/), every image referenced relatively, no scripts, no
// network:
//
//   eval        (summary.json with "mode", episodes.jsonl): the summary table discrete vs
//               continuous, action outcomes, episode ends and first failures, success
//               disagreements by cause, the worst episodes with their top-down maps
//               (bridge/report/map.h), and a table of every episode;
//   validate    (edges.jsonl, summary.json with "robots"): edge verdict shares per robot,
//               executable shares per episode group, and the coloured graph maps (drawn over
//               the sliced mesh when the worlds are known, else validate's own PNGs);
//   robustness  (robustness.csv and/or plots/*.png): the table and every plot.
//
// The worlds that maps need come from summary.json's "worlds" (eval and validate record them),
// or from ReportOptions::worlds.
//
// Thread safety: none needed; it reads the run folder and writes report/.

#include <string>
#include <vector>

namespace navbridge::bridge {

struct ReportOptions {
  std::vector<std::string> worlds;  ///< world folders, used where summary.json names none.
  std::string robot;                ///< robot file for the map slice, when summary.json has none.
  int worst = 6;                    ///< worst episodes drawn with maps.
  int max_rows = 500;               ///< rows of the all-episodes table.
  bool quiet = false;               ///< no progress bar.
};

/// What kind of run a folder holds: "eval", "validate", "robustness" (or several, joined by
/// '+'); throws InputError naming the folder when it holds none of them.
std::string runKind(const std::string& run_dir);

/// Writes RUN_DIR/report/index.html and its images; returns the path of index.html. Throws
/// InputError naming the file for an unreadable or malformed input.
std::string writeReport(const std::string& run_dir, const ReportOptions& options = {});

/// `text` with &, <, >, " and ' escaped for HTML.
std::string htmlEscape(const std::string& text);

}  // namespace navbridge::bridge
