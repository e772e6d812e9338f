#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bridge/motion/noise.h"
#include "bridge/report/report.h"
#include "bridge/report/robustness_report.h"
#include "bridge/run/robustness.h"
#include "bridge/run/robustness_sweep.h"
#include "tools/navbridge/commands.h"
#include "tools/navbridge/eval_setup.h"
#include "tools/navbridge/mpi_session.h"

namespace navbridge::tools {

Command addRobustness(CLI::App& app) {
  struct Options : EvalSetupOptions {
    std::vector<std::string> sweeps;
    int seeds = 5;
    std::string out;
    bool resume = false;
  };
  auto o = std::make_shared<Options>();
  addEvalSetupOptions(app, *o, /*curves=*/true);
  app.add_option("--sweep", o->sweeps,
                 std::string("MODEL=L0,L1,... noise multipliers of one model (") +
                     bridge::kNoiseModels + "); repeatable, one model varied at a time")
      ->required();
  app.add_option("--seeds", o->seeds, "Run seeds per level (1..N)")->default_val(5);
  app.add_option("--out", o->out,
                 "Output folder: runs/, robustness.csv, robustness.json, plots/, report/")
      ->required();
  app.add_flag("--resume", o->resume, "Continue in --out: finished runs are kept, others resumed");
  app.footer(
      "Runs `navbridge eval` for every mode x robot x sweep level x seed, with the --noise\n"
      "profile's magnitudes (default: configs/noise/locobot.yaml's built-in values) scaled by\n"
      "the level for the swept model and every other model off; level 0 is the noise-free run,\n"
      "identical to `navbridge eval --seed K`. Writes each metric's mean with a 95% bootstrap\n"
      "interval per level, SVG plots and the HTML report OUT/report/index.html (settings,\n"
      "tables with the noise-free row first, plots, links to each level's runs;\n"
      "docs/robustness.md). On a terminal it shows a progress bar with an ETA.");
  return [o] {
    bridge::RobustnessSettings settings;
    settings.eval = static_cast<const bridge::EvalSettings&>(*o);
    settings.modes = o->modes;
    settings.robots = o->robots;
    settings.sweeps = o->sweeps;
    settings.seeds = o->seeds;
    settings.out = o->out;
    settings.resume = o->resume;
    settings.command = commandLine();
    const bridge::RobustnessPlan plan = bridge::planRobustness(settings);
    std::unique_ptr<MpiSession> mpi;
    if (o->mpi) mpi = std::make_unique<MpiSession>();
    const bool lead = !mpi || mpi->rank() == 0;
    const std::vector<bridge::RobustnessRow> rows = bridge::runRobustness(
        plan,
        [&](const bridge::EvalSetup& setup, bridge::EvalOptions options, const std::string& dir) {
          runEvalDistributed(setup, std::move(options), dir, mpi.get());
        },
        lead);
    if (!lead) return 0;
    bridge::writeRobustnessTable(rows, o->out, bridge::robustnessInfo(plan));
    const bridge::RobustnessTable table = bridge::readRobustnessTable(o->out);
    std::size_t plots = 0;
    for (const auto& p : bridge::writeRobustnessPlots(table, o->out + "/plots"))
      if (!p.file.empty()) ++plots;
    bridge::ReportOptions report;
    report.quiet = true;
    const std::string index = bridge::writeReport(o->out, report);
    std::printf("%s", bridge::robustnessTableText(rows).c_str());
    std::printf("table: %s/robustness.csv, %zu plots in %s/plots, report: %s\n", o->out.c_str(),
                plots, o->out.c_str(), index.c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
