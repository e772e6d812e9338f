#pragma once

// What `navbridge report` reads from a run's summary.json to draw maps over the meshes: the
// world folders and the robot files of the run (validate writes them; eval records them through
// EvalOptions).

#include <map>
#include <string>
#include <vector>

namespace navbridge::bridge {

/// Rewrites the JSON object in `summary_path` with "worlds" (the world folders, absolute; empty
/// with --connectivity) and the robot files: `robot_files` with one entry of empty name gives
/// "robot_file", otherwise "robot_files" {name: file}; none when `robot_files` is empty. Paths
/// are made absolute and normal. Throws InputError naming the file when it cannot be read,
/// parsed or written.
/// The split (episode set) an episode file holds, as records and summaries name it: the file's
/// name without its .gz, then .jsonl or .json ("worlds/house0001/episodes/val_seen_r2r.json" ->
/// "val_seen_r2r"; a world's set files are named after their sets).
std::string splitOfFile(const std::string& episode_file);

void recordRunInputs(const std::string& summary_path, const std::vector<std::string>& worlds,
                     const std::map<std::string, std::string>& robot_files);

}  // namespace navbridge::bridge
