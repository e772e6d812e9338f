#pragma once

// The plots and the report section of a robustness run (`navbridge robustness`, then
// `navbridge report OUT`; what they show: docs/robustness.md). Reads robustness.json
// (bridge/run/robustness.h); writes SVG (bridge/report/plot.h).
//
// Thread safety: none needed; it reads a run folder and writes files.

#include <string>
#include <vector>

#include "bridge/report/plot.h"
#include "bridge/run/robustness.h"

namespace navbridge::bridge {

/// The plotted metrics in report order: success, spl, ndtw, collisions, navigation_error.
const std::vector<std::string>& robustnessPlotMetrics();

/// One plot of a sweep: `file` is its name in the folder it was written to; `note` says what
/// was left out and why ("" when nothing was).
struct RobustnessPlot {
  std::string model;
  std::string metric;
  std::string file;  ///< empty when nothing was left to plot (see note).
  std::string note;
};

/// The plot of `metric` against `model`'s levels: one colour per curve (mode and robot), the
/// continuous metric solid and, where there is one, the discrete dashed, each with its 95 %
/// interval as a shaded band; the noise-free run at level 0. The x axis has the multiplier
/// and, in rows below it, the physical magnitudes of the model (table.info's scales).
/// Kinematic curves are left out of the collisions plot: a kinematic body counts no contacts
/// (it stops where it meets the scene), so they are 0 by construction.
LinePlot robustnessLinePlot(const RobustnessTable& table, const std::string& model,
                            const std::string& metric, std::string* note = nullptr);

/// Writes `<prefix><model>_<metric>.svg` into `dir` for every swept model (in --sweep order)
/// and robustnessPlotMetrics(), and returns them in that order.
std::vector<RobustnessPlot> writeRobustnessPlots(const RobustnessTable& table,
                                                 const std::string& dir,
                                                 const std::string& prefix = "");

/// The HTML of the report's robustness section for the run folder `run_dir`: the answer to
/// "what noise breaks it?" (per curve and model, the first level whose success interval lies
/// below the noise-free one), the settings table, the noise levels with their physical
/// magnitudes, one table per curve (3 decimals, mean ± half the 95 % interval, the noise-free
/// row first, each level's seeds linked to their run folders, or to their eval report where
/// one was written), then the plots (writeRobustnessPlots into `images_dir`, referenced as
/// `images_rel`/<file>). `report_to_run`: the relative path from the report's folder to
/// run_dir ("..").
std::string robustnessReportHtml(const std::string& run_dir, const std::string& images_dir,
                                 const std::string& images_rel, const std::string& report_to_run);

}  // namespace navbridge::bridge
