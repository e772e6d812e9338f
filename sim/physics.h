#pragma once

// Rigid-body dynamics of one robot body driving in a static scene (Bullet, double precision).
//
// Two objects, following the read-only-world / per-episode-state split:
//  * PhysicsScene: the scene as one static Bullet triangle-mesh shape with its bounding-volume
//    hierarchy, built once per scene. It is immutable after construction and shared read-only
//    by any number of PhysicsWorlds, on any threads.
//  * PhysicsWorld: one episode's dynamics (a Bullet world holding the shared scene shape and the
//    body), owned and stepped by one thread at a time. It references its PhysicsScene, which
//    must outlive it.
//
// The body (BodySpec, body frame B as in sim/pose.h) is a dynamic rigid body of the spec's mass:
// a vertical cylinder of the spec's radius spanning, in B, from bodyBottomHeight(spec) (that is
// max_step_height_m) up to height_m: the same shape as the collision queries of sim/collision.h.
// It collides with the scene with Coulomb friction, under gravity, and cannot tip: its rotation
// is locked altogether. The cylinder is symmetric about its axis, so turning does not change
// its collisions; the heading is integrated from the drive's turn rate (exactly, and keeping
// the body's bounding box in Bullet tight).
//
// Ground support (the step-up mechanism): the body does not rest on its bottom face. Every
// step the nine vertical ground probes of groundProbeOffsets() search down from the cylinder's
// bottom, and the highest hit no steeper than max_slope_rad is the support height. While such
// ground lies within PhysicsConfig::ground_snap_m below the body origin (or anywhere above it,
// up to the cylinder's bottom), a stiff ride controller (wheels and suspension) drives the
// origin to that height with a first-order response (time constant ride_time_constant_s,
// rising at most max_ride_speed_mps); otherwise the body is airborne and falls under gravity.
// So a ledge up to max_step_height_m passes under the cylinder and, once a probe is over it,
// lifts the body; a higher one meets the cylinder's side and blocks it. Ground steeper than
// max_slope_rad never supports the body and contacts with steep geometry remove the uphill
// part of the drive, so such slopes block it (a body that only has steep ground under it is
// held where it is and cannot drive uphill); gentler slopes are followed. Where no probe finds
// ground, e.g. over a hole wider than the probe ring, the body falls.
// Why probes and a ride controller rather than a body resting on its bottom face: a resting
// capsule or cylinder cannot tell a 2 cm threshold from a 30 cm ledge (it either rides up any
// edge or snags on every one, and catches on internal triangle edges of the floor), while here
// the step rule is pure geometry, the same one the collision queries use (the cylinder starts at
// max_step_height_m), and the floor never enters the contact solver, so support is smooth and
// deterministic and the contacts left are the ones that matter (walls, furniture, risers).
//
// Driving: the drive's wheel-speed setpoints (forward, lateral for holonomic drives, heading
// rate) follow each step's velocity command, clamped to the spec's velocity limits, by at most
// the spec's acceleration limits per step; a differential drive has no lateral setpoint. While
// supported the body moves horizontally (in W) at the setpoint velocity, the ride controller
// adding the vertical part, and turns at the setpoint rate. Against an obstacle (a contact
// whose normal is steeper than max_slope_rad) it keeps only the part of that velocity along
// the obstacle (sliding, as VLN-CE's ALLOW_SLIDING) or stops (PhysicsConfig::allow_sliding =
// false) while the wheels keep their setpoints (they slip). Airborne, it keeps its velocity.
//
// Determinism: the world is stepped with a fixed time step on one thread, and reset() rebuilds
// all Bullet state from scratch, so the same start pose and command sequence give bit-identical
// states (for the same binary). Allocation: reset() sizes every buffer, including Bullet's
// internal ones (it runs a short warm-up contact and then restores the start state), so step()
// does not allocate; diagnostics() counts Bullet allocations made inside step().
//
// Bullet allocations are routed through a counting allocator (btAlignedAllocSetCustom), set
// once for the process when the first PhysicsScene is built.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/body_spec.h"
#include "sim/pose.h"
#include "sim/scene.h"

namespace navbridge::sim {

/// The static scene for physics, built once and shared read-only.
class PhysicsScene {
 public:
  /// Builds the triangle-mesh shape and its hierarchy from `scene` (copied).
  explicit PhysicsScene(const Scene& scene);
  ~PhysicsScene();
  PhysicsScene(const PhysicsScene&) = delete;
  PhysicsScene& operator=(const PhysicsScene&) = delete;

  std::size_t triangleCount() const;
  /// Scene::triangle_object of triangle `index`.
  int objectIdOfTriangle(int index) const;
  /// The lowest vertex height; a body below it by more than 1 m has fallen out of the world.
  double floorOfWorldZ() const;
  /// Approximate heap memory of the vertex copies, indices and hierarchy, in bytes.
  std::size_t memoryBytes() const;

 private:
  friend class PhysicsWorld;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct PhysicsConfig {
  double dt_s = 1.0 / 120.0;   ///< fixed time step.
  double gravity_mps2 = 9.81;  ///< along -z.
  double friction = 0.5;       ///< Coulomb coefficient between body and scene.
  /// Slide along obstacles (true) or stop at them (false); see the header comment.
  bool allow_sliding = true;
  /// Walkable ground this far below the body origin (or less) supports it; further down the
  /// body is airborne.
  double ground_snap_m = 0.03;
  /// Time constant of the ride controller that settles the body origin on its support.
  double ride_time_constant_s = 0.025;
  /// The fastest the ride controller lifts the body (stepping up a ledge), in m/s.
  double max_ride_speed_mps = 1.5;
  /// Stuck: motion commanded (|horizontal command| >= stuck_min_command_mps) for stuck_time_s
  /// without moving stuck_distance_m from where the body was when the wait began.
  double stuck_time_s = 2.0;
  double stuck_distance_m = 0.02;
  double stuck_min_command_mps = 0.01;
  /// Contact events kept per episode; later ones are counted as dropped.
  std::size_t max_contact_events = 4096;
  /// A manifold point this close (or penetrating) counts as touching.
  double touch_distance_m = 1e-3;
};

/// A velocity command for the body.
struct VelocityCommand {
  double forward_mps = 0.0;  ///< along the heading.
  double lateral_mps = 0.0;  ///< to the right of the heading; holonomic drives only.
  /// Rate of change of the heading: positive turns clockwise seen from above (navbridge
  /// heading convention, sim/core/angles.h).
  double heading_rate_radps = 0.0;
};

/// The body began touching a scene object (one event per object per contact episode: sliding
/// along the same object does not repeat it).
struct ContactEvent {
  double time_s = 0.0;  ///< simulation time at the end of the step it began in.
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< contact point on the scene.
  Eigen::Vector3d n_W = Eigen::Vector3d::Zero();  ///< unit normal from the scene to the body.
  int object_id = -1;       ///< Scene::triangle_object of the contacted triangle.
  int triangle_index = -1;  ///< the contacted triangle, -1 when Bullet did not report it.
  double impulse_Ns = 0.0;  ///< normal impulse on the body in that step.
};

/// Outcome of one step; [[nodiscard]]: record it.
enum class StepStatus {
  kOk,
  kStuck,             ///< see PhysicsConfig::stuck_time_s; clears once the body moves.
  kOutOfWorld,        ///< fell more than 1 m below the lowest scene vertex.
  kNumericalFailure,  ///< a non-finite state; the episode has failed and stepping stops.
};

/// "ok", "stuck", "out_of_world" or "numerical_failure".
const char* stepStatusName(StepStatus status);

struct BodyState {
  double time_s = 0.0;
  std::uint64_t step_count = 0;
  PlanarPose pose;  ///< of the body origin.
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_W_mps = Eigen::Vector3d::Zero();  ///< linear velocity.
  double heading_rate_radps = 0.0;                    ///< clockwise positive.
  bool grounded = false;         ///< walkable ground within ground_snap_m supports the body.
  bool on_steep_ground = false;  ///< only ground steeper than max_slope is under the body.
  bool in_contact = false;       ///< touching scene geometry at the end of the step.
  bool stuck = false;
  double support_z_m = 0.0;  ///< the support height when grounded.
};

struct PhysicsDiagnostics {
  std::uint64_t steps = 0;                       ///< since reset().
  std::uint64_t contact_events_dropped = 0;      ///< beyond max_contact_events.
  std::uint64_t bullet_allocations_in_step = 0;  ///< Bullet heap allocations inside step().
};

/// Result of PhysicsWorld::contactTest().
struct BulletContactTest {
  bool colliding = false;
  double penetration_m = 0.0;  ///< deepest penetration found.
  int triangle_index = -1;     ///< of the deepest point, when reported.
  int object_id = -1;
};

class PhysicsWorld {
 public:
  /// A world for `body` in `scene` (which must outlive it), reset to the origin.
  PhysicsWorld(const PhysicsScene& scene, const BodySpec& body, const PhysicsConfig& config = {});
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  /// Starts an episode: the body at rest at `start` (its origin at start's position), time 0,
  /// no events. Put start.z_m on the floor (e.g. CollisionWorld::supportBelow) or the body
  /// settles or falls there.
  void reset(const PlanarPose& start);

  /// Advances one fixed time step under `command`. Aborts on a non-finite command, or a lateral
  /// command for a differential drive (programmer errors).
  [[nodiscard]] StepStatus step(const VelocityCommand& command);

  const BodyState& state() const;
  /// Contact events since reset(), in order.
  const std::vector<ContactEvent>& contactEvents() const;
  const PhysicsDiagnostics& diagnostics() const;
  const BodySpec& body() const;
  const PhysicsConfig& config() const;

  /// Bullet's discrete contact test (btCollisionWorld::contactTest) of the body's collision
  /// shape placed at X_WB against the scene; the simulated body is neither moved nor tested.
  /// Colliding means a contact point with negative distance (penetration).
  BulletContactTest contactTest(const Eigen::Isometry3d& X_WB);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace navbridge::sim
