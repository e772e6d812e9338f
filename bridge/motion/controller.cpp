#include "bridge/motion/controller.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/yaml_config.h"

namespace navbridge::bridge {
namespace {

// Closest point of the polyline to p (in x-y), searched from segment `from` onwards, and the
// point `ahead` metres further along it.
struct PathProgress {
  std::size_t segment = 0;
  Eigen::Vector2d closest;
  Eigen::Vector2d lookahead;
  double z = 0.0;  // path height at the closest point
};

PathProgress track(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector2d& p,
                   std::size_t from, double ahead) {
  PathProgress out;
  double best = std::numeric_limits<double>::infinity();
  double best_t = 0.0;
  for (std::size_t i = from; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d a = path[i].head<2>();
    const Eigen::Vector2d d = path[i + 1].head<2>() - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (a + t * d - p).norm();
    if (dist < best - 1e-12) {
      best = dist;
      out.segment = i;
      best_t = t;
    }
  }
  const std::size_t i = out.segment;
  const Eigen::Vector2d a = path[i].head<2>();
  const Eigen::Vector2d d = path[std::min(i + 1, path.size() - 1)].head<2>() - a;
  out.closest = a + best_t * d;
  out.z = path[i].z() + best_t * (path[std::min(i + 1, path.size() - 1)].z() - path[i].z());
  // Walk `ahead` metres along the path from the closest point.
  double left = ahead;
  Eigen::Vector2d q = out.closest;
  for (std::size_t k = i; k + 1 < path.size(); ++k) {
    const Eigen::Vector2d end = path[k + 1].head<2>();
    const double seg = (end - q).norm();
    if (seg >= left) {
      q += (end - q) * (left / seg);
      left = 0.0;
      break;
    }
    left -= seg;
    q = end;
  }
  out.lookahead = q;
  return out;
}

// After one physics step of a drive: the object of the latest contact event (events from
// `contact_events` on, advanced past them) into `last_object`; true with `result` set when the
// step ends the move (out of the world, a non-finite state, stuck before arriving).
bool stepEndsMove(const sim::PhysicsWorld& world, sim::StepStatus status, bool arrived,
                  std::size_t& contact_events, int& last_object, DriveResult& result) {
  const auto& events = world.contactEvents();
  for (; contact_events < events.size(); ++contact_events)
    last_object = events[contact_events].object_id;
  if (status == sim::StepStatus::kOutOfWorld) {
    result.outcome = ActionOutcome::kFell;
    result.reason = "fell out of the world";
    return true;
  }
  if (status == sim::StepStatus::kNumericalFailure) {
    result.outcome = ActionOutcome::kNumericalFailure;
    result.reason = "non-finite body state";
    return true;
  }
  if (status == sim::StepStatus::kStuck && !arrived) {
    result.outcome = ActionOutcome::kStuck;
    result.reason = "no motion despite commands";
    result.blocking_object = last_object;
    return true;
  }
  return false;
}

// After one physics step of a drive: true with `result` set when the body has been in contact
// without progress for the blocked time (`how_far`: what is left, for the reason), or when the
// time budget is spent (reached if it `arrived`, else a timeout).
bool blockedOrOutOfTime(const sim::BodyState& after, bool arrived, double last_progress_t,
                        double t_start, double budget_s, const ControllerConfig& config,
                        int last_object, const std::string& how_far, DriveResult& result) {
  if (!arrived && after.in_contact && after.time_s - last_progress_t > config.blocked_time_s) {
    result.outcome = ActionOutcome::kBlocked;
    result.reason =
        fmt::format("in contact without progress for {:.1f} s, {}", config.blocked_time_s, how_far);
    result.blocking_object = last_object;
    return true;
  }
  if (after.time_s - t_start > budget_s) {
    result.outcome = arrived ? ActionOutcome::kReached : ActionOutcome::kTimeout;
    if (!arrived) result.reason = fmt::format("{:.0f} s budget spent", budget_s);
    return true;
  }
  return false;
}

}  // namespace

ControllerConfig loadControllerConfig(const std::string& path) {
  const YAML::Node root = yaml::loadMapping(path, "controller settings");
  ControllerConfig c;
  auto number = [&](const YAML::Node& v, const std::string& key, double lo) {
    return yaml::number(v, path, key, lo);
  };
  for (const yaml::Entry& entry : yaml::entries(root, path)) {
    const std::string& key = entry.key;
    const YAML::Node& v = entry.value;
    if (key == "goal_tolerance_m")
      c.goal_tolerance_m = number(v, key, 0.01);
    else if (key == "lookahead_m")
      c.lookahead_m = number(v, key, 0.01);
    else if (key == "turn_in_place_rad")
      c.turn_in_place_rad = number(v, key, 0.0);
    else if (key == "heading_gain_per_s")
      c.heading_gain_per_s = number(v, key, 0.01);
    else if (key == "action_timeout_s")
      c.action_timeout_s = number(v, key, 0.1);
    else if (key == "blocked_time_s")
      c.blocked_time_s = number(v, key, 0.01);
    else if (key == "progress_m")
      c.progress_m = number(v, key, 0.0);
    else if (key == "fall_drop_m")
      c.fall_drop_m = number(v, key, 0.05);
    else if (key == "physics") {
      for (const yaml::Entry& p : yaml::entries(v, path, key)) {
        const std::string& k = p.key;
        const std::string& field = p.field;
        if (k == "dt_s")
          c.physics.dt_s = number(p.value, field, 1e-5);
        else if (k == "friction")
          c.physics.friction = number(p.value, field, 0.0);
        else if (k == "stuck_time_s")
          c.physics.stuck_time_s = number(p.value, field, 0.01);
        else if (k == "allow_sliding") {
          c.physics.allow_sliding = yaml::boolean(p.value, path, field);
        } else {
          throw InputError(path, field,
                           "unknown key (accepted: dt_s, friction, stuck_time_s, allow_sliding)");
        }
      }
    } else {
      throw InputError(path, key,
                       "unknown key (accepted: goal_tolerance_m, lookahead_m, turn_in_place_rad, "
                       "heading_gain_per_s, action_timeout_s, blocked_time_s, progress_m, "
                       "fall_drop_m, physics)");
    }
  }
  return c;
}

double actionBudgetS(const ControllerConfig& config, const sim::BodySpec& body,
                     const std::vector<Eigen::Vector3d>& path_W) {
  double length_m = 0.0;
  for (std::size_t i = 1; i < path_W.size(); ++i) length_m += (path_W[i] - path_W[i - 1]).norm();
  const double nominal_s =
      length_m / body.max_linear_velocity_mps + kPi / body.max_angular_velocity_radps;
  return std::max(config.action_timeout_s, kActionBudgetFactor * nominal_s);
}

DriveResult drivePath(sim::PhysicsWorld& world, const std::vector<Eigen::Vector3d>& path_W,
                      const ControllerConfig& config,
                      const std::function<void(const sim::BodyState&)>& on_step,
                      const DriveSlip* slip) {
  NAVBRIDGE_CHECK(!path_W.empty(), "drivePath needs a path");
  // Wheel odometry under slip: each step's true motion, in the body frame, divided by the slip
  // factors, integrated from the true pose at the start.
  Eigen::Vector2d odo_p = world.state().pose.p_WB().head<2>();
  double odo_h = world.state().pose.heading_rad;
  const sim::BodySpec& body = world.body();
  const Eigen::Vector2d goal = path_W.back().head<2>();
  const double t_start = world.state().time_s;
  const double budget_s = actionBudgetS(config, body, path_W);
  std::size_t segment = 0;
  double best_goal_dist = (world.state().pose.p_WB().head<2>() - goal).norm();
  double last_progress_t = t_start;
  std::size_t contact_events = world.contactEvents().size();
  int last_object = -1;
  DriveResult result;
  bool arrived = false;
  while (true) {
    const sim::BodyState& s = world.state();
    const Eigen::Vector2d p = slip ? odo_p : Eigen::Vector2d(s.pose.p_WB().head<2>());
    const double heading = slip ? odo_h : s.pose.heading_rad;
    const double to_goal = (p - goal).norm();
    sim::VelocityCommand cmd;
    if (!arrived && to_goal <= config.goal_tolerance_m) arrived = true;
    if (arrived) {
      // Brake to rest where we are.
      if (s.v_W_mps.head<2>().norm() < 0.02 && std::abs(s.heading_rate_radps) < 0.05) {
        result.outcome = ActionOutcome::kReached;
        return result;
      }
    } else {
      const PathProgress prog = track(path_W, p, segment, config.lookahead_m);
      segment = prog.segment;
      const Eigen::Vector2d aim = to_goal < config.lookahead_m ? goal : prog.lookahead;
      const Eigen::Vector2d d = aim - p;
      const double error = d.norm() > 1e-9 ? wrapPi(headingOf(d.x(), d.y()) - heading) : 0.0;
      cmd.heading_rate_radps =
          std::clamp(config.heading_gain_per_s * error, -body.max_angular_velocity_radps,
                     body.max_angular_velocity_radps);
      if (std::abs(error) <= config.turn_in_place_rad) {
        // Brake in time to stop inside the tolerance: v <= sqrt(2 a d).
        const double stop_v = std::sqrt(2.0 * body.max_linear_acceleration_mps2 *
                                        std::max(0.0, to_goal - 0.5 * config.goal_tolerance_m));
        cmd.forward_mps = std::min(body.max_linear_velocity_mps, stop_v) * std::cos(error);
      }
      if (s.pose.z_m < prog.z - config.fall_drop_m && !s.grounded) {
        result.outcome = ActionOutcome::kFell;
        result.reason = fmt::format("dropped to z {:.2f} m, {:.2f} m below the path", s.pose.z_m,
                                    prog.z - s.pose.z_m);
        return result;
      }
    }
    // Turning on the spot is not expected to make progress.
    if (!arrived && cmd.forward_mps == 0.0) last_progress_t = s.time_s;
    const Eigen::Vector2d before_p = s.pose.p_WB().head<2>();
    const double before_h = s.pose.heading_rad;
    if (slip) {
      cmd.forward_mps *= slip->linear_scale;
      cmd.lateral_mps *= slip->linear_scale;
      cmd.heading_rate_radps *= slip->angular_scale;
    }
    const sim::StepStatus status = world.step(cmd);
    const sim::BodyState& after = world.state();
    if (slip) {
      // The true step in the body frame (forward along the heading, lateral to its right), as
      // the wheels count it.
      const Eigen::Vector2d dp = after.pose.p_WB().head<2>() - before_p;
      const Eigen::Vector2d fwd(std::sin(before_h), std::cos(before_h));
      const Eigen::Vector2d right(std::cos(before_h), -std::sin(before_h));
      const double f = dp.dot(fwd) / slip->linear_scale;
      const double l = dp.dot(right) / slip->linear_scale;
      const Eigen::Vector2d ofwd(std::sin(odo_h), std::cos(odo_h));
      const Eigen::Vector2d oright(std::cos(odo_h), -std::sin(odo_h));
      odo_p += f * ofwd + l * oright;
      odo_h = wrapTwoPi(odo_h + wrapPi(after.pose.heading_rad - before_h) / slip->angular_scale);
    }
    on_step(after);
    if (stepEndsMove(world, status, arrived, contact_events, last_object, result)) return result;
    const double d_goal =
        ((slip ? odo_p : Eigen::Vector2d(after.pose.p_WB().head<2>())) - goal).norm();
    if (d_goal < best_goal_dist - config.progress_m) {
      best_goal_dist = d_goal;
      last_progress_t = after.time_s;
    }
    if (blockedOrOutOfTime(after, arrived, last_progress_t, t_start, budget_s, config, last_object,
                           fmt::format("{:.2f} m from the goal", d_goal), result))
      return result;
  }
}

namespace {

// One move of driveStraight / turnInPlace: a non-zero `distance_m` drives that far along the
// start heading (backward when negative), else the body turns by `turn_rad`.
DriveResult driveMove(sim::PhysicsWorld& world, double distance_m, double turn_rad,
                      const ControllerConfig& config,
                      const std::function<void(const sim::BodyState&)>& on_step,
                      const DriveSlip* slip) {
  const sim::BodySpec& body = world.body();
  const sim::BodyState& s0 = world.state();
  const double t_start = s0.time_s;
  const double z_start = s0.pose.z_m;
  const double h_start = s0.pose.heading_rad;
  const Eigen::Vector2d fwd(std::sin(h_start), std::cos(h_start));
  const double lin = slip ? slip->linear_scale : 1.0;
  const double ang = slip ? slip->angular_scale : 1.0;
  const bool turning = distance_m == 0.0;
  // The nominal budget of the move, as actionBudgetS reckons it for its straight path.
  const double budget_s =
      std::max(config.action_timeout_s,
               kActionBudgetFactor * (std::abs(distance_m) / body.max_linear_velocity_mps +
                                      std::abs(turn_rad) / body.max_angular_velocity_radps + 1.0));
  // Odometry: what the wheels count (the true motion divided by the slip factors).
  double odo_s = 0.0;     // travelled along the start heading
  double odo_turn = 0.0;  // turned
  double best_rem = std::abs(turning ? turn_rad : distance_m);
  double last_progress_t = t_start;
  std::size_t contact_events = world.contactEvents().size();
  int last_object = -1;
  bool arrived = false;
  DriveResult result;
  while (true) {
    const sim::BodyState& s = world.state();
    sim::VelocityCommand cmd;
    const double rem = turning ? turn_rad - odo_turn : distance_m - odo_s;
    if (!arrived && std::abs(rem) <= (turning ? kTurnToleranceRad : kStraightToleranceM))
      arrived = true;
    if (arrived) {
      if (s.v_W_mps.head<2>().norm() < 0.02 && std::abs(s.heading_rate_radps) < 0.05) {
        result.outcome = ActionOutcome::kReached;
        return result;
      }
    } else if (turning) {
      cmd.heading_rate_radps =
          std::clamp(config.heading_gain_per_s * rem, -body.max_angular_velocity_radps,
                     body.max_angular_velocity_radps);
      // Brake in time: w <= sqrt(2 alpha |rem|).
      const double stop_w = std::sqrt(2.0 * body.max_angular_acceleration_radps2 * std::abs(rem));
      cmd.heading_rate_radps = std::clamp(cmd.heading_rate_radps, -stop_w, stop_w);
    } else {
      const double stop_v = std::sqrt(2.0 * body.max_linear_acceleration_mps2 * std::abs(rem));
      cmd.forward_mps = std::copysign(std::min(body.max_linear_velocity_mps, stop_v), rem);
      // Hold the start heading.
      const double herr = wrapPi(h_start + odo_turn - s.pose.heading_rad);
      cmd.heading_rate_radps =
          std::clamp(config.heading_gain_per_s * herr, -body.max_angular_velocity_radps,
                     body.max_angular_velocity_radps);
    }
    if (!s.grounded && s.pose.z_m < z_start - config.fall_drop_m) {
      result.outcome = ActionOutcome::kFell;
      result.reason = fmt::format("dropped to z {:.2f} m, {:.2f} m below where the move began",
                                  s.pose.z_m, z_start - s.pose.z_m);
      return result;
    }
    if (turning) last_progress_t = s.time_s;  // turning on the spot makes no progress to test
    const Eigen::Vector2d before_p = s.pose.p_WB().head<2>();
    const double before_h = s.pose.heading_rad;
    cmd.forward_mps *= lin;
    cmd.heading_rate_radps *= ang;
    const sim::StepStatus status = world.step(cmd);
    const sim::BodyState& after = world.state();
    odo_s += (after.pose.p_WB().head<2>() - before_p).dot(fwd) / lin;
    odo_turn += wrapPi(after.pose.heading_rad - before_h) / ang;
    on_step(after);
    if (stepEndsMove(world, status, arrived, contact_events, last_object, result)) return result;
    const double now_rem = std::abs(turning ? turn_rad - odo_turn : distance_m - odo_s);
    if (now_rem < best_rem - std::min(config.progress_m, 0.5 * kStraightToleranceM + 0.005)) {
      best_rem = now_rem;
      last_progress_t = after.time_s;
    }
    if (blockedOrOutOfTime(after, arrived, last_progress_t, t_start, budget_s, config, last_object,
                           fmt::format("{:.2f} m short", now_rem), result))
      return result;
  }
}

}  // namespace

DriveResult driveStraight(sim::PhysicsWorld& world, double distance_m,
                          const ControllerConfig& config,
                          const std::function<void(const sim::BodyState&)>& on_step,
                          const DriveSlip* slip) {
  if (distance_m == 0.0) return DriveResult{ActionOutcome::kReached, "", -1};
  return driveMove(world, distance_m, 0.0, config, on_step, slip);
}

DriveResult turnInPlace(sim::PhysicsWorld& world, double angle_rad, const ControllerConfig& config,
                        const std::function<void(const sim::BodyState&)>& on_step,
                        const DriveSlip* slip) {
  if (angle_rad == 0.0) return DriveResult{ActionOutcome::kReached, "", -1};
  return driveMove(world, 0.0, angle_rad, config, on_step, slip);
}

}  // namespace navbridge::bridge
