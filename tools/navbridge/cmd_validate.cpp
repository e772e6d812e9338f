#include <cstdio>
#include <memory>
#include <vector>

#include "bridge/run/validate_run.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

Command addValidate(CLI::App& app) {
  auto o = std::make_shared<bridge::ValidateRequest>();
  addWorldSourceOptions(app, *o);
  app.add_option("--robot", o->robots, "Robot body (configs/robots/*.yaml; repeatable)")
      ->required();
  app.add_option("--episodes", o->episodes,
                 "Episode files (R2R / RxR) whose reference paths are checked (repeatable)");
  app.add_option("--episode-set", o->episode_sets,
                 "Episode sets of the worlds by name (e.g. val_seen_r2r, from world.yaml), checked "
                 "as --episodes files are (repeatable)");
  app.add_option("--predictions", o->predictions,
                 "An R2R submission whose predicted trajectories are checked");
  app.add_option("--trajectories", o->trajectories,
                 "Continuous trajectories to sweep: an eval run's episodes.jsonl");
  app.add_option("--planner", o->planner, "Planner settings YAML (configs/planner/*.yaml)");
  app.add_flag("--directed", o->directed, "Validate every edge in both directions");
  app.add_option("--threads", o->threads,
                 "Worker threads (0: all cores; results do not depend on it)")
      ->default_val(0)
      ->check(threadCount());
  app.add_option("--out", o->out, "Output folder: edges.jsonl, episodes.jsonl, summary.json")
      ->required();
  app.add_flag("--quiet", o->quiet, "No progress bar");
  app.footer(
      "Edge verdicts: free, detour, blocked, headroom, step, slope, no-floor (docs/validate.md).\n"
      "An episode or predicted trajectory is executable when all its edges are free or detour.");
  return [o] {
    const std::vector<bridge::RobotValidation> results = bridge::runValidation(*o);
    std::printf("%s", bridge::validationTable(results).c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
