#pragma once

// Options and helpers the graph-building commands share (build-graph, worldgen --from-scene,
// graph-fit). Defined in cmd_build_graph.cpp.

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "bridge/authoring/graph_build.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/scene.h"

namespace navbridge::tools {

struct GraphBuildCliOptions {
  bridge::GraphBuildConfig config;
  std::string robot;
  bool quiet = false;
  bool no_verify = false;
};

/// Registers --robot, --spacing, --lambda-d, --lambda-p, --seed, --cell, --threads, --no-verify,
/// --quiet and the rest of GraphBuildConfig's options.
void addGraphBuildOptions(CLI::App& app, GraphBuildCliOptions& options);

struct BuiltSceneGraph {
  sim::BodySpec body;
  std::unique_ptr<sim::Scene> scene;
  std::unique_ptr<sim::CollisionWorld> world;
  bridge::BuiltGraph graph;
};

/// Loads the scene (up axis "z" or "y") and the robot and builds the graph, with a progress bar
/// on stderr unless quiet or stderr is not a terminal. Throws InputError.
BuiltSceneGraph buildSceneGraph(const std::string& scene_path, const std::string& up,
                                const GraphBuildCliOptions& options);

/// Two lines of statistics for the terminal.
std::string graphSummary(const bridge::BuiltGraph& graph);

}  // namespace navbridge::tools
