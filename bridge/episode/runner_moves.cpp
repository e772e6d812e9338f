#include "bridge/episode/runner.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "agent/directions.h"
#include "bridge/episode/observations.h"
#include "bridge/metrics/continuous.h"
#include "bridge/motion/localiser.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/rng.h"
#include "sim/pose.h"

#include "bridge/episode/runner_state.h"

// How the runner executes one move: planning, noise draws, localisation, and the drive in
// teleport, kinematic and physics mode.

namespace navbridge::bridge {

void EpisodeRunner::record(State& s, bool force) {
  if (!force && s.t_s + 1e-9 < s.next_record_s) return;
  s.trajectory.push_back({s.t_s, s.p_W, s.heading_rad});
  s.next_record_s = s.t_s + config_.record_period_s;
}

PlanResult EpisodeRunner::planTo(State& s, int target) {
  const NavGraph& g = *world_.graph;
  // The bridge plans from where it believes the body is (the true pose without noise).
  const Eigen::Vector3d& from = s.p_W_believed;
  if (target == s.failed_target && from == s.failed_from) return s.failed_plan;
  const bool cacheable = s.on_node && from == s.p_W;
  std::uint64_t seed = poseSeed(from, target);
  if (cacheable) {
    if (auto cached = world_.plan_cache->find(s.node, target)) return *cached;
    // Cached plans must not depend on which episode planned first: seed them by the edge.
    seed = (static_cast<std::uint64_t>(s.node) << 32) ^ static_cast<std::uint64_t>(target);
  }
  PlanResult plan = planner_->plan(from, g.floorPoint(target), seed);
  if (cacheable) world_.plan_cache->store(s.node, target, plan);
  if (plan.status != PlanStatus::kPlanned && !cacheable && s.node >= 0 &&
      (from - g.floorPoint(s.node)).norm() <= config_.controller.goal_tolerance_m + 1e-9) {
    // Arrived within the tolerance of a node, the body may stand where no plan to the target
    // exists from (build-graph and validate check the edge from the node itself). Then it goes
    // by the node: the short leg there, seeded by the pose, and the edge's own plan (cached,
    // seeded by the edge), so the result depends on the pose only, never on the episode.
    if (std::optional<PlanResult> via = planViaNode(s, from, target)) plan = std::move(*via);
  }
  if (plan.status != PlanStatus::kPlanned) {
    s.failed_target = target;
    s.failed_from = from;
    s.failed_plan = plan;
  }
  return plan;
}

std::optional<PlanResult> EpisodeRunner::planViaNode(State& s, const Eigen::Vector3d& from,
                                                     int target) {
  const NavGraph& g = *world_.graph;
  const Eigen::Vector3d node_W = g.floorPoint(s.node);
  const PlanResult leg = planner_->plan(from, node_W, poseSeed(from, s.node));
  if (leg.status != PlanStatus::kPlanned) return std::nullopt;
  std::optional<PlanResult> edge = world_.plan_cache->find(s.node, target);
  if (!edge) {
    const std::uint64_t edge_seed =
        (static_cast<std::uint64_t>(s.node) << 32) ^ static_cast<std::uint64_t>(target);
    edge = planner_->plan(node_W, g.floorPoint(target), edge_seed);
    world_.plan_cache->store(s.node, target, *edge);
  }
  if (edge->status != PlanStatus::kPlanned) return std::nullopt;
  PlanResult via;
  via.status = PlanStatus::kPlanned;
  via.path_W = leg.path_W;
  via.path_W.insert(via.path_W.end(), edge->path_W.begin() + 1, edge->path_W.end());
  via.length_m = leg.length_m + edge->length_m;
  via.straight = false;
  return via;
}

bool EpisodeRunner::noisy() const {
  return config_.mode != BridgeMode::kTeleport && !config_.noise.off();
}

void EpisodeRunner::relocalise(State& s, ActionRecord* rec) {
  s.p_W_believed = s.p_W;
  s.heading_believed_rad = s.heading_rad;
  const NoiseConfig& n = config_.noise;
  if (!noisy() || n.localisation <= 0.0) return;
  const double t = n.truncate_sigma;
  const double sp = n.localisation * n.localisation_position_sigma_m;
  const double sy = n.localisation * n.localisation_yaw_sigma_rad;
  const double ex = truncatedGaussian(s.rng, 0.0, sp, t);
  const double ey = truncatedGaussian(s.rng, 0.0, sp, t);
  const double eh = truncatedGaussian(s.rng, 0.0, sy, t);
  s.p_W_believed += Eigen::Vector3d(ex, ey, 0.0);
  s.heading_believed_rad = wrapTwoPi(s.heading_rad + eh);
  if (rec) {
    rec->localisation_error_m = std::hypot(ex, ey);
    rec->localisation_error_rad = eh;
  }
}

bool EpisodeRunner::walkClamped(State& s, const Eigen::Vector3d& to, double top, int* object) {
  const Eigen::Vector2d d = (to - s.p_W).head<2>();
  const double len = d.norm();
  const double res = config_.planner.resolution_m;
  const int n = std::max(1, static_cast<int>(std::ceil(len / res)));
  const Eigen::Vector3d from = s.p_W;
  for (int i = 1; i <= n; ++i) {
    const double f = static_cast<double>(i) / n;
    const Eigen::Vector2d xy = from.head<2>() + d * f;
    const auto p = planner_->surfacePoint(xy.x(), xy.y(), top);
    if (!p || std::abs(p->z() - s.p_W.z()) > world_.body.max_step_height_m) return false;
    const sim::CollisionCheck c = world_.collision->check(
        world_.body, sim::toIsometry(sim::PlanarPose{p->x(), p->y(), p->z(), s.heading_rad}));
    if (c.colliding) {
      if (object) *object = c.object_id;
      return false;
    }
    s.p_W = *p;
  }
  return true;
}

std::vector<Eigen::Vector3d> EpisodeRunner::executedPath(const State& s,
                                                         const std::vector<Eigen::Vector3d>& path,
                                                         const MotionError& e) const {
  std::vector<Eigen::Vector3d> out = path;
  // Believed frame -> true frame: rotate about the believed position by the heading error
  // (clockwise angle a maps (x, y) to (x cos a + y sin a, -x sin a + y cos a)), then put the
  // believed position on the true one.
  const double a = wrapPi(s.heading_rad - s.heading_believed_rad);
  if (a != 0.0 || s.p_W_believed != s.p_W) {
    const double c = std::cos(a);
    const double sn = std::sin(a);
    for (auto& p : out) {
      const Eigen::Vector2d v = (p - s.p_W_believed).head<2>();
      p.x() = s.p_W.x() + v.x() * c + v.y() * sn;
      p.y() = s.p_W.y() - v.x() * sn + v.y() * c;
    }
  }
  if (e.along_m == 0.0 && e.across_m == 0.0) return out;
  // The motion error grows along the path to (along, across) at its end, in the frame of the
  // last direction of travel.
  Eigen::Vector2d dir(0.0, 1.0);
  for (std::size_t i = out.size(); i-- > 1;) {
    const Eigen::Vector2d d = (out[i] - out[i - 1]).head<2>();
    if (d.norm() > 1e-9) {
      dir = d.normalized();
      break;
    }
  }
  const Eigen::Vector2d right(dir.y(), -dir.x());
  const Eigen::Vector2d err = e.along_m * dir + e.across_m * right;
  double total = 0.0;
  for (std::size_t i = 1; i < out.size(); ++i) total += (out[i] - out[i - 1]).head<2>().norm();
  if (total <= 0.0) return out;
  std::vector<Eigen::Vector3d> bent = out;
  double run = 0.0;
  for (std::size_t i = 1; i < out.size(); ++i) {
    run += (out[i] - out[i - 1]).head<2>().norm();
    bent[i].head<2>() += err * (run / total);
  }
  return bent;
}

MotionError EpisodeRunner::drawMotionError(State& s, const std::vector<Eigen::Vector3d>& path) {
  if (!noisy()) return {};
  double length = 0.0;
  double turn = 0.0;
  double net = 0.0;
  double h = s.heading_rad;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d d = (path[i] - path[i - 1]).head<2>();
    if (d.norm() < 1e-9) continue;
    length += d.norm();
    const double dh = wrapPi(headingOf(d.x(), d.y()) - h);
    turn += std::abs(dh);
    net += dh;
    h = headingOf(d.x(), d.y());
  }
  return motionError(config_.noise, s.rng, length, turn, net < 0.0 ? -1.0 : 1.0, s.drift_sign);
}

void EpisodeRunner::executeTeleport(State& s, int target, ActionRecord& rec) {
  const NavGraph& g = *world_.graph;
  const Eigen::Vector3d to = g.floorPoint(target);
  rec.plan = "teleport";
  rec.outcome = ActionOutcome::kReached;
  const Eigen::Vector3d d = to - s.p_W;
  if (d.head<2>().norm() > 0.0) s.heading_rad = headingOf(d.x(), d.y());
  rec.path_length_m = d.norm();
  s.p_W = to;
  s.on_node = true;
  record(s, true);
}

std::optional<PlanResult> EpisodeRunner::planAction(State& s, int target, ActionRecord& rec) {
  PlanResult plan = planTo(s, target);
  rec.plan = planStatusName(plan.status);
  rec.straight = plan.straight;
  rec.blocking_object = plan.blocking_object;
  rec.blocking_cause = plan.blocking_cause;
  rec.planned_path = plan.path_W;
  if (plan.status == PlanStatus::kPlanned) return plan;
  rec.outcome = planFailureOutcome(plan.status);
  rec.reason = plan.reason;
  return std::nullopt;
}

void EpisodeRunner::executeKinematic(State& s, int target, ActionRecord& rec) {
  const std::optional<PlanResult> planned = planAction(s, target, rec);
  if (!planned) return;
  followPlanKinematic(s, *planned, rec);
  s.on_node = (s.p_W - world_.graph->floorPoint(target)).head<2>().norm() < 1e-9;
}

void EpisodeRunner::followPlanKinematic(State& s, PlanResult plan, ActionRecord& rec) {
  const bool noise = noisy();
  if (noise) {
    rec.motion_error = drawMotionError(s, plan.path_W);
    plan.path_W = executedPath(s, plan.path_W, rec.motion_error);
  }
  // Follow the path exactly: turn in place to each segment, then move along it, at the body's
  // velocity limits; heights come from the walking surface.
  const sim::BodySpec& body = world_.body;
  const double top = planner_->surfaceTop(s.p_W.z(), plan.path_W.back().z());
  const double v = body.max_linear_velocity_mps;
  const double w = body.max_angular_velocity_radps;
  // Advances simulated time by `duration`, applying the motion at each record instant.
  auto animate = [&](double duration, auto&& apply) {
    const double t_start = s.t_s;
    while (s.next_record_s < t_start + duration) {
      s.t_s = s.next_record_s;
      apply((s.t_s - t_start) / duration);
      record(s, false);
    }
    s.t_s = t_start + duration;
    apply(1.0);
  };
  for (std::size_t i = 1; i < plan.path_W.size(); ++i) {
    const Eigen::Vector3d a = i == 1 ? s.p_W : plan.path_W[i - 1];
    Eigen::Vector3d b = plan.path_W[i];
    if (noise) {
      // The executed path is no longer the checked plan: walk it, and stop where it collides.
      State probe = s;
      probe.p_W = a;
      int object = -1;
      if (!walkClamped(probe, b, top, &object)) {
        b = probe.p_W;
        plan.path_W.resize(i + 1);
        plan.path_W[i] = b;
        rec.outcome = ActionOutcome::kBlocked;
        rec.reason = "the executed path (with noise) meets the scene";
        rec.blocking_object = object;
      }
    }
    const Eigen::Vector2d d = (b - a).head<2>();
    const double len = d.norm();
    if (len < 1e-9) continue;
    const double h0 = s.heading_rad;
    const double turn = wrapPi(headingOf(d.x(), d.y()) - h0);
    animate(std::abs(turn) / w, [&](double f) { s.heading_rad = wrapTwoPi(h0 + turn * f); });
    animate(len / v, [&](double f) {
      const Eigen::Vector2d xy = a.head<2>() + d * f;
      const auto p = planner_->surfacePoint(xy.x(), xy.y(), top);
      const Eigen::Vector3d next(xy.x(), xy.y(), f >= 1.0 ? b.z() : (p ? p->z() : s.p_W.z()));
      rec.path_length_m += (next - s.p_W).norm();
      s.p_W = next;
    });
  }
  s.p_W = plan.path_W.back();
  if (noise) s.heading_rad = wrapTwoPi(s.heading_rad + rec.motion_error.yaw_rad);
  s.on_node = false;
  if (rec.outcome != ActionOutcome::kBlocked) rec.outcome = ActionOutcome::kReached;
  record(s, true);
}

void EpisodeRunner::executePhysics(State& s, int target, ActionRecord& rec) {
  const std::optional<PlanResult> planned = planAction(s, target, rec);
  if (!planned) return;
  drivePlanPhysics(s, planned->path_W, rec);
}

void EpisodeRunner::drawDriveSlip(State& s, ActionRecord& rec, DriveSlip& slip) {
  const NoiseConfig& n = config_.noise;
  if (!noisy() || n.slip <= 0.0) return;
  auto factor = [&](double sigma) {
    return std::clamp(1.0 + truncatedGaussian(s.rng, 0.0, n.slip * sigma, n.truncate_sigma), 0.2,
                      2.0);
  };
  slip.linear_scale = factor(n.slip_linear_sigma);
  slip.angular_scale = factor(n.slip_angular_sigma);
  rec.slip_linear = slip.linear_scale;
  rec.slip_angular = slip.angular_scale;
}

void EpisodeRunner::drivePlanPhysics(State& s, std::vector<Eigen::Vector3d> path,
                                     ActionRecord& rec) {
  DriveSlip slip;
  const bool noise = noisy();
  if (noise) {
    rec.motion_error = drawMotionError(s, path);
    path = executedPath(s, path, rec.motion_error);
    drawDriveSlip(s, rec, slip);
  }
  const std::size_t events0 = physics_->contactEvents().size();
  auto on_step = [&](const sim::BodyState& b) {
    const Eigen::Vector3d p = b.pose.p_WB();
    rec.path_length_m += (p - s.p_W).norm();
    s.p_W = p;
    s.heading_rad = b.pose.heading_rad;
    s.t_s = b.time_s;
    record(s, false);
  };
  const bool slipping = slip.linear_scale != 1.0 || slip.angular_scale != 1.0;
  DriveResult drive =
      drivePath(*physics_, path, config_.controller, on_step, slipping ? &slip : nullptr);
  if (noise && drive.outcome == ActionOutcome::kReached && rec.motion_error.yaw_rad != 0.0) {
    // The yaw part of the motion error: the body ends turned by it.
    const double goal = s.heading_rad + rec.motion_error.yaw_rad;
    const double w = world_.body.max_angular_velocity_radps;
    for (int i = 0; i < 2000; ++i) {
      const double err = wrapPi(goal - s.heading_rad);
      if (std::abs(err) < 0.01) break;
      sim::VelocityCommand cmd;
      cmd.heading_rate_radps = std::clamp(config_.controller.heading_gain_per_s * err, -w, w);
      const sim::StepStatus st = physics_->step(cmd);
      on_step(physics_->state());
      if (st != sim::StepStatus::kOk) break;
    }
  }
  s.takeDrive(physics_->contactEvents(), events0, drive, rec);
  record(s, true);
}

}  // namespace navbridge::bridge
