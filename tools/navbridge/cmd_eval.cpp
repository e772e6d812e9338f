#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include "bridge/episode/observations.h"
#include "bridge/graph/episodes.h"
#include "bridge/run/agent_factory.h"
#include "bridge/run/evaluation.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"
#include "sim/render/render.h"
#include "sim/scene.h"
#include "tools/navbridge/commands.h"
#include "tools/navbridge/eval_setup.h"
#include "tools/navbridge/mpi_session.h"

namespace navbridge::tools {
namespace {

void printSummary(const bridge::EvalSummary& s) {
  std::printf("%s\n",
              fmt::format("{:<20} {:>12} {:>12}", "metric", "discrete", "continuous").c_str());
  for (const char* m : {"success", "spl", "ndtw", "navigation_error", "trajectory_length"}) {
    auto get = [&](const std::map<std::string, double>& x) {
      auto it = x.find(m);
      return it == x.end() ? std::string("-") : fmt::format("{:.4f}", it->second);
    };
    std::printf("%s\n",
                fmt::format("{:<20} {:>12} {:>12}", m, get(s.discrete), get(s.continuous)).c_str());
  }
  auto it = s.continuous.find("collisions");
  std::printf("%s\n", fmt::format("{:<20} {:>12} {:>12}", "collisions", "-",
                                  it == s.continuous.end() ? std::string("-")
                                                           : fmt::format("{:.4f}", it->second))
                          .c_str());
  std::printf("episodes: %d; discrete and continuous success differ in %d\n", s.episodes,
              s.success_disagreements);
  for (const auto& [cause, n] : s.disagreement_causes)
    std::printf("  %-20s %d\n", cause.c_str(), n);
  std::printf("action outcomes:");
  for (const auto& [k, n] : s.outcomes) std::printf(" %s %d", k.c_str(), n);
  std::printf("\n");
}

}  // namespace

Command addEval(CLI::App& app) {
  struct Options : EvalSetupOptions {
    std::string out;
    bool resume = false;
  };
  auto o = std::make_shared<Options>();
  addEvalSetupOptions(app, *o);
  app.add_option("--out", o->out, "Run folder: episodes.jsonl and summary.json")->required();
  app.add_flag("--resume", o->resume, "Continue the run in --out, skipping finished episodes");
  app.add_flag("--render", o->render,
               "Render the 36 views and the candidates' views at the true pose into each "
               "observation (off by default; docs/rendering.md)");
  app.add_option("--render-config", o->render_config,
                 "Renderer settings with --render (configs/render/*.yaml)");
  app.add_option("--features", o->features,
                 "View features with --render: builtin or onnx:PATH (an ONNX image encoder)")
      ->default_val("builtin");
  app.footer(
      "Modes: teleport jumps to the chosen node (Matterport3D); kinematic follows the planned,\n"
      "collision-checked path exactly; physics drives the Bullet body along it. Discrete metrics\n"
      "are computed on the localised node path, continuous ones on the true trajectory\n"
      "(docs/eval.md). Episodes run on --threads workers; --shard i/K or --mpi split a run\n"
      "over processes or machines and `navbridge merge` joins the parts (docs/scale.md).");
  return [o] {
    bridge::EvalSetup setup = bridge::loadEvalSetup(*o);
    setup.options.resume = o->resume;
    setup.options.bridge.rendering = bridge::observationRendering(*o, setup.episodes, setup.body);
    std::unique_ptr<MpiSession> mpi;
    if (o->mpi) mpi = std::make_unique<MpiSession>();
    const auto summary = runEvalDistributed(setup, setup.options, o->out, mpi.get());
    printSummary(summary);
    return 0;
  };
}

Command addMerge(CLI::App& app) {
  struct Options {
    std::vector<std::string> runs;
    std::string out;
  };
  auto o = std::make_shared<Options>();
  app.add_option("runs", o->runs, "Finished run folders of the same settings (shards)")->required();
  app.add_option("--out", o->out, "Folder for the merged run")->required();
  app.footer(
      "Joins the runs of `eval --shard i/K` (or any runs of the same mode, agent, robot and seed)\n"
      "into one run folder: records sorted by instruction id, summary recomputed. An episode in\n"
      "two runs must have the same record.");
  return [o] {
    printSummary(bridge::mergeRuns(o->runs, o->out));
    return 0;
  };
}

}  // namespace navbridge::tools
