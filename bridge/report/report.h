#pragma once

// Static HTML reports of runs (`navbridge report RUN_DIR`): RUN_DIR/report/index.html with its
// pictures in report/images/, referenced relatively, no scripts, no network. What an eval,
// validate or robustness run puts in it, and where the worlds for its maps come from:
// docs/reports.md.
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
  /// A second eval run folder (run B) to compare the reported one (run A) with: the table of
  /// bridge/run/comparison.h at the top of the page, and report/comparison.json. Empty: none.
  std::string compare;
};

/// What kind of run a folder holds: "eval", "validate", "robustness" (or several, joined by
/// '+'); throws InputError naming the folder when it holds none of them.
std::string runKind(const std::string& run_dir);

/// Writes RUN_DIR/report/index.html and its images (and, with `options.compare`,
/// report/comparison.json); returns the path of index.html. Throws InputError naming the file
/// for an unreadable or malformed input, and, before writing anything, for runs that cannot be
/// compared (compareRuns).
std::string writeReport(const std::string& run_dir, const ReportOptions& options = {});

/// `text` with &, <, >, " and ' escaped for HTML.
std::string htmlEscape(const std::string& text);

}  // namespace navbridge::bridge
