// navbridge export-submission: the R2R submission of an eval run.

#include <cstdio>
#include <memory>

#include "bridge/run/submission.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

Command addExportSubmission(CLI::App& app) {
  struct Options {
    std::string run;
    std::string out;
  };
  auto o = std::make_shared<Options>();
  app.add_option("RUN_DIR", o->run, "An eval run folder (navbridge eval --out)")->required();
  app.add_option("--out", o->out,
                 "Submission file to write; an existing file is replaced only when it is a "
                 "submission")
      ->required();
  app.footer(
      "Writes the run's localised discrete paths as an R2R submission, a JSON array of\n"
      "{instr_id, trajectory: [[viewpoint, heading, elevation], ...]}, for `navbridge score\n"
      "--predictions` and `navbridge validate --predictions` (docs/eval.md, docs/formats.md).");
  return [o] {
    const int n = bridge::exportSubmission(o->run, o->out);
    std::printf("wrote %s (%d trajectories)\n", o->out.c_str(), n);
    return 0;
  };
}

}  // namespace navbridge::tools
