// navbridge report: a static HTML report of a run folder.

#include <cstdio>
#include <memory>

#include "bridge/report/report.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

Command addReport(CLI::App& app) {
  struct Options {
    std::string run;
    bridge::ReportOptions report;
  };
  auto o = std::make_shared<Options>();
  app.add_option("RUN_DIR", o->run,
                 "An eval, validate or robustness run folder (run A with --compare)")
      ->required();
  app.add_option("--world", o->report.worlds,
                 "World folders for the maps, where summary.json names none (repeatable)");
  app.add_option("--robot", o->report.robot,
                 "Robot body bounding the maps' slice, where summary.json names none");
  app.add_option("--worst", o->report.worst, "Worst episodes shown with maps")
      ->default_val(6)
      ->check(CLI::Range(0, 1000));
  app.add_option("--max-rows", o->report.max_rows, "Rows of the all-episodes table")
      ->default_val(500)
      ->check(CLI::Range(0, 10000000));
  app.add_flag("--quiet", o->report.quiet, "No progress bar");
  app.add_option("--compare", o->report.compare,
                 "A second eval run of the same episodes, differing only in --mode (and the "
                 "controller file): a table of both runs' SR, SPL, NE, TL, nDTW, SDTW, OSR, fall, "
                 "stuck and collision rates with B - A and its 95% interval over paths")
      ->type_name("RUN_B");
  app.footer(
      "Writes RUN_DIR/report/index.html and report/images/: static, no scripts, no network.\n"
      "With --compare RUN_B, RUN_DIR is run A (e.g. --mode teleport, VLN-PE's flash\n"
      "controller) and RUN_B run B (e.g. --mode physics): the comparison heads the page and is\n"
      "written to RUN_DIR/report/comparison.json. Runs of other episodes, worlds, body, agent,\n"
      "seed or noise, and unfinished runs, are refused (exit status 2, naming what differs).\n"
      "See docs/reports.md.");
  return [o] {
    const std::string index = bridge::writeReport(o->run, o->report);
    std::printf("wrote %s\n", index.c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
