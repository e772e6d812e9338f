#pragma once

// Collision-aware path planning for a robot body between two floor points (OMPL + FCL).
//
// Approach (docs/planning.md): the body walks on the scene's surface, so a plan is a polyline of
// floor points in W whose heights come from the walking surface under (x, y). The planner works
// in (x, y): the walking surface at (x, y) is the highest walkable support (sim::CollisionWorld::
// supportBelow, the probes physics uses) no higher than `surface_top_z`, a height just above the
// higher of the start and goal floors. A state is valid when there is such support and the
// body's query cylinder standing on it is free; a motion is valid when, sampled every
// `resolution_m`, the support changes by at most the body's step height between samples and the
// body is free all along (continuous sweeps over level runs). So stairs are planned on their
// treads, ledges higher than the body can climb block, and overhangs at head height block tall
// bodies. The straight segment is tried first; only when it fails does OMPL plan.
//
// Outcomes are values (PlanStatus), never exceptions. Determinism: every random draw of a query
// comes from its `seed` (a seeded state sampler and seeded planner generators), so the same
// query gives the same plan on any thread. Thread safety: a Planner is immutable after
// construction and plan() is const; many threads may plan with one Planner concurrently.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "sim/body_spec.h"
#include "sim/collision.h"

namespace navbridge::bridge {

/// The OMPL planner of a query.
enum class PlannerAlgorithm { kRrtConnect, kPrmStar, kBitStar };

/// rrtconnect, prmstar, bitstar (the names in planner settings files).
const char* plannerAlgorithmName(PlannerAlgorithm algorithm);

/// Settings of the planner (configs/planner/*.yaml).
struct PlannerConfig {
  PlannerAlgorithm algorithm = PlannerAlgorithm::kRrtConnect;
  int max_iterations = 1000;  ///< OMPL planner iterations per query.
  /// Wall-clock guard on top of the iteration budget; set well above what the iterations take.
  /// A query it ends before the budget is spent throws std::runtime_error (never a no-plan).
  double max_time_s = 5.0;
  double resolution_m = 0.1;     ///< spacing of surface samples along motions.
  double bounds_margin_m = 6.0;  ///< sampling box: start/goal box grown by this margin.
  double goal_snap_m = 0.6;      ///< a goal may move up to this far horizontally to free space.
  /// A start touching the scene (a body resting against furniture) may move this far to free
  /// space first.
  double start_snap_m = 0.15;
};

/// Loads a planner config from YAML, strictly (unknown keys and bad values are InputErrors).
PlannerConfig loadPlannerConfig(const std::string& path);

enum class PlanStatus { kPlanned, kNoPlan, kStartInCollision, kGoalInCollision };

/// A short name for records: "planned", "no-plan", "start-in-collision", "goal-in-collision".
const char* planStatusName(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPlan;
  std::string reason;                   ///< why, when not planned.
  std::vector<Eigen::Vector3d> path_W;  ///< floor points from start to goal (planned only).
  double length_m = 0.0;                ///< 3-D length of path_W.
  bool straight = false;                ///< the straight segment was free (no OMPL).
  int blocking_object = -1;             ///< object id that blocked the straight segment.
  std::string blocking_cause;           ///< "collision", "step", "no-floor" for the straight try.
};

/// What blocked a straight walk along the surface, if anything.
struct SurfaceWalk {
  bool ok = true;
  std::string cause;                      ///< "collision", "step", "no-floor".
  int object_id = -1;                     ///< the colliding object, when known.
  std::vector<Eigen::Vector3d> points_W;  ///< surface samples (start included): all of them, or
                                          ///< up to the missing floor or the step.
};

class Planner {
 public:
  /// `world` must outlive the planner; `body` is copied (so a temporary spec is fine).
  Planner(const sim::CollisionWorld& world, const sim::BodySpec& body, PlannerConfig config = {});
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  /// Plans from the floor point p_W_start to the floor point p_W_goal (the z of each is used to
  /// find the surface the body stands on; a goal's floor point may be a few centimetres off the
  /// mesh, as Matterport3D heights are estimates).
  PlanResult plan(const Eigen::Vector3d& p_W_start, const Eigen::Vector3d& p_W_goal,
                  std::uint64_t seed) const;

  /// Walks the straight segment between two floor points on the walking surface whose top is
  /// `surface_top_z`, checking steps and collisions (the straight-line test of plan()).
  SurfaceWalk walkStraight(const Eigen::Vector3d& p_W_from, const Eigen::Vector3d& p_W_to,
                           double surface_top_z) const;

  /// The walking-surface floor point under (x, y) no higher than surface_top_z, if any.
  std::optional<Eigen::Vector3d> surfacePoint(double x, double y, double surface_top_z) const;

  /// The surface top used for a query between floors at heights z_a and z_b.
  double surfaceTop(double z_a, double z_b) const;

  const sim::BodySpec& body() const { return body_; }
  const PlannerConfig& config() const { return config_; }

 private:
  const sim::CollisionWorld& world_;
  const sim::BodySpec body_;
  PlannerConfig config_;
};

/// Plans cached per (from-node, to-node) for one world and body, for motions that start on a
/// node. Thread-safe.
class PlanCache {
 public:
  /// The cached plan, if any.
  std::optional<PlanResult> find(int from, int to) const;
  void store(int from, int to, const PlanResult& plan);
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::unordered_map<std::uint64_t, PlanResult> plans_;
};

}  // namespace navbridge::bridge
