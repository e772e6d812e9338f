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
#include "bridge/run/run_folder.h"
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
  std::printf("%s", bridge::evalSummaryText(s).c_str());
}

// The count and first messages of errored episodes (stderr), and the exit status.
int errorStatus(const bridge::EvalSummary& s, bool allow_errors) {
  std::fflush(stdout);
  std::fprintf(stderr, "%s", bridge::erroredText(s, allow_errors).c_str());
  return bridge::evalExitStatus(s, allow_errors);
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
  app.add_flag("--resume", o->resume,
               "Continue the run in --out, skipping finished episodes (with the settings it was "
               "started with: run.json)");
  app.add_option("--observations", o->observations,
                 "What agents see besides the candidates: none (the default), rendered (the 36 "
                 "views and the candidates' views rendered at the TRUE camera pose, encoded by "
                 "--features) or lookup (the LOCALISED node's features from --feature-file). A "
                 "marval: agent defaults to rendered. docs/eval.md, \"Observations\"");
  app.add_flag("--render", o->render, "The same as --observations rendered (docs/rendering.md)");
  app.add_option("--render-config", o->render_config,
                 "Renderer settings with rendered observations (configs/render/*.yaml)");
  app.add_option("--features", o->features,
                 "View features with rendered observations: builtin (the default), semantic or "
                 "onnx:PATH (an ONNX image encoder). A marval: agent renders the views it was "
                 "trained on; a different --features or --render-config is an error");
  app.add_option("--candidates", o->candidates,
                 "Where candidates' directions are measured from: graph-camera (the default) or "
                 "body-camera (a marval: agent uses its checkpoint's; docs/eval.md, "
                 "\"Candidates\")");
  app.add_option("--feature-file", o->feature_file,
                 "With --observations lookup: a feature file of `navbridge features` (TSV or "
                 "HDF5, 36 x D floats per node) holding every node of the episodes' scans");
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
    setup.options.bridge.lookup =
        bridge::observationLookup(*o, setup.episodes, setup.worlds.graphs());
    std::unique_ptr<MpiSession> mpi;
    if (o->mpi) mpi = std::make_unique<MpiSession>();
    const auto summary = runEvalDistributed(setup, setup.options, o->out, mpi.get());
    printSummary(summary);
    return errorStatus(summary, o->allow_errors);
  };
}

Command addMerge(CLI::App& app) {
  struct Options {
    std::vector<std::string> runs;
    std::string out;
  };
  auto o = std::make_shared<Options>();
  app.add_option("runs", o->runs, "Finished run folders of the same settings (shards)")->required();
  app.add_option("--out", o->out, "Folder for the merged run (new or empty)")->required();
  app.footer(
      "Joins the runs of `eval --shard i/K` (or any runs of the same mode, agent, robot and seed)\n"
      "into one run folder: records sorted by instruction id, summary recomputed. An episode in\n"
      "two runs must have the same record. --out must be a new (or empty) folder: an existing\n"
      "run or world there is never replaced.");
  return [o] {
    bridge::requireNewOutputFolder(o->out, "--out");
    printSummary(bridge::mergeRuns(o->runs, o->out));
    return 0;
  };
}

}  // namespace navbridge::tools
