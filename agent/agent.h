#pragma once

// The agent API: what an agent sees at each step and what it answers.
//
// An agent acts on the navigation graph as in Matterport3D: at every step it receives the
// candidates (adjacent viewpoints it may move to, each with its direction relative to the
// agent's true heading) and answers with one of them or STOP. The bridge decides what a move
// means (teleport, kinematic or physics execution); the agent never needs to know.
//
// Angles follow navbridge's conventions (sim/core/angles.h): headings from +y, clockwise positive;
// relative headings in (-pi, pi], positive to the right.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace navbridge::agent {

class GeodesicView;  // agent/geodesic_view.h

/// What an agent answers with (docs/eval.md, "Action spaces"). The bridge executes every space
/// with the same body, in the run's mode.
///
///   graph     "go to candidate k" or STOP (Matterport3D; the default);
///   lowlevel  FORWARD, TURN_LEFT, TURN_RIGHT or STOP (VLN-CE), by the body's forward step and
///             turn angle (sim::BodySpec::forward_step_m, turn_angle_rad);
///   waypoint  a goal at a relative heading and distance (capped by the bridge), or STOP;
///   command   turn by an angle, then move forward (or backward, negative) by a distance, any
///             amounts (mid-level commands of VLM agents: "move forward 75 cm"), or STOP.
enum class ActionSpace { kGraph, kLowLevel, kWaypoint, kCommand };

/// "graph", "lowlevel", "waypoint", "command".
inline const char* actionSpaceName(ActionSpace space) {
  switch (space) {
    case ActionSpace::kGraph:
      return "graph";
    case ActionSpace::kLowLevel:
      return "lowlevel";
    case ActionSpace::kWaypoint:
      return "waypoint";
    case ActionSpace::kCommand:
      return "command";
  }
  return "graph";
}

/// The moves of the lowlevel space (kStop is Action::stop).
enum class LowLevelMove { kForward, kTurnLeft, kTurnRight };

/// One action candidate: an adjacent viewpoint, relative to the agent's current pose.
struct Candidate {
  std::string viewpoint_id;
  double rel_heading_rad = 0.0;    ///< horizontal angle from the agent's heading, right positive.
  double rel_elevation_rad = 0.0;  ///< elevation of the target minus the camera elevation.
  double distance_m = 0.0;         ///< 3-D distance from the camera to the target's camera.
  double heading_rad = 0.0;        ///< absolute heading of the target, [0, 2*pi).
  double elevation_rad = 0.0;      ///< absolute elevation of the target.
  int direction_bin = 0;           ///< heading_rad, elevation_rad snapped (agent/directions.h).
  int rel_direction_bin = 0;       ///< rel_heading_rad, rel_elevation_rad snapped.
  /// Features of the rendered view towards the target; empty when rendering is off.
  std::vector<float> feature = {};
};

/// One of the 36 discretised views of the panorama at the agent's true pose (rendering on).
struct View {
  int view_index = 0;              ///< 12 * elevation level + heading step (docs/rendering.md).
  double heading_rad = 0.0;        ///< absolute, [0, 2*pi): view_index % 12 * 30 degrees.
  double elevation_rad = 0.0;      ///< -30, 0 or +30 degrees.
  double rel_heading_rad = 0.0;    ///< from the agent's heading, (-pi, pi], right positive.
  double rel_elevation_rad = 0.0;  ///< elevation minus the agent's camera elevation.
  int direction_bin = 0;
  int rel_direction_bin = 0;
  std::vector<float> feature;  ///< the feature extractor's output.
};

/// What the agent is told when an episode starts.
struct EpisodeStart {
  std::string instr_id;  ///< "<path_id>_<k>" for R2R, the instruction id for RxR.
  std::string scan_id;
  std::string instruction;
  std::string start_viewpoint_id;
  double heading_rad = 0.0;
  std::uint64_t seed = 0;  ///< derived from (run seed, episode id); agents that draw use it.
  /// The parameters of the agent's action space (ActionSpace), from the body and the run.
  double forward_step_m = 0.25;                ///< lowlevel FORWARD.
  double turn_angle_rad = 0.2617993877991494;  ///< lowlevel TURN_LEFT / TURN_RIGHT (15 degrees).
  double waypoint_max_m = 3.0;                 ///< waypoint distances are capped at this.
  double success_distance_m = 3.0;             ///< the run's success radius around the goal.
};

/// A floor pose: floor point (m, Matterport3D frame) and heading (rad, from +y, clockwise).
struct FloorPose {
  double x_m = 0.0, y_m = 0.0, z_m = 0.0, heading_rad = 0.0;
};

/// What became of the agent's last action, as the bridge recorded it (docs/eval.md).
struct ActionFeedback {
  std::string target;      ///< the viewpoint the agent chose.
  std::string outcome;     ///< reached, blocked, no-plan, stuck, fell, timeout, ... (enum name).
  std::string reason;      ///< why, when not reached; empty otherwise.
  bool off_graph = false;  ///< the body was localised farther than the off-graph distance.
  int contacts = 0;        ///< contact events during the action (physics mode).
  /// The body's true pose after the action: floor point (m, Matterport3D frame) and heading.
  double x_m = 0.0, y_m = 0.0, z_m = 0.0, heading_rad = 0.0;
  /// The pose the bridge believes after the action (its localisation estimate, which the
  /// candidates are measured from), only when the noise profile lets the agent see it
  /// (localisation.agent_sees_belief, bridge/motion/noise.h) in kinematic and physics mode;
  /// none otherwise.
  std::optional<FloorPose> believed = std::nullopt;
};

/// One egocentric view: what the body's camera sees at its true pose (true heading, the
/// camera's elevation), rendered only for agents that ask for it (an external agent's
/// "images", docs/agent-protocol.md) in a run that renders. Empty (width 0) otherwise.
struct EgocentricImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  ///< height x width x 3, row-major, top row first; or empty.
  std::vector<float> depth_m;     ///< height x width, z-depth in metres (0: no hit); or empty.
};

/// What the agent sees at each step.
struct Observation {
  int step = 0;                        ///< actions taken so far in the episode.
  std::optional<ActionFeedback> last;  ///< the last action's outcome; none at step 0.
  std::string viewpoint_id;            ///< the node the agent is localised on.
  double heading_rad = 0.0;            ///< true heading, [0, 2*pi).
  double elevation_rad = 0.0;
  std::vector<Candidate> candidates;  ///< adjacent viewpoints (the current node is not listed).
  /// The 36 views, views[view_index]; empty when the run has no observations (--observations
  /// none).
  std::vector<View> views;
  /// Where views[].feature and candidates[].feature come from: "rendered" (at the true camera
  /// pose), "lookup" (a feature file, by the localised node) or empty (none).
  std::string features_source = {};
  /// The body is localised farther than the off-graph distance from `viewpoint_id` (after the
  /// last action; false at step 0): lookup features are the node's, not what the body sees.
  bool off_graph = false;
  /// The body's floor point as the bridge believes it (m, Matterport3D frame; the true one
  /// without localisation noise), for agents that act off the graph.
  double x_m = 0.0, y_m = 0.0, z_m = 0.0;
  /// Privileged: shortest walkable paths for the body to the episode's goal. Set by the bridge
  /// for every episode with a scene (else null); for oracles and experts only, never for agents
  /// that are evaluated. Valid until the next observation.
  const GeodesicView* geodesic = nullptr;
  /// The egocentric view at the true camera pose, when asked for (BridgeConfig::image_channels).
  EgocentricImage image = {};
};

/// The agent's answer: move to candidates[candidate], or stop (graph space); or a move of the
/// agent's other space (Agent::actionSpace): the fields below `reason`.
struct Action {
  bool stop = true;
  int candidate = -1;
  std::string reason = {};  ///< why an agent stops early (recorded as stop_reason); optional.
  /// lowlevel: which move.
  LowLevelMove move = LowLevelMove::kForward;
  /// waypoint: the goal's heading relative to the body's, (-pi, pi], right positive.
  /// command: the turn before moving, radians, right (clockwise) positive.
  double heading_rad = 0.0;
  /// waypoint: the goal's distance (>= 0; the bridge caps it). command: the distance moved
  /// after the turn, forward positive, backward negative.
  double distance_m = 0.0;

  static Action Stop() { return {}; }
  static Action Stop(std::string why) { return {true, -1, std::move(why)}; }
  static Action MoveTo(int k) { return {false, k}; }
  static Action Forward() { return Low(LowLevelMove::kForward); }
  static Action TurnLeft() { return Low(LowLevelMove::kTurnLeft); }
  static Action TurnRight() { return Low(LowLevelMove::kTurnRight); }
  static Action Waypoint(double rel_heading_rad, double distance_m) {
    Action a{false};
    a.heading_rad = rel_heading_rad;
    a.distance_m = distance_m;
    return a;
  }
  static Action Command(double turn_rad, double distance_m) {
    return Waypoint(turn_rad, distance_m);
  }

 private:
  static Action Low(LowLevelMove m) {
    Action a{false};
    a.move = m;
    return a;
  }
};

/// An agent. Not required to be thread-safe: the runner uses one instance per worker.
class Agent {
 public:
  virtual ~Agent() = default;
  /// A short name for records ("replay", "random", ...).
  virtual std::string name() const = 0;
  /// Starts an episode.
  virtual void reset(const EpisodeStart& start) = 0;
  /// Chooses the next action.
  virtual Action act(const Observation& obs) = 0;
  /// The space its actions are in; fixed for the agent's life.
  virtual ActionSpace actionSpace() const { return ActionSpace::kGraph; }
};

}  // namespace navbridge::agent
