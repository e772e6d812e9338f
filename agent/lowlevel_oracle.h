#pragma once

// Oracles for agents off the graph (docs/eval.md, "Oracles"): they follow the geodesic the
// bridge gives them (Observation::geodesic, privileged) to the episode's goal.
//
//   LowLevelOracleAgent  (oracle-lowlevel) as Habitat's ShortestPathFollower: turn toward the
//                        next point of the geodesic path, FORWARD when aligned to within half a
//                        turn, STOP within the goal radius (of geodesic distance);
//   WaypointOracleAgent  (oracle-waypoint) a waypoint at the geodesic's next corner, or as far
//                        along its first leg as the waypoint cap allows; STOP within the radius.
//                        A waypoint that fails is tried again half as far (4 times at most).
//
// Both re-plan only when the body has left the path they follow by more than kReplanM or the
// last move did not reach its end, so the planner runs a few times an episode, not every step.

#include <string>
#include <vector>

#include "agent/agent.h"
#include "agent/geodesic_view.h"

namespace navbridge::agent {

/// How far the oracles stop from the goal by default, metres of geodesic distance.
inline constexpr double kOracleGoalRadiusM = 0.5;

/// A path the oracles follow, and where the body is on it.
class GeodesicFollower {
 public:
  static constexpr double kReplanM = 0.3;
  /// Plans again when needed (see above). False: no path to the goal (or no geodesic view).
  bool update(const Observation& obs);
  /// Geodesic distance left from the body's projection on the path to its end.
  double remaining() const { return remaining_; }
  /// The path (floor points), the body's segment on it and its projection.
  const std::vector<GeodesicView::Point>& path() const { return path_; }
  std::size_t segment() const { return segment_; }
  void reset() { path_.clear(); }

 private:
  std::vector<GeodesicView::Point> path_;
  std::size_t segment_ = 0;
  double remaining_ = 0.0;
  bool project(const Observation& obs);
};

class LowLevelOracleAgent : public Agent {
 public:
  explicit LowLevelOracleAgent(double goal_radius_m = kOracleGoalRadiusM)
      : goal_radius_m_(goal_radius_m) {}
  std::string name() const override { return "oracle-lowlevel"; }
  ActionSpace actionSpace() const override { return ActionSpace::kLowLevel; }
  void reset(const EpisodeStart& start) override;
  Action act(const Observation& obs) override;

 private:
  double goal_radius_m_;
  EpisodeStart start_;
  GeodesicFollower follower_;
};

class WaypointOracleAgent : public Agent {
 public:
  explicit WaypointOracleAgent(double goal_radius_m = kOracleGoalRadiusM)
      : goal_radius_m_(goal_radius_m) {}
  std::string name() const override { return "oracle-waypoint"; }
  ActionSpace actionSpace() const override { return ActionSpace::kWaypoint; }
  void reset(const EpisodeStart& start) override;
  Action act(const Observation& obs) override;

 private:
  static constexpr int kMaxHalvings = 4;
  static constexpr double kSkipM = 0.3;
  double goal_radius_m_;
  EpisodeStart start_;
  GeodesicFollower follower_;
  double shrink_ = 1.0;
};

}  // namespace navbridge::agent
