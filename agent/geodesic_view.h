#pragma once

// Privileged geodesics for oracles and experts that act off the graph (the low-level and
// waypoint oracles): the bridge implements this over its planner (bridge/motion/planner.h) for
// the episode in progress, as Habitat's ShortestPathFollower reads the navmesh. Points are floor
// points in metres, Matterport3D frame.

#include <array>
#include <vector>

namespace navbridge::agent {

class GeodesicView {
 public:
  using Point = std::array<double, 3>;
  virtual ~GeodesicView() = default;
  /// The episode's goal floor point.
  virtual Point goal() const = 0;
  /// The shortest walkable path for the body from floor point `from` to the goal, `from`
  /// first, the goal last; empty when the planner finds none. Deterministic in `from`.
  virtual std::vector<Point> pathToGoal(const Point& from) const = 0;
};

}  // namespace navbridge::agent
