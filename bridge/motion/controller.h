#pragma once

// The path-following controller of physics mode: turn in place towards the path, then follow it
// with pure pursuit, within the body's velocity and acceleration limits, through Bullet.
//
// A drive ends as: reached (within goal_tolerance_m of the path's end, then braked to rest),
// blocked (touching an obstacle without progress for blocked_time_s), stuck (the physics
// world's stuck detector), fell (fell out of the world, or dropped well below the path),
// timeout (action_timeout_s of simulated time), or numerical-failure.

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bridge/motion/outcome.h"
#include "sim/physics.h"

namespace navbridge::bridge {

struct ControllerConfig {
  double goal_tolerance_m = 0.2;    ///< distance to the path's end that counts as arrived.
  double lookahead_m = 0.5;         ///< pure-pursuit look-ahead along the path.
  double turn_in_place_rad = 0.35;  ///< heading error above which the body turns on the spot.
  double heading_gain_per_s = 4.0;  ///< heading rate command per radian of error.
  double action_timeout_s = 30.0;   ///< least simulated time budget of one action (actionBudgetS).
  double blocked_time_s = 1.0;      ///< contact without progress for this long: blocked.
  double progress_m = 0.05;         ///< what counts as progress towards the goal.
  double fall_drop_m = 0.5;         ///< below the path by more than this: fell.
  sim::PhysicsConfig physics;       ///< the physics world's own settings.
};

/// Loads a controller config (and its `physics:` section) from YAML, strictly.
ControllerConfig loadControllerConfig(const std::string& path);

struct DriveResult {
  ActionOutcome outcome = ActionOutcome::kTimeout;  ///< reached, blocked, stuck, fell, timeout,
                                                    ///< numerical-failure.
  std::string reason;
  int blocking_object = -1;  ///< object of the last contact when blocked or stuck.
};

/// Wheel slip during a drive (bridge/motion/noise.h): the body achieves the commanded linear and
/// angular velocities times these factors, and the controller tracks the path on wheel odometry
/// (which counts the commanded motion), so it ends off the path's end. 1, 1 is no slip.
struct DriveSlip {
  double linear_scale = 1.0;
  double angular_scale = 1.0;
};

/// How much longer than the nominal drive time an action may take before it times out.
inline constexpr double kActionBudgetFactor = 2.0;

/// The simulated time one action may take along `path_W`: action_timeout_s, or, for a body
/// too slow for it, kActionBudgetFactor times the nominal time (path length at the speed limit
/// plus a half turn at the turn-rate limit), whichever is longer.
double actionBudgetS(const ControllerConfig& config, const sim::BodySpec& body,
                     const std::vector<Eigen::Vector3d>& path_W);

/// Drives the body of `world` along `path_W` (floor points, the first near the body). Calls
/// `on_step` after every physics step. Does not reset the world. `slip` null: no slip, the
/// controller tracks the true pose.
DriveResult drivePath(sim::PhysicsWorld& world, const std::vector<Eigen::Vector3d>& path_W,
                      const ControllerConfig& config,
                      const std::function<void(const sim::BodyState&)>& on_step,
                      const DriveSlip* slip = nullptr);

/// The discrete moves of low-level and command agents (docs/eval.md, "Action spaces"), driven
/// through Bullet as velocity commands within the body's limits.
///
/// driveStraight moves the body along its heading by `distance_m` (negative: backward) and
/// holds the heading; it is reached once the travelled distance (by wheel odometry under
/// `slip`) is within kStraightToleranceM of it and the body is at rest. turnInPlace turns it by
/// `angle_rad` (clockwise positive) on the spot, reached within kTurnToleranceRad, at rest.
/// Both end early as drivePath does: blocked (in contact without progress for
/// blocked_time_s), stuck, fell (out of the world, or more than fall_drop_m below the floor
/// the move began on and not grounded), timeout (actionBudgetS of the move) or
/// numerical-failure.
inline constexpr double kStraightToleranceM = 0.01;
inline constexpr double kTurnToleranceRad = 0.01;
DriveResult driveStraight(sim::PhysicsWorld& world, double distance_m,
                          const ControllerConfig& config,
                          const std::function<void(const sim::BodyState&)>& on_step,
                          const DriveSlip* slip = nullptr);
DriveResult turnInPlace(sim::PhysicsWorld& world, double angle_rad, const ControllerConfig& config,
                        const std::function<void(const sim::BodyState&)>& on_step,
                        const DriveSlip* slip = nullptr);

}  // namespace navbridge::bridge
