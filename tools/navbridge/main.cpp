// navbridge: run discrete-graph VLN agents on an embodied robot body.
//
// Exit status: 0 success, 1 a run-time failure, 2 bad input (files, options).

#include <cstdio>
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "sim/error.h"
#include "tools/navbridge/commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "navbridge: evaluate Matterport3D-graph navigation agents (R2R, RxR, MARVAL) on the\n"
      "navigation graphs and, embodied, on a robot body in mesh scenes.\n"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "navbridge 0.1.0");

  std::map<CLI::App*, navbridge::tools::Command> commands;
  auto add = [&](navbridge::tools::Command (*f)(CLI::App&), const char* name, const char* help) {
    CLI::App* sub = app.add_subcommand(name, help);
    commands[sub] = f(*sub);
  };
  add(navbridge::tools::addGraphStats, "graph-stats",
      "Print node, edge, edge-length and degree statistics of navigation graphs");
  add(navbridge::tools::addBuildGraph, "build-graph",
      "Build a navigation graph for any mesh and body (MARVAL's Gibson edge rule)");
  add(navbridge::tools::addGraphFit, "graph-fit",
      "Grid-search the edge rule's weights against worlds' own graphs (precision, recall, F1)");
  add(navbridge::tools::addScore, "score",
      "Score an R2R/RxR submission on the navigation graphs with the official metrics");
  add(navbridge::tools::addWorldgen, "worldgen",
      "Generate a procedural house world (mesh, graph, objects, R2R/RxR episodes) from a seed");
  add(navbridge::tools::addSample, "sample",
      "Sample R2R- or RxR-style trajectories with templated instructions on a world");
  add(navbridge::tools::addEval, "eval",
      "Run an agent on episodes with a body: teleport, kinematic or physics, discrete vs "
      "continuous metrics");
  add(navbridge::tools::addValidate, "validate",
      "Check which graph edges, episodes and submissions a robot body can execute on the meshes");
  add(navbridge::tools::addRobustness, "robustness",
      "Sweep actuation, slip, drift, localisation or start-pose noise: metrics with 95% "
      "intervals and plots");
  add(navbridge::tools::addMerge, "merge",
      "Join the shards of an eval run (--shard i/K or job arrays) into one run folder");
  add(navbridge::tools::addMap, "map",
      "Draw a top-down map of a world per storey, and of an eval episode on it (PNG)");
  add(navbridge::tools::addReport, "report",
      "Write a static HTML report of an eval, validate or robustness run (RUN_DIR/report/)");
  add(navbridge::tools::addTrain, "train",
      "Train the MARVAL agent (pretraining on generated worlds, fine-tuning, DAgger) into a "
      "checkpoint for --agent marval:FILE");
  add(navbridge::tools::addRender, "render",
      "Render RGB, depth and object-id views or panoramas of a world off-screen (OSMesa)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    for (auto& [sub, run] : commands) {
      if (sub->parsed()) return run();
    }
  } catch (const navbridge::InputError& e) {
    std::fprintf(stderr, "navbridge: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "navbridge: failed: %s\n", e.what());
    return 1;
  }
  return 1;
}
