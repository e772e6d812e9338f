#pragma once

// Episodes (R2R and RxR) and predictions (the R2R submission format); spec/VLN-FORMATS.md §3, §6.
//
// An Episode is one instruction to follow: R2R files hold paths with several instructions, and
// each instruction k of path P is the episode with instr_id "P_k" (as MatterSim's R2R loader
// and every R2R agent do). RxR guide files hold one instruction per record, with instr_id the
// record's instruction_id.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace navbridge::bridge {

class NavGraphSet;

struct Episode {
  std::string instr_id;           ///< "<path_id>_<k>" (R2R) or the instruction_id (RxR).
  std::string path_id;            ///< the path's id, as text.
  std::string scan;               ///< scan id.
  std::vector<std::string> path;  ///< reference viewpoint ids, start to goal.
  double heading_rad = 0.0;       ///< start heading (elevation is 0).
  std::string instruction;
  std::optional<double> distance_m;  ///< R2R `distance`, when given.
  std::string language;              ///< RxR only (e.g. "en-US").
  std::string split;                 ///< RxR `split`, else empty.
  std::string source;                ///< file the episode came from.
  std::string field;                 ///< its location there ("[12]" or "line 7").
  /// The goal's floor point (m, W), when the episode gives one (VLN-CE episodes); else the
  /// goal is the last path node's floor point. Agents off the graph are scored against it.
  std::optional<std::array<double, 3>> goal_position;
};

/// Reads an episode file: an R2R JSON array, an RxR guide JSON array, or RxR guide JSON Lines
/// (optionally .gz). The format is detected from the content. Throws InputError naming the file
/// and the field for malformed input; an empty file or a file with no episodes is an error.
std::vector<Episode> loadEpisodes(const std::string& path);
/// The same from text already in memory; `source` names it in messages.
std::vector<Episode> parseEpisodes(const std::string& text, const std::string& source);

/// Checks that every episode's scan is loaded and every path viewpoint exists and is included
/// in it; throws InputError naming the episode's file and field otherwise.
void validateEpisodes(const std::vector<Episode>& episodes, const NavGraphSet& graphs);

/// Checks that consecutive viewpoints of every reference path are adjacent in the graph (a
/// repeated viewpoint is allowed); throws InputError(file, "instr_id ID: path[i]") naming the
/// hop otherwise. `navbridge eval` calls it before running; `navbridge validate` instead
/// reports such paths as "not-adjacent". Episodes of unknown scans or viewpoints are skipped
/// (validateEpisodes reports them).
void validateReferenceHops(const std::vector<Episode>& episodes, const NavGraphSet& graphs);

/// One predicted trajectory. Headings and elevations are kept when the file gives them.
struct Prediction {
  std::string instr_id;
  std::vector<std::string> viewpoints;
  std::vector<double> headings_rad;    ///< empty, or one per viewpoint.
  std::vector<double> elevations_rad;  ///< empty, or one per viewpoint.
  std::string field;                   ///< location in the file ("[3]").
};

/// Reads a submission: a JSON array of {"instr_id", "trajectory": [[viewpoint, heading,
/// elevation], ...]} (R2R). Also accepted: "instruction_id" for "instr_id", "path" holding
/// viewpoint ids for "trajectory", and JSON Lines of the same objects. Duplicate ids, empty
/// trajectories and ill-typed entries are errors naming the file and field.
std::vector<Prediction> loadPredictions(const std::string& path);
std::vector<Prediction> parsePredictions(const std::string& text, const std::string& source);

}  // namespace navbridge::bridge
