#pragma once

// The bridge: runs one episode of a graph agent with a body, in one of three modes.
//
//   teleport   choosing a candidate jumps to that node (GraphSim, Matterport3D behaviour);
//   kinematic  the body follows the planned, collision-checked path exactly, no dynamics;
//   physics    a controller drives the Bullet body along the plan (contacts, slip, falls).
//
// At each step the agent sees the node the body is localised on and that node's neighbours,
// with headings, elevations and distances relative to the body's TRUE pose. A chosen candidate
// is planned for (bridge/motion/planner.h), executed, and the body localised again
// (bridge/motion/localiser.h). Everything that happens is recorded in an EpisodeRecord; failures
// are outcomes, never exceptions, and never end a run.
//
// Thread safety: an EmbodiedWorld is shared read-only by all threads (its plan cache is
// internally synchronised); each thread uses its own EpisodeRunner.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "agent/agent.h"
#include "agent/geodesic_view.h"
#include "bridge/episode/record.h"
#include "bridge/graph/episodes.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/metrics/metrics.h"
#include "bridge/motion/controller.h"
#include "bridge/motion/noise.h"
#include "bridge/motion/planner.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/physics.h"

namespace navbridge::sim {
struct ViewImage;  // sim/render/render.h
}

namespace navbridge::bridge {

class ObservationRendering;  // bridge/episode/observations.h
class FeatureLookup;         // bridge/episode/observations.h
class Localiser;             // bridge/motion/localiser.h
class ViewObserver;

/// Where an agent's candidates are measured from (docs/eval.md, "Candidates"): the body's
/// horizontal position at the height of the graph's camera at its node (the default; on the
/// node it is the node's camera, so a body's candidates are teleport's), or the body's own camera
/// (camera_height above its floor point; how MARVAL checkpoints written before this rule existed
/// were trained, and what they are run with).
enum class CandidateOrigin { kGraphCamera, kBodyCamera };

/// "graph-camera" or "body-camera"; throws InputError(source, "candidates", ...) otherwise.
CandidateOrigin parseCandidateOrigin(const std::string& name, const std::string& source);

/// The point candidates are measured from, by `rule`, for a body with floor point p_W_floor,
/// localised on `node`, whose camera is camera_height_m above its floor point.
Eigen::Vector3d candidateOrigin(const NavGraph& g, int node, const Eigen::Vector3d& p_W_floor,
                                double camera_height_m, CandidateOrigin rule);

/// When an episode counts as stuck (docs/eval.md, "Fall and stuck"; VLN-PE's rule): over some
/// window of `window_actions` consecutive actions the body moved less than `distance_m` and
/// turned less than `angle_rad` (between the poses at the window's ends).
struct StuckConfig {
  int window_actions = 10;  ///< >= 1.
  double distance_m = 0.2;
  double angle_rad = 0.2617993877991494;  ///< 15 degrees.
};

struct BridgeConfig {
  BridgeMode mode = BridgeMode::kPhysics;
  CandidateOrigin candidates = CandidateOrigin::kGraphCamera;
  double localise_radius_m = 1.0;
  int max_actions = 30;           ///< agent actions per episode before it is stopped.
  double record_period_s = 0.25;  ///< trajectory samples every this much simulated time.
  double success_distance_m = 3.0;
  double ndtw_resample_m = 0.25;  ///< continuous nDTW: both paths resampled this densely.
  PlannerConfig planner;
  ControllerConfig controller;
  NoiseConfig noise;  ///< off by default; ignored in teleport mode (bridge/motion/noise.h).
  /// Agents off the graph (agent::ActionSpace other than kGraph), docs/eval.md:
  int max_moves = 500;  ///< their actions per episode before they are stopped (VLN-CE's 500).
  /// Discrete moves in teleport and kinematic mode slide along what they hit (VLN-CE's
  /// allow_sliding); off: a move that hits something does not happen. Physics mode slides as
  /// its controller's physics.allow_sliding says.
  bool sliding = true;
  double waypoint_max_m = 3.0;  ///< waypoint distances are capped at this, > 0.
  StuckConfig stuck;            ///< every action space.
  /// Rendered views in the observations (bridge/episode/observations.h); null: rendering off.
  std::shared_ptr<const ObservationRendering> rendering;
  /// Features looked up by the localised node instead (--observations lookup); null: off. At
  /// most one of rendering and lookup is set. The runner's constructor throws InputError when
  /// the file lacks an included node of the world's graph.
  std::shared_ptr<const FeatureLookup> lookup;
  /// The egocentric view at the body's true camera (agent::Observation::image) in every
  /// observation: the sim::RenderChannel bits (kRgb, kDepth) to render, 0 for none (the
  /// default). Rendered only with `rendering` set; what an external agent asked for in its
  /// hello ("images", docs/agent-protocol.md).
  unsigned image_channels = 0;
};

/// The read-only world an episode runs in. `collision` and `physics` may be null in teleport
/// mode; kinematic needs `collision`, physics needs both.
struct EmbodiedWorld {
  std::string name;
  const NavGraph* graph = nullptr;
  const sim::CollisionWorld* collision = nullptr;
  const sim::PhysicsScene* physics = nullptr;
  sim::BodySpec body;
  std::shared_ptr<PlanCache> plan_cache = std::make_shared<PlanCache>();
};

/// The longest move of one command action (agent::ActionSpace::kCommand), metres.
inline constexpr double kMaxCommandDistanceM = 100.0;

/// What one step() did.
struct StepResult {
  bool done = false;  ///< the episode has ended; record() is final.
  /// The executed action's record (outcome, reason, plan, contacts, where the body was
  /// localised), or null when the action ended the episode without moving (STOP, an invalid
  /// candidate) or came after the end. Valid until the next step() or reset().
  const ActionRecord* action = nullptr;
  PoseSample pose;  ///< the body's true pose after the step.
  /// What the agent sees next; null once done.
  const agent::Observation* observation = nullptr;
};

/// Runs episodes one at a time, step by step: reset() places the body and gives the first
/// observation, step(action) executes one action and gives the next, until the episode ends
/// (STOP, max_actions, a fall or an invalid action). run() is that loop with an agent::Agent.
class EpisodeRunner {
 public:
  EpisodeRunner(const EmbodiedWorld& world, BridgeConfig config);
  ~EpisodeRunner();
  EpisodeRunner(const EpisodeRunner&) = delete;
  EpisodeRunner& operator=(const EpisodeRunner&) = delete;

  /// Runs `episode` with `agent` (reset here). `seed` seeds every random draw of the episode.
  EpisodeRecord run(const Episode& episode, agent::Agent& agent, std::uint64_t seed);

  /// Starts `episode` (front of its path = start, back = goal), ending any episode in progress
  /// without a record. `seed` seeds every draw, as in run(). Returns the first observation
  /// (valid until the next step() or reset()); done() may already hold (max_actions 0).
  const agent::Observation& reset(const Episode& episode, std::uint64_t seed,
                                  const std::string& agent_name);
  /// The same for an agent acting in `space` (agent::Agent::actionSpace): its actions are
  /// executed as that space's moves. Spaces other than graph need a scene (world collision).
  const agent::Observation& reset(const Episode& episode, std::uint64_t seed,
                                  const std::string& agent_name, agent::ActionSpace space);
  /// Executes `action` (a candidate of observation(), or STOP; or a move of the episode's action
  /// space). An action after the end does nothing and returns done.
  StepResult step(const agent::Action& action);

  /// Ends `episode` with EpisodeEnd::kError and `message`, for an exception that escaped the
  /// agent or the bridge, and returns its record scored as a failure (scoreAsFailure): the
  /// paths, trajectory and contacts so far, the distances from the body's last true pose. When
  /// `episode` is not in progress (the agent could not be made, or reset() failed) it is started
  /// first, so that the distances are from the start pose. Throws what reset() throws.
  EpisodeRecord abort(const Episode& episode, std::uint64_t seed, const std::string& agent_name,
                      const std::string& message);

  /// Whether the episode has ended (true before the first reset()).
  bool done() const { return done_; }
  /// What the agent sees now (the last observation before the end).
  const agent::Observation& observation() const { return obs_; }
  /// What an agent is told at the start of the episode (agent::Agent::reset).
  const agent::EpisodeStart& start() const { return start_; }
  /// The body's true pose now.
  PoseSample pose() const;
  /// The episode's record; complete once done().
  const EpisodeRecord& record() const { return out_; }

  const BridgeConfig& config() const { return config_; }
  /// The action space of the episode in progress (graph before the first reset()).
  agent::ActionSpace actionSpace() const { return space_; }

 private:
  struct State;
  class Geodesic;
  /// The observation of step `step` from the current pose, into obs_.
  void observe(int step);
  /// Ends the episode with `end`: the last pose sample, the paths and the metrics.
  void finish(EpisodeEnd end);
  void executeTeleport(State& s, int target, ActionRecord& rec);
  void executeKinematic(State& s, int target, ActionRecord& rec);
  void executePhysics(State& s, int target, ActionRecord& rec);
  // The body's part of kinematic and physics moves along a plan (path in the believed frame).
  void followPlanKinematic(State& s, PlanResult plan, ActionRecord& rec);
  void drivePlanPhysics(State& s, std::vector<Eigen::Vector3d> path, ActionRecord& rec);
  // Actions off the graph (bridge/episode/runner_moves_space.cpp). executeSpaceAction returns
  // an error message for an action that is not valid in the space (then nothing moved).
  std::string executeSpaceAction(State& s, const agent::Action& action, ActionRecord& rec);
  void executeTurn(State& s, double angle_rad, ActionRecord& rec);
  void executeStraight(State& s, double distance_m, ActionRecord& rec);
  void executeWaypoint(State& s, const Eigen::Vector3d& to, ActionRecord& rec);
  // Where a discrete straight move of teleport and kinematic mode ends: walked on the surface,
  // checked for collision, slid along what it hits when sliding is on (points of the motion,
  // the start first). Sets rec's outcome and counts the collision.
  std::vector<Eigen::Vector3d> discreteStraight(State& s, double distance_m, ActionRecord& rec);
  // One physics turn (distance 0) or straight move (turn 0), its contacts and outcome in rec.
  void physicsPrimitive(State& s, ActionRecord& rec, double turn_rad, double distance_m,
                        const DriveSlip* slip);
  // Whether the body's metrics and observations use the scene (embodied modes, and every mode
  // for actions off the graph).
  bool onSurface() const;
  int maxActions() const;  // max_actions on the graph, else max_moves
  Eigen::Vector3d goalPoint() const;
  // The slip of one physics drive (noise on), recorded in rec.
  void drawDriveSlip(State& s, ActionRecord& rec, DriveSlip& slip);
  PlanResult planTo(State& s, int target);
  // A failed plan from an arrival pose near s.node, again by the node: the leg there, then the
  // edge's plan; nullopt when either fails.
  std::optional<PlanResult> planViaNode(State& s, const Eigen::Vector3d& from, int target);
  /// Plans an action and records the plan in `rec`; nullopt (outcome recorded) without a plan.
  std::optional<PlanResult> planAction(State& s, int target, ActionRecord& rec);
  void record(State& s, bool force);
  bool noisy() const;
  /// The believed pose from the true one (a fresh localisation error when that noise is on).
  void relocalise(State& s, ActionRecord* rec);
  /// Moves the body from its pose straight towards `to` on the walking surface (top `top`),
  /// stopping at the last free sample; returns whether it got there.
  bool walkClamped(State& s, const Eigen::Vector3d& to, double top, int* object);
  /// The planned path (believed frame) as the body really executes it: moved rigidly to the
  /// true pose and bent by the motion error.
  std::vector<Eigen::Vector3d> executedPath(const State& s,
                                            const std::vector<Eigen::Vector3d>& path,
                                            const MotionError& e) const;
  MotionError drawMotionError(State& s, const std::vector<Eigen::Vector3d>& path);
  void computeContinuous(const Episode& episode, State& s, EpisodeRecord& out);

  const EmbodiedWorld& world_;
  BridgeConfig config_;
  std::unique_ptr<Planner> planner_;
  std::unique_ptr<sim::PhysicsWorld> physics_;
  std::unique_ptr<ViewObserver> view_observer_;  // null when config_.rendering is
  std::unique_ptr<sim::ViewImage> image_view_;   // the egocentric view, reused every step
  std::unique_ptr<Localiser> localiser_;
  std::unique_ptr<Geodesic> geodesic_;  // the episode's goal; null without a scene

  // The episode in progress.
  std::unique_ptr<State> state_;
  Episode episode_;
  std::vector<int> reference_;  // the reference path's nodes
  std::vector<int> discrete_;   // the nodes the body was localised on, start first
  int step_ = 0;
  bool done_ = true;
  agent::ActionSpace space_ = agent::ActionSpace::kGraph;
  agent::EpisodeStart start_;
  agent::Observation obs_;
  EpisodeRecord out_;
};

/// Fills `obs` with the candidates of `node` (its neighbours, in the graph's order) seen from a
/// camera at `p_W_camera` with heading `heading_rad` and elevation 0: angles from the camera to
/// each neighbour's camera centre and their direction bins; sets step, viewpoint and heading.
/// Reuses the storage of `obs`. (What the runner gives agents; MARVAL's trainer uses it too.)
void observeCandidates(const NavGraph& g, int node, const Eigen::Vector3d& p_W_camera,
                       double heading_rad, int step, agent::Observation& obs);

/// The record of an episode that failed with `message` before the bridge could place the body
/// (EpisodeRunner::abort failed too): end error, the start node as its path, scored as a
/// failure with the distances from the start node on `g` (for both families, as in teleport
/// mode without a scene); infinite (null) when the episode's nodes are not on `g`.
EpisodeRecord errorRecordAtStart(const NavGraph& g, const Episode& episode, BridgeMode mode,
                                 const std::string& agent_name, const std::string& message);

/// A per-episode seed from the run seed and the instruction id (FNV-1a of the id, mixed).
std::uint64_t episodeSeed(std::uint64_t run_seed, const std::string& instr_id);

}  // namespace navbridge::bridge
