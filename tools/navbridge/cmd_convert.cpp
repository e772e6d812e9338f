// navbridge convert: graph episodes (R2R / RxR, a world's episode sets) to VLN-CE episodes for
// one robot body (bridge/run/vlnce_convert.h, docs/convert.md).

#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>

#include "bridge/run/vlnce_convert.h"
#include "sim/core/error.h"
#include "tools/navbridge/commands.h"
#include "tools/navbridge/output_file.h"

namespace navbridge::tools {

Command addConvert(CLI::App& app) {
  struct Options : bridge::ConvertRequest {
    std::string out;
    double max_detour_option = 0.0;  // 0: no limit
  };
  auto o = std::make_shared<Options>();
  addWorldSourceOptions(app, *o);
  app.add_option("--robot", o->robot, "Robot body the episodes are for (configs/robots/*.yaml)")
      ->required();
  app.add_option("--episodes", o->episodes,
                 "Episode files (R2R / RxR JSON, JSON Lines, .gz) to convert (repeatable)");
  app.add_option("--episode-set", o->episode_sets,
                 "Episode sets of the worlds by name (e.g. val_seen_r2r, from world.yaml), "
                 "converted as --episodes files are (repeatable)");
  app.add_option("--planner", o->planner, "Planner settings YAML (configs/planner/*.yaml)");
  app.add_option("--repair-radius", o->repair_radius_m,
                 "How far, in metres, a start where the body touches the scene may move to free "
                 "floor (0: never repair; such episodes are dropped)")
      ->default_val(0.5)
      ->check(finiteIn(0.0, 10.0));
  app.add_option("--max-detour", o->max_detour_option,
                 "Drop an episode when a hop's plan is longer than this many times its straight "
                 "distance (>= 1; 0, the default: no limit, as validate)")
      ->default_val(0.0)
      ->check(finiteIn(0.0, 1000.0));
  app.add_option("--goal-radius", o->goal_radius_m, "Success radius of the goals, metres")
      ->default_val(3.0)
      ->check(finiteIn(0.01, 100.0));
  app.add_option("--threads", o->threads,
                 "Worker threads (0: all cores; results do not depend on it)")
      ->default_val(0)
      ->check(threadCount());
  app.add_option("--out", o->out,
                 "Output folder: <split>/<split>.json.gz per episode set (VLN-CE's layout), "
                 "episodes.jsonl (what became of each episode) and summary.json")
      ->required();
  app.add_flag("--quiet", o->quiet, "No progress bar");
  app.footer(
      "Each reference path is checked as `navbridge validate` checks it, for this body. An\n"
      "episode is kept; repaired when the body touches the scene at the start node (the start\n"
      "moves to the nearest free floor within --repair-radius from which the first hop plans);\n"
      "or dropped with its reason: validate's (step, slope, headroom, blocked, no-floor,\n"
      "not-adjacent), detour-too-long (--max-detour) or start-not-repairable. Reference nodes\n"
      "become floor points on the walking surface under their cameras; positions are written\n"
      "in Habitat's y-up frame and the heading as a rotation about +y (docs/formats.md).");
  return [o] {
    if (o->max_detour_option != 0.0) {
      if (o->max_detour_option < 1.0)
        throw InputError("--max-detour", "", "expected 0 (no limit) or a ratio >= 1");
      o->max_detour = o->max_detour_option;
    } else {
      o->max_detour = std::numeric_limits<double>::infinity();
    }
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(fs::symlink_status(o->out, ec)) && !fs::is_directory(fs::symlink_status(o->out)))
      throw InputError(o->out, "--out", "exists and is not a folder");
    const bridge::ConvertResult result = bridge::convertEpisodes(*o);
    for (const auto& f : bridge::conversionOutputs(result, o->out))
      checkReplaceable(f.path, "--out", f.kind_name, f.is_kind);
    bridge::writeConversion(result, o->out);
    std::printf("%s", bridge::convertTable(result).c_str());
    std::printf("wrote %s\n", (fs::path(o->out) / "summary.json").string().c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
