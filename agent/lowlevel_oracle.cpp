#include "agent/lowlevel_oracle.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/core/angles.h"

namespace navbridge::agent {
namespace {

// 3-D distance from the body's floor point: paths between storeys pass over and under each
// other, so the body is on the part of the path at its own height.
double dist3(const GeodesicView::Point& a, const Observation& o) {
  return std::sqrt((a[0] - o.x_m) * (a[0] - o.x_m) + (a[1] - o.y_m) * (a[1] - o.y_m) +
                   (a[2] - o.z_m) * (a[2] - o.z_m));
}

double length(const GeodesicView::Point& a, const GeodesicView::Point& b) {
  return std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                   (b[2] - a[2]) * (b[2] - a[2]));
}

// The heading from (x, y) to p, relative to `heading`, (-pi, pi], right positive.
double relativeHeading(const GeodesicView::Point& p, double x, double y, double heading) {
  return wrapPi(headingOf(p[0] - x, p[1] - y) - heading);
}

}  // namespace

bool GeodesicFollower::project(const Observation& o) {
  // The closest segment to the body (3-D), from the current one on (the path is followed
  // forwards), and the path left beyond the projection; false when the body is off the path.
  const GeodesicView::Point p{o.x_m, o.y_m, o.z_m};
  double best = path_.size() == 1 ? length(path_[0], p) : std::numeric_limits<double>::infinity();
  std::size_t best_seg = segment_;
  double best_t = 0.0;
  for (std::size_t i = segment_; i + 1 < path_.size(); ++i) {
    const GeodesicView::Point& a = path_[i];
    const GeodesicView::Point& b = path_[i + 1];
    double len2 = 0.0, along = 0.0;
    for (int k = 0; k < 3; ++k) {
      len2 += (b[k] - a[k]) * (b[k] - a[k]);
      along += (p[k] - a[k]) * (b[k] - a[k]);
    }
    const double t = len2 > 0.0 ? std::clamp(along / len2, 0.0, 1.0) : 0.0;
    const GeodesicView::Point q{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]),
                                a[2] + t * (b[2] - a[2])};
    const double dist = length(q, p);
    if (dist < best) {
      best = dist;
      best_seg = i;
      best_t = t;
    }
  }
  if (!(best <= kReplanM)) return false;
  segment_ = best_seg;
  remaining_ = 0.0;
  if (path_.size() >= 2) {
    remaining_ = (1.0 - best_t) * length(path_[segment_], path_[segment_ + 1]);
    for (std::size_t i = segment_ + 1; i + 1 < path_.size(); ++i)
      remaining_ += length(path_[i], path_[i + 1]);
  }
  return true;
}

bool GeodesicFollower::update(const Observation& obs) {
  if (!obs.geodesic) return false;
  const bool failed = obs.last && obs.last->outcome != "reached";
  if (path_.empty() || failed || !project(obs)) {
    path_ = obs.geodesic->pathToGoal({obs.x_m, obs.y_m, obs.z_m});
    segment_ = 0;
    if (path_.empty()) return false;
    // A fresh path starts at the body (within the planner's start snap, below kReplanM).
    if (!project(obs)) {
      remaining_ = 0.0;
      for (std::size_t i = 0; i + 1 < path_.size(); ++i)
        remaining_ += length(path_[i], path_[i + 1]);
    }
  }
  return true;
}

void LowLevelOracleAgent::reset(const EpisodeStart& start) {
  start_ = start;
  follower_.reset();
}

Action LowLevelOracleAgent::act(const Observation& obs) {
  if (!follower_.update(obs)) return Action::Stop("no geodesic path to the goal");
  if (follower_.remaining() < goal_radius_m_) return Action::Stop();
  // The next point of the path: the end of the body's segment, or the one after when the body
  // is within half a step of it already.
  const auto& path = follower_.path();
  std::size_t next = std::min(follower_.segment() + 1, path.size() - 1);
  while (next + 1 < path.size() && dist3(path[next], obs) < 0.5 * start_.forward_step_m) ++next;
  const double err = relativeHeading(path[next], obs.x_m, obs.y_m, obs.heading_rad);
  if (std::abs(err) > 0.5 * start_.turn_angle_rad + 1e-9)
    return err > 0.0 ? Action::TurnRight() : Action::TurnLeft();
  return Action::Forward();
}

void WaypointOracleAgent::reset(const EpisodeStart& start) {
  start_ = start;
  follower_.reset();
  shrink_ = 1.0;
}

Action WaypointOracleAgent::act(const Observation& obs) {
  // A waypoint that failed (no plan to it, or the body stopped short) is tried again half as
  // far, up to kMaxHalvings times in a row.
  if (obs.last && obs.last->outcome != "reached") {
    shrink_ *= 0.5;
    if (shrink_ < std::ldexp(1.0, -kMaxHalvings))
      return Action::Stop("waypoints toward the goal keep failing");
  } else {
    shrink_ = 1.0;
  }
  // A waypoint plans its own path: re-plan from where the body stands every time.
  follower_.reset();
  if (!follower_.update(obs)) return Action::Stop("no geodesic path to the goal");
  if (follower_.remaining() < goal_radius_m_) return Action::Stop();
  const auto& path = follower_.path();
  // The path's next corner (skipping those closer than kSkipM: a body driven to within its
  // controller's goal tolerance of one stops short of it), or the point toward it at the cap.
  const double cap = start_.waypoint_max_m;
  std::size_t next = std::min<std::size_t>(1, path.size() - 1);
  while (next + 1 < path.size() && dist3(path[next], obs) < kSkipM) ++next;
  const double d = std::hypot(path[next][0] - obs.x_m, path[next][1] - obs.y_m);
  const double rel = relativeHeading(path[next], obs.x_m, obs.y_m, obs.heading_rad);
  return Action::Waypoint(rel, shrink_ * std::min(d, cap));
}

}  // namespace navbridge::agent
