#pragma once

// `navbridge convert` as a library call: graph episodes (R2R, RxR, a world's episode sets) to
// VLN-CE episodes for one robot body (docs/convert.md).
//
// Each episode's reference path is checked as `navbridge validate` checks it (the same
// validation run: bridge/run/validate_run.h), then
//   dropped    when validate finds it not executable (reason: validate's, e.g. "step",
//              "no-floor", "blocked", "not-adjacent"), when a hop's plan is longer than
//              max_detour times its straight distance ("detour-too-long"), or when the body
//              collides at the start and no free floor lies within repair_radius_m of it
//              ("start-not-repairable");
//   repaired   when the body standing on the start node's floor point touches the scene: the
//              start moves to the nearest free floor point within repair_radius_m (rings of 16
//              directions every 0.03 m, as the planner snaps a start), from which the first hop
//              still plans (reason "start-in-collision", with the object touched when known);
//   kept       otherwise.
// Kept and repaired episodes become VLN-CE episodes (bridge/graph/vlnce_episodes.h): every
// reference node is projected onto the walking surface under its floor point (Planner::
// surfacePoint, the surface the body stands on there), the start is the (repaired) first point,
// the goal the last, with radius goal_radius_m; the start rotation is the episode's heading;
// info.geodesic_distance is the length of the body's plans along the reference path (the plan
// of each hop as validate made it: an upper bound of the geodesic distance).
//
// Units and frames: metres, W. Determinism: plans are seeded by the edge as validate seeds them,
// so the same inputs give the same files on any number of threads. Thread safety: the functions
// only read their arguments and files; convertEpisodes validates edges on request.threads
// threads and decides the episodes on the calling one.

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "bridge/graph/vlnce_episodes.h"
#include "bridge/run/validate_run.h"

namespace navbridge::bridge {

struct ConvertRequest : WorldSource {
  std::string robot;                      ///< the robot YAML (--robot).
  std::vector<std::string> episodes;      ///< R2R / RxR episode files (--episodes).
  std::vector<std::string> episode_sets;  ///< the worlds' episode sets by name (--episode-set).
  std::string planner;                    ///< planner settings YAML, or empty (defaults).
  /// How far a start in collision may move to free floor, metres (--repair-radius, >= 0).
  double repair_radius_m = 0.5;
  /// The longest plan a hop may have, over its straight floor distance (--max-detour, >= 1);
  /// infinity: any detour validate finds is kept.
  double max_detour = std::numeric_limits<double>::infinity();
  double goal_radius_m = 3.0;  ///< the goals' success radius (--goal-radius, > 0).
  unsigned threads = 0;        ///< 0: all cores; results do not depend on it.
  bool quiet = false;          ///< no progress bar on stderr.
};

enum class ConvertStatus { kKept, kRepaired, kDropped };

/// "kept", "repaired", "dropped".
const char* convertStatusName(ConvertStatus status);

/// What became of one graph episode.
struct ConvertedEpisode {
  std::string instr_id;
  std::string scan;
  std::string split;  ///< splitOfFile of its file: the output file it goes to.
  std::string group;  ///< its file's name.
  ConvertStatus status = ConvertStatus::kKept;
  /// Why it was dropped or repaired (see the header comment); empty when kept.
  std::string reason;
  std::string detail;              ///< more on the reason, for people (may be empty).
  std::string first_failing_edge;  ///< "FROM->TO" when a hop made it dropped, else empty.
  double repair_m = 0.0;           ///< how far the start moved (repaired), metres.
  double max_plan_ratio = 0.0;     ///< the longest hop plan over its straight distance.
  std::int64_t episode_id = -1;    ///< its VLN-CE episode_id; -1 when dropped.
};

/// The conversion of every episode for one body.
struct ConvertResult {
  std::string robot;
  std::string robot_file;
  ConvertRequest options;
  std::vector<ConvertedEpisode> episodes;         ///< input order.
  std::map<std::string, VlnceEpisodeFile> files;  ///< per split: the kept and repaired episodes.
  /// The validation the verdicts come from (one robot).
  RobotValidation validation;
};

/// Converts the episodes of `request`. Episode ids are 1-based positions in the split's input
/// episodes (dropped ones included), so the same episode has the same id for every body;
/// trajectory_id is the path_id when it is an integer, else the 1-based position of the path in
/// the split. R2R episodes (no language) get {instruction_text, instruction_tokens} and their
/// files an instruction_vocab (instructionVocab over every R2R instruction converted, shared by
/// all files); RxR ones {instruction_id, language, instruction_text}. Throws InputError naming the
/// option or file for bad input (as runValidation does, and for repair_radius_m < 0, max_detour <
/// 1, goal_radius_m <= 0, no episodes).
ConvertResult convertEpisodes(const ConvertRequest& request);

/// One JSON line of episodes.jsonl (no newline): instr_id, scan, split, group, robot, status,
/// reason, detail, first_failing_edge (null when empty), repair_m, max_plan_ratio, episode_id
/// (null when dropped).
std::string convertedEpisodeJson(const ConvertResult& result, const ConvertedEpisode& e);
/// summary.json: command "convert", robot, robot_file, options, totals and by_split (each:
/// episodes, kept, repaired, dropped, repaired_by_reason, dropped_by_reason, file).
std::string convertSummaryJson(const ConvertResult& result);
/// The terminal table: one row per split and a total row, with the counts and drop reasons.
std::string convertTable(const ConvertResult& result);

/// One file convert writes, and how a file of that kind is recognised (for replacing it).
struct ConvertOutput {
  std::string path;
  std::string kind_name;  ///< "a VLN-CE episode file", "a convert summary", ...
  bool (*is_kind)(const std::string& path) = nullptr;
};
/// The files writeConversion writes under `out_dir`: <split>/<split>.json.gz per split,
/// episodes.jsonl and summary.json.
std::vector<ConvertOutput> conversionOutputs(const ConvertResult& result,
                                             const std::string& out_dir);
/// Writes them (creating the folders). Throws InputError naming a file it cannot write.
void writeConversion(const ConvertResult& result, const std::string& out_dir);

/// Whether `path` is a summary.json (resp. episodes.jsonl) that convert wrote.
bool isConvertSummary(const std::string& path);
bool isConvertEpisodeLog(const std::string& path);

}  // namespace navbridge::bridge
