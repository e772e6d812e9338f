#pragma once

// Sub-commands of the navbridge program. Each registers its options on the app and returns the
// function that runs it (returning the exit status). The tool stays thin: every command parses
// options and calls the libraries.

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace navbridge::tools {

using Command = std::function<int()>;

/// Where the scenes and graphs come from, for commands that need worlds (eval, validate):
/// world folders, or a Matterport3D-style connectivity folder with scene meshes.
struct WorldSourceOptions {
  std::vector<std::string> worlds;
  std::string connectivity;
  std::string scenes;
  std::string scene_up = "y";
};

/// Registers --world, --connectivity, --scenes and --scene-up on `app`.
void addWorldSourceOptions(CLI::App& app, WorldSourceOptions& options);
/// Throws InputError unless exactly one of --world and --connectivity was given.
void checkWorldSource(const WorldSourceOptions& options);

/// Records in a run's summary.json what `navbridge report` needs to draw maps: "worlds" (the
/// world folders, absolute; empty with --connectivity) and the robot files: `robot_files` with
/// one entry of empty name gives "robot_file", otherwise "robot_files" {name: file}.
void recordRunInputs(const std::string& summary_path, const std::vector<std::string>& worlds,
                     const std::map<std::string, std::string>& robot_files);

Command addGraphStats(CLI::App& app);
Command addBuildGraph(CLI::App& app);
Command addGraphFit(CLI::App& app);
Command addScore(CLI::App& app);
Command addWorldgen(CLI::App& app);
Command addSample(CLI::App& app);
Command addEval(CLI::App& app);
Command addValidate(CLI::App& app);
Command addMerge(CLI::App& app);
Command addTrain(CLI::App& app);
Command addRobustness(CLI::App& app);
Command addMap(CLI::App& app);
Command addReport(CLI::App& app);
Command addRender(CLI::App& app);

}  // namespace navbridge::tools
