#pragma once

// The episode record: what happened in one episode, and its JSON form, one line of
// RUN_DIR/episodes.jsonl (docs/eval.md). recordToJson is the format's one writer and
// recordFromJson its one reader: resume, merge, summaries, maps, reports, robustness and
// validation read records through it. recordToJson(recordFromJson(line)) == line.

#include <array>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "bridge/metrics/metrics.h"
#include "bridge/motion/noise.h"
#include "bridge/motion/outcome.h"

namespace navbridge::bridge {

/// How a chosen candidate is executed (docs/eval.md).
enum class BridgeMode { kTeleport, kKinematic, kPhysics };

/// The one name table of the modes.
inline constexpr std::array<std::pair<BridgeMode, std::string_view>, 3> kBridgeModeNames{{
    {BridgeMode::kTeleport, "teleport"},
    {BridgeMode::kKinematic, "kinematic"},
    {BridgeMode::kPhysics, "physics"},
}};

/// "teleport", "kinematic" or "physics"; throws InputError naming `source` otherwise.
BridgeMode parseBridgeMode(const std::string& text, const std::string& source = "--mode");
const char* bridgeModeName(BridgeMode mode);

/// Why an episode ended.
enum class EpisodeEnd {
  kStop,        ///< the agent chose STOP.
  kMaxActions,  ///< the agent used its actions up.
  kFell,        ///< the body fell (or its physics failed).
  kError,       ///< the agent or the run failed (EpisodeRecord::error says why).
};

/// The one name table of the episode ends.
inline constexpr std::array<std::pair<EpisodeEnd, std::string_view>, 4> kEpisodeEndNames{{
    {EpisodeEnd::kStop, "stop"},
    {EpisodeEnd::kMaxActions, "max-actions"},
    {EpisodeEnd::kFell, "fell"},
    {EpisodeEnd::kError, "error"},
}};

std::string_view episodeEndName(EpisodeEnd end);
/// The end called `name`, or nullopt.
std::optional<EpisodeEnd> parseEpisodeEnd(std::string_view name);
/// Write the names (test messages, logs).
std::ostream& operator<<(std::ostream& os, EpisodeEnd end);
std::ostream& operator<<(std::ostream& os, BridgeMode mode);

/// One sample of the body's true trajectory.
struct PoseSample {
  double t_s = 0.0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< floor point of the body.
  double heading_rad = 0.0;
};

/// Where the body began touching the scene (physics mode; sim::ContactEvent).
struct ContactRecord {
  double t_s = 0.0;                               ///< simulated time of the episode.
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< contact point on the scene.
  int object_id = -1;                             ///< objects.json id, -1 for structure/unknown.
};

/// What happened to one agent action.
struct ActionRecord {
  int step = 0;
  std::string target;  ///< viewpoint id the agent chose (graph space; else empty).
  /// The move of an agent off the graph: forward, turn-left, turn-right (lowlevel), waypoint
  /// or command; empty in the graph space (and then not written).
  std::string move;
  double move_heading_rad = 0.0;  ///< its turn (lowlevel, command) or relative heading.
  double move_distance_m = 0.0;   ///< its distance (after the waypoint cap).
  std::string plan;               ///< planStatusName(), or "teleport".
  bool straight = false;          ///< the straight segment was free.
  ActionOutcome outcome = ActionOutcome::kReached;
  std::string reason;          ///< details of a failure.
  int blocking_object = -1;    ///< object that blocked the plan's straight segment or the body.
  std::string blocking_cause;  ///< why the straight segment failed: collision, step, no-floor.
  std::string localised;       ///< node after the motion.
  bool off_graph = false;
  double localise_distance_m = 0.0;
  int contacts = 0;
  double path_length_m = 0.0;  ///< true distance travelled during the action.
  double sim_time_s = 0.0;
  // With noise on (recorded only then):
  MotionError motion_error;                   ///< actuation + drift error applied to the motion.
  double slip_linear = 1.0;                   ///< physics: achieved / commanded linear velocity.
  double slip_angular = 1.0;                  ///< physics: achieved / commanded angular velocity.
  double localisation_error_m = 0.0;          ///< believed minus true position, after the action.
  double localisation_error_rad = 0.0;        ///< believed minus true heading, after the action.
  std::vector<Eigen::Vector3d> planned_path;  ///< the plan's waypoints (floor points), if any.
};

struct ContinuousMetrics {
  double navigation_error = 0.0;  ///< free-space distance for the body to the goal floor point.
  bool navigation_error_euclidean = false;  ///< no path existed: straight-line distance instead.
  double success = 0.0;
  double spl = 0.0;
  double ndtw = 0.0;
  double trajectory_length = 0.0;  ///< length of the true trajectory.
  int collisions = 0;
  /// Whether the true trajectory came within the success distance of the goal (by straight
  /// line, as VLN-CE), and SDTW (success times nDTW); unset in records of older runs.
  std::optional<double> oracle_success;
  std::optional<double> sdtw;
};

struct EpisodeRecord {
  std::string instr_id;
  std::string scan;
  /// The episode set the episode came from: its file's name without .json, .jsonl and .gz
  /// (val_seen_r2r; a world's set files are named after their sets). Empty in records of older
  /// runs, and then not written.
  std::string split;
  BridgeMode mode = BridgeMode::kTeleport;
  std::string agent;
  std::vector<std::string> reference_path;  ///< the episode's reference viewpoints.
  std::vector<std::string> discrete_path;   ///< localised nodes, start first, one per action.
  std::vector<PoseSample> trajectory;
  std::vector<ActionRecord> actions;
  EpisodeEnd end = EpisodeEnd::kMaxActions;
  std::string error;        ///< set when end is kError.
  std::string stop_reason;  ///< why the agent stopped, when it said (end kStop); else empty.
  int contacts = 0;
  std::vector<ContactRecord> contact_points;  ///< every contact event, in order (physics mode).
  double sim_time_s = 0.0;
  EpisodeMetrics discrete;
  ContinuousMetrics continuous;
  /// The name of the first action outcome other than "reached", "off-graph" for the first
  /// action that ended off the graph, "error" for an episode that failed; empty when none.
  std::string first_failure;
  bool noisy = false;  ///< noise was on: actions carry their noise draws.
  /// The agent's action space (agent::actionSpaceName); "graph" is not written.
  std::string action_space = "graph";
  /// The body fell (docs/eval.md, "Fall and stuck"): an action ended with outcome fell (the
  /// body dropped more than the controller's fall_drop_m below where it was, ungrounded, or
  /// out of the world). Written only when true.
  bool fell = false;
  /// The body was stuck (BridgeConfig::stuck) over the window ending at action stuck_action
  /// (the first such window). Written only when true.
  bool stuck = false;
  int stuck_action = -1;
};

/// Scores `record` as a failed episode (one that ended with EpisodeEnd::kError;
/// docs/metrics.md): every rate and score of both families is set to 0 (success,
/// oracle_success, spl, spl_ref_length, ndtw, sdtw, cls), while the distances (navigation and
/// oracle error, trajectory length), steps and collisions keep what the path and trajectory so
/// far give.
void scoreAsFailure(EpisodeRecord& record);

/// The record as one JSON line (no newline). Non-finite metrics are written as null.
std::string recordToJson(const EpisodeRecord& record);

/// Reads a line written by recordToJson. Throws InputError naming `source` (a file and line)
/// and the field that is missing or malformed. A null metric reads as +infinity (the only
/// non-finite value the metrics take: a goal that cannot be reached).
EpisodeRecord recordFromJson(std::string_view line, const std::string& source);

/// Every record of a file of records (RUN_DIR/episodes.jsonl), in file order; blank lines are
/// skipped. InputError names the file and the line.
std::vector<EpisodeRecord> readRecordFile(const std::string& path);

/// The metrics by their names in the record ("success", "navigation_error", ...), as summaries
/// average them: the boolean navigation_error_euclidean is left out; a non-finite value (null
/// in the record) is +infinity.
std::vector<std::pair<std::string, double>> metricValues(const EpisodeMetrics& discrete);
std::vector<std::pair<std::string, double>> metricValues(const ContinuousMetrics& continuous);

}  // namespace navbridge::bridge
