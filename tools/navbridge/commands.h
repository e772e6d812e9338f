#pragma once

// Sub-commands of the navbridge program. Each registers its options on the app and returns the
// function that runs it (returning the exit status). The tool stays thin: every command parses
// options and calls the libraries.

#include <array>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bridge/world/world_source.h"

namespace navbridge::tools {

/// A CLI11 check for a seed option: digits only, so that "-1" is refused instead of becoming
/// 2^64 - 1 (CLI11's conversion for an unsigned option).
const CLI::Validator& seedDigits();
/// A CLI11 check for a number option: finite (CLI11's own ranges let "nan" through) and in
/// [lo, hi].
CLI::Validator finiteIn(double lo, double hi);
/// A CLI11 check for a --threads option: 0 (all cores) to kMaxThreads.
const CLI::Validator& threadCount();
inline constexpr unsigned kMaxThreads = 256;

using Command = std::function<int()>;

/// This program's command line as `navbridge NAME ARGS...`, each argument quoted for /bin/sh
/// where it needs it (for run settings a user can paste); set by runCommand before the command
/// runs, empty before.
const std::string& commandLine();

/// One sub-command: `navbridge NAME ...` runs the program libexec/navbridge/navbridge-NAME
/// (tools/navbridge/main.cpp), so each command loads only the libraries it uses.
struct CommandInfo {
  const char* name;
  const char* help;
};

/// Every sub-command, in the order `navbridge --help` lists them.
inline constexpr std::array<CommandInfo, 17> kCommands{{
    {"graph-stats", "Print node, edge, edge-length and degree statistics of navigation graphs"},
    {"build-graph", "Build a navigation graph for any mesh and body (MARVAL's Gibson edge rule)"},
    {"graph-fit",
     "Grid-search the edge rule's weights against worlds' own graphs (precision, recall, F1)"},
    {"score", "Score an R2R/RxR submission on the navigation graphs with the official metrics"},
    {"worldgen",
     "Generate a procedural house world (mesh, graph, objects, R2R/RxR episodes) from a seed"},
    {"sample", "Sample R2R- or RxR-style trajectories with templated instructions on a world"},
    {"eval",
     "Run an agent on episodes with a body: teleport, kinematic or physics, discrete vs "
     "continuous metrics"},
    {"validate",
     "Check which graph edges, episodes and submissions a robot body can execute on the meshes"},
    {"convert",
     "Convert R2R/RxR episodes to VLN-CE episodes (.json.gz) for a robot body: kept, repaired "
     "or dropped with the reason"},
    {"export-submission",
     "Write an eval run's localised paths as an R2R submission for score and validate"},
    {"robustness",
     "Sweep actuation, slip, drift, localisation or start-pose noise: metrics with 95% "
     "intervals and plots"},
    {"merge", "Join the shards of an eval run (--shard i/K or job arrays) into one run folder"},
    {"map", "Draw a top-down map of a world per storey, and of an eval episode on it (PNG)"},
    {"report",
     "Write a static HTML report of an eval, validate or robustness run (RUN_DIR/report/)"},
    {"train",
     "Train the MARVAL agent (pretraining on generated worlds, fine-tuning, DAgger) into a "
     "checkpoint for --agent marval:FILE"},
    {"render", "Render RGB, depth and object-id views or panoramas of a world off-screen (OSMesa)"},
    {"features",
     "Export every node's 36-view features (builtin, semantic) as TSV/base64 (EnvDrop) or HDF5 "
     "(HAMT)"},
}};

/// The command called `name`, or null.
inline const CommandInfo* findCommand(const char* name) {
  for (const CommandInfo& c : kCommands) {
    if (std::strcmp(c.name, name) == 0) return &c;
  }
  return nullptr;
}

/// The main() of one command's program: parses `argv` (the command's own options) with the
/// options `add` registers, runs the command and maps errors to the exit status (0 success,
/// 1 a run-time failure, 2 bad input).
int runCommand(const CommandInfo& info, Command (*add)(CLI::App&), int argc, char** argv);

/// Where the scenes and graphs come from, for commands that need worlds (eval, validate).
using WorldSourceOptions = bridge::WorldSource;

/// Registers --world, --connectivity, --scenes and --scene-up on `app`.
void addWorldSourceOptions(CLI::App& app, WorldSourceOptions& options);

Command addGraphStats(CLI::App& app);
Command addBuildGraph(CLI::App& app);
Command addGraphFit(CLI::App& app);
Command addScore(CLI::App& app);
Command addWorldgen(CLI::App& app);
Command addSample(CLI::App& app);
Command addEval(CLI::App& app);
Command addValidate(CLI::App& app);
Command addConvert(CLI::App& app);
Command addMerge(CLI::App& app);
Command addExportSubmission(CLI::App& app);
Command addTrain(CLI::App& app);
Command addRobustness(CLI::App& app);
Command addMap(CLI::App& app);
Command addReport(CLI::App& app);
Command addRender(CLI::App& app);
Command addFeatures(CLI::App& app);

}  // namespace navbridge::tools
