// navbridge map: a top-down map of a world, and of an eval episode on it.

#include <cstdio>
#include <filesystem>
#include <memory>

#include "bridge/report/map.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tools/navbridge/commands.h"
#include "tools/navbridge/output_file.h"

namespace navbridge::tools {

Command addMap(CLI::App& app) {
  struct Options {
    std::string world;
    std::string episode;
    std::string run;
    std::string robot;
    std::vector<int> floors;
    std::string out;
    double px_per_m = 64.0;
    bool no_labels = false;
    bool crop = false;
    bool no_crop = false;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--world", o->world, "World folder (docs/worlds.md)")->required();
  app.add_option("--episode", o->episode, "Draw this episode (instr_id) of the --run");
  app.add_option("--run", o->run, "Eval run folder (its episodes.jsonl) or an episodes.jsonl");
  app.add_option("--robot", o->robot,
                 "Robot body whose step height and height bound the slice (default: the run's "
                 "robot when summary.json names its file, else 0.15-1.5 m)");
  app.add_option("--floor", o->floors, "Storey to draw (repeatable; default all)");
  app.add_option("--px-per-m", o->px_per_m, "Scale in pixels per metre")->default_val(64.0);
  app.add_flag("--no-labels", o->no_labels, "No object and room labels");
  auto* crop = app.add_flag("--crop", o->crop,
                            "With --episode: show only the episode (its paths, trajectory, "
                            "start, goal and success circle) plus a 1 m margin");
  app.add_flag("--no-crop", o->no_crop, "With --episode: show the whole scene")->excludes(crop);
  app.add_option("--out", o->out, "The PNG file to write")->required();
  app.footer(
      "One panel per storey: the mesh sliced between the floor and body height, objects\n"
      "labelled, the graph; with --episode the reference path, planned paths, the true\n"
      "trajectory, failed moves (dashed, labelled with the outcome), contacts, start and goal.\n"
      "An episode map is cropped to the episode plus a 1 m margin by default when the whole\n"
      "scene is more than twice as wide or twice as tall as the episode (--crop, --no-crop\n"
      "decide instead). See docs/reports.md.");
  return [o] {
    if (o->episode.empty() != o->run.empty())
      throw InputError("--episode/--run", "",
                       "give both --episode ID and --run RUN_DIR, or neither");
    if ((o->crop || o->no_crop) && o->episode.empty())
      throw InputError(o->crop ? "--crop" : "--no-crop", "",
                       "crops to an episode: give --episode ID and --run RUN_DIR");
    namespace fs = std::filesystem;
    std::string robot = o->robot;
    std::string jsonl = o->run;
    if (!o->run.empty() && fs::is_directory(o->run)) {
      jsonl = (fs::path(o->run) / "episodes.jsonl").string();
      const fs::path summary = fs::path(o->run) / "summary.json";
      if (robot.empty() && fs::exists(summary)) {
        const Json s = parseJson(readFileText(summary.string()), summary.string());
        if (s.contains("robot_file") && s["robot_file"].is_string() &&
            fs::exists(s["robot_file"].get<std::string>()))
          robot = s["robot_file"].get<std::string>();
      }
    }
    bridge::MapOptions mo;
    if (!robot.empty()) mo = bridge::MapOptions::fromBody(sim::loadBodySpec(robot));
    mo.floors = o->floors;
    mo.px_per_m = o->px_per_m;
    mo.labels = !o->no_labels;
    mo.crop = o->crop      ? bridge::MapOptions::Crop::kOn
              : o->no_crop ? bridge::MapOptions::Crop::kOff
                           : bridge::MapOptions::Crop::kAuto;
    checkReplaceable(o->out, "--out", "a PNG image", isPngFile);
    const bridge::World world = bridge::loadWorld(o->world);
    if (o->episode.empty()) {
      bridge::TopDownMap map(world, mo);
      map.drawGraph(*world.graph);
      map.writePng(o->out);
    } else {
      const bridge::MapEpisode e = bridge::loadMapEpisode(jsonl, o->episode);
      if (e.scan != world.name())
        throw InputError("--world", "",
                         "episode " + e.instr_id + " ran in " + e.scan + ", not " + world.name());
      bridge::writeEpisodeMap(world, e, mo, o->out);
    }
    std::printf("wrote %s\n", o->out.c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
