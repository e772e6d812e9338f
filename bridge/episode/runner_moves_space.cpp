#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "bridge/episode/runner.h"
#include "bridge/episode/runner_state.h"
#include "sim/core/angles.h"
#include "sim/pose.h"

// How the runner executes the actions of agents off the graph (agent::ActionSpace lowlevel,
// waypoint, command): turns, straight moves and waypoints, in teleport, kinematic and physics
// mode (docs/eval.md, "Action spaces").

namespace navbridge::bridge {
namespace {

// What stopped a walk on the surface.
struct WalkStop {
  bool free = true;       // got there
  bool collided = false;  // a collision stopped it (not a step or a missing floor)
  int object_id = -1;
};

// Walks the body from p (heading h) straight towards `to` on the walking surface under `top`,
// in samples of `res`; p is left at the last free point, found to within 1 cm by bisection
// when something stops the walk.
WalkStop walkSurface(const Planner& planner, const sim::CollisionWorld& collision,
                     const sim::BodySpec& body, double h, double top, double res,
                     const Eigen::Vector3d& to, Eigen::Vector3d& p) {
  WalkStop out;
  // Whether the body stands free at (x, y) reached from `from`; its floor point in q.
  auto standsAt = [&](const Eigen::Vector2d& xy, const Eigen::Vector3d& from, Eigen::Vector3d& q,
                      WalkStop& why) {
    const auto f = planner.surfacePoint(xy.x(), xy.y(), top);
    if (!f || std::abs(f->z() - from.z()) > body.max_step_height_m) {
      why.collided = false;
      return false;
    }
    const sim::CollisionCheck c =
        collision.check(body, sim::toIsometry(sim::PlanarPose{f->x(), f->y(), f->z(), h}));
    if (c.colliding) {
      why.collided = true;
      why.object_id = c.object_id;
      return false;
    }
    q = *f;
    return true;
  };
  const Eigen::Vector2d d = (to - p).head<2>();
  const double len = d.norm();
  if (len <= 0.0) return out;
  const int n = std::max(1, static_cast<int>(std::ceil(len / res)));
  const Eigen::Vector2d start = p.head<2>();
  for (int i = 1; i <= n; ++i) {
    const Eigen::Vector2d xy = start + d * (static_cast<double>(i) / n);
    Eigen::Vector3d q;
    if (standsAt(xy, p, q, out)) {
      p = q;
      continue;
    }
    out.free = false;
    // Bisect between the last free point and the blocked sample.
    Eigen::Vector2d lo = p.head<2>();
    Eigen::Vector2d hi = xy;
    while ((hi - lo).norm() > 0.01) {
      const Eigen::Vector2d mid = 0.5 * (lo + hi);
      WalkStop ignored;
      if (standsAt(mid, p, q, ignored)) {
        p = q;
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return out;
  }
  return out;
}

// The floor point at (x, y) of `to` that the body would walk onto from `from`: the surface
// followed along the straight line in samples of `res`, each no higher than a step above the
// last, so a waypoint up or down a staircase lands on its treads, never on a table top or on
// the storey above. The last found support when the line leaves the floor.
Eigen::Vector3d followSurface(const Planner& planner, const Eigen::Vector3d& from,
                              const Eigen::Vector3d& to, double res) {
  const Eigen::Vector2d d = (to - from).head<2>();
  const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / res)));
  double z = from.z();
  for (int i = 1; i <= n; ++i) {
    const Eigen::Vector2d xy = from.head<2>() + d * (static_cast<double>(i) / n);
    if (const auto f = planner.surfacePoint(xy.x(), xy.y(), planner.surfaceTop(z, z))) z = f->z();
  }
  return {to.x(), to.y(), z};
}

}  // namespace

std::string EpisodeRunner::executeSpaceAction(State& s, const agent::Action& a, ActionRecord& rec) {
  const sim::BodySpec& body = world_.body;
  const bool finite = std::isfinite(a.heading_rad) && std::isfinite(a.distance_m);
  switch (space_) {
    case agent::ActionSpace::kGraph:
      break;
    case agent::ActionSpace::kLowLevel:
      switch (a.move) {
        case agent::LowLevelMove::kForward:
          rec.move = "forward";
          rec.move_distance_m = body.forward_step_m;
          executeStraight(s, body.forward_step_m, rec);
          return "";
        case agent::LowLevelMove::kTurnLeft:
        case agent::LowLevelMove::kTurnRight: {
          const bool left = a.move == agent::LowLevelMove::kTurnLeft;
          rec.move = left ? "turn-left" : "turn-right";
          // Headings are clockwise positive: a left turn is negative.
          rec.move_heading_rad = left ? -body.turn_angle_rad : body.turn_angle_rad;
          executeTurn(s, rec.move_heading_rad, rec);
          return "";
        }
      }
      return "agent chose an unknown low-level move";
    case agent::ActionSpace::kWaypoint: {
      if (!finite || a.distance_m < 0.0) {
        return fmt::format(
            "agent chose the waypoint (heading {} rad, distance {} m): expected a finite "
            "heading and a finite distance >= 0",
            a.heading_rad, a.distance_m);
      }
      rec.move = "waypoint";
      rec.move_heading_rad = wrapPi(a.heading_rad);
      rec.move_distance_m = std::min(a.distance_m, config_.waypoint_max_m);
      // From the pose the bridge believes, as the agent sees it.
      const double h = s.heading_believed_rad + rec.move_heading_rad;
      const Eigen::Vector3d to = followSurface(
          *planner_, s.p_W_believed,
          s.p_W_believed + rec.move_distance_m * Eigen::Vector3d(std::sin(h), std::cos(h), 0.0),
          config_.planner.resolution_m);
      executeWaypoint(s, to, rec);
      return "";
    }
    case agent::ActionSpace::kCommand: {
      if (!finite || std::abs(a.distance_m) > kMaxCommandDistanceM ||
          std::abs(a.heading_rad) > kTwoPi + 1e-9) {
        return fmt::format(
            "agent chose the command (turn {} rad, move {} m): expected a turn within one full "
            "turn and a move of at most {} m",
            a.heading_rad, a.distance_m, kMaxCommandDistanceM);
      }
      rec.move = "command";
      rec.move_heading_rad = a.heading_rad;
      rec.move_distance_m = a.distance_m;
      executeTurn(s, a.heading_rad, rec);
      if (rec.outcome == ActionOutcome::kReached && !s.fell && a.distance_m != 0.0)
        executeStraight(s, a.distance_m, rec);
      return "";
    }
  }
  return "agent answered in no known action space";
}

void EpisodeRunner::executeTurn(State& s, double angle_rad, ActionRecord& rec) {
  rec.outcome = ActionOutcome::kReached;
  if (angle_rad == 0.0) return;
  switch (config_.mode) {
    case BridgeMode::kTeleport:
      rec.plan = "teleport";
      s.heading_rad = wrapTwoPi(s.heading_rad + angle_rad);
      record(s, true);
      return;
    case BridgeMode::kKinematic: {
      rec.plan = "direct";
      const double h0 = s.heading_rad;
      const double duration = std::abs(angle_rad) / world_.body.max_angular_velocity_radps;
      const double t_start = s.t_s;
      while (s.next_record_s < t_start + duration) {
        s.t_s = s.next_record_s;
        s.heading_rad = wrapTwoPi(h0 + angle_rad * (s.t_s - t_start) / duration);
        record(s, false);
      }
      s.t_s = t_start + duration;
      s.heading_rad = wrapTwoPi(h0 + angle_rad);
      record(s, true);
      return;
    }
    case BridgeMode::kPhysics: {
      rec.plan = "direct";
      DriveSlip slip;
      drawDriveSlip(s, rec, slip);
      physicsPrimitive(s, rec, angle_rad, 0.0, &slip);
      return;
    }
  }
}

std::vector<Eigen::Vector3d> EpisodeRunner::discreteStraight(State& s, double distance_m,
                                                             ActionRecord& rec) {
  const sim::BodySpec& body = world_.body;
  const double h = s.heading_rad;
  const Eigen::Vector3d dir(std::sin(h), std::cos(h), 0.0);
  const Eigen::Vector3d to = s.p_W + distance_m * dir;
  const double top = planner_->surfaceTop(s.p_W.z(), s.p_W.z());
  const double res = std::min(config_.planner.resolution_m, 0.05);
  std::vector<Eigen::Vector3d> points{s.p_W};
  Eigen::Vector3d p = s.p_W;
  const WalkStop stop = walkSurface(*planner_, *world_.collision, body, h, top, res, to, p);
  rec.outcome = ActionOutcome::kReached;
  if (stop.free) {
    points.push_back(p);
    return points;
  }
  rec.outcome = ActionOutcome::kBlocked;
  rec.blocking_object = stop.object_id;
  if (!stop.collided) {
    // A ledge or a hole: the body stops at its edge, as on a navmesh (no collision).
    rec.reason = "a step higher than the body climbs, or no floor, ahead";
    rec.blocking_cause = "step";
    if (config_.sliding) points.push_back(p);
    return points;
  }
  rec.blocking_cause = "collision";
  ++s.contacts;
  const sim::ClearanceResult near =
      world_.collision->clearance(body, sim::toIsometry(sim::PlanarPose{p.x(), p.y(), p.z(), h}));
  s.contact_points.push_back({s.t_s, near.p_W_scene, stop.object_id});
  if (!config_.sliding) {
    // VLN-CE without sliding: a move that collides does not happen.
    rec.reason = "the move hits the scene (sliding off: the body stays)";
    return points;
  }
  rec.reason = "the move hits the scene (sliding along it)";
  points.push_back(p);
  // Slide: the rest of the move, less its part into the obstacle (the normal from the nearest
  // scene point to the body).
  Eigen::Vector2d n = (near.p_W_body - near.p_W_scene).head<2>();
  const Eigen::Vector2d rest = (to - p).head<2>();
  if (n.norm() > 1e-9 && rest.norm() > 1e-9) {
    n.normalize();
    const double into = rest.dot(n);
    const Eigen::Vector2d slide = into < 0.0 ? Eigen::Vector2d(rest - into * n) : rest;
    if (slide.norm() > 1e-6) {
      Eigen::Vector3d q = p;
      walkSurface(*planner_, *world_.collision, body, h, top, res,
                  p + Eigen::Vector3d(slide.x(), slide.y(), 0.0), q);
      if ((q - p).head<2>().norm() > 1e-6) points.push_back(q);
    }
  }
  return points;
}

void EpisodeRunner::executeStraight(State& s, double distance_m, ActionRecord& rec) {
  switch (config_.mode) {
    case BridgeMode::kTeleport: {
      rec.plan = "teleport";
      const std::vector<Eigen::Vector3d> points = discreteStraight(s, distance_m, rec);
      for (std::size_t i = 1; i < points.size(); ++i)
        rec.path_length_m += (points[i] - points[i - 1]).norm();
      s.p_W = points.back();
      record(s, true);
      return;
    }
    case BridgeMode::kKinematic: {
      rec.plan = "direct";
      const std::vector<Eigen::Vector3d> points = discreteStraight(s, distance_m, rec);
      const double v = world_.body.max_linear_velocity_mps;
      for (std::size_t i = 1; i < points.size(); ++i) {
        const Eigen::Vector3d a = points[i - 1];
        const Eigen::Vector3d b = points[i];
        const double duration = (b - a).norm() / v;
        const double t_start = s.t_s;
        while (s.next_record_s < t_start + duration) {
          s.t_s = s.next_record_s;
          s.p_W = a + (b - a) * ((s.t_s - t_start) / duration);
          record(s, false);
        }
        s.t_s = t_start + duration;
        s.p_W = b;
        rec.path_length_m += (b - a).norm();
      }
      record(s, true);
      return;
    }
    case BridgeMode::kPhysics: {
      rec.plan = "direct";
      DriveSlip slip;
      double distance = distance_m;
      if (noisy()) {
        // The along part of the actuation error lengthens or shortens the move and its yaw part
        // turns the body after it; the across part is not applied to a straight move.
        const Eigen::Vector3d dir(std::sin(s.heading_rad), std::cos(s.heading_rad), 0.0);
        rec.motion_error = drawMotionError(s, {s.p_W, s.p_W + std::abs(distance_m) * dir});
        distance += std::copysign(rec.motion_error.along_m, distance_m);
        if (distance * distance_m < 0.0) distance = 0.0;
        drawDriveSlip(s, rec, slip);
      }
      physicsPrimitive(s, rec, 0.0, distance, &slip);
      if (noisy() && rec.outcome == ActionOutcome::kReached && rec.motion_error.yaw_rad != 0.0 &&
          !s.fell) {
        physicsPrimitive(s, rec, rec.motion_error.yaw_rad, 0.0, &slip);
      }
      return;
    }
  }
}

void EpisodeRunner::physicsPrimitive(State& s, ActionRecord& rec, double turn_rad,
                                     double distance_m, const DriveSlip* slip) {
  const std::size_t events0 = physics_->contactEvents().size();
  auto on_step = [&](const sim::BodyState& b) {
    const Eigen::Vector3d p = b.pose.p_WB();
    rec.path_length_m += (p - s.p_W).norm();
    s.p_W = p;
    s.heading_rad = b.pose.heading_rad;
    s.t_s = b.time_s;
    record(s, false);
  };
  const bool slipping = slip && (slip->linear_scale != 1.0 || slip->angular_scale != 1.0);
  const DriveResult drive = distance_m != 0.0
                                ? driveStraight(*physics_, distance_m, config_.controller, on_step,
                                                slipping ? slip : nullptr)
                                : turnInPlace(*physics_, turn_rad, config_.controller, on_step,
                                              slipping ? slip : nullptr);
  s.takeDrive(physics_->contactEvents(), events0, drive, rec);
  record(s, true);
}

void EpisodeRunner::executeWaypoint(State& s, const Eigen::Vector3d& to, ActionRecord& rec) {
  const Eigen::Vector3d& from = s.p_W_believed;
  const PlanResult plan = planner_->plan(from, to, poseSeed(from, -3));
  rec.plan = planStatusName(plan.status);
  rec.straight = plan.straight;
  rec.blocking_object = plan.blocking_object;
  rec.blocking_cause = plan.blocking_cause;
  rec.planned_path = plan.path_W;
  if (plan.status != PlanStatus::kPlanned) {
    rec.outcome = planFailureOutcome(plan.status);
    rec.reason = plan.reason;
    return;
  }
  switch (config_.mode) {
    case BridgeMode::kTeleport: {
      rec.outcome = ActionOutcome::kReached;
      for (std::size_t i = plan.path_W.size(); i-- > 1;) {
        const Eigen::Vector3d d = plan.path_W[i] - plan.path_W[i - 1];
        if (d.head<2>().norm() > 1e-9) {
          s.heading_rad = headingOf(d.x(), d.y());
          break;
        }
      }
      rec.path_length_m = plan.length_m;
      s.p_W = plan.path_W.back();
      s.on_node = false;
      record(s, true);
      return;
    }
    case BridgeMode::kKinematic:
      followPlanKinematic(s, plan, rec);
      return;
    case BridgeMode::kPhysics:
      drivePlanPhysics(s, plan.path_W, rec);
      return;
  }
}

}  // namespace navbridge::bridge
