#pragma once

// What blocks a body, and what blocks the view, in a procedural house: 2-D footprints per storey.
//
// The navigation graph's edge rule is analytic and 2-D: a body of radius r (0.2 m) passes along
// a segment of one storey iff the segment keeps at least r from the footprint of every wall,
// object, stair step, railing and floor opening of that storey. Door frames are above head height
// and block nothing.
//
// A segment along the staircase (on its centre line, from the foot to the head) is checked
// against the walls, railings and objects of both storeys, but only where the body is level with
// them: at a point of the flight the body occupies the heights from the tread under it to
// kBodyHeightM above, and an obstacle counts on the part of the segment where that range meets
// the obstacle's own heights. (So the railing across the top of the opening, which the climbing
// body passes beneath, and a plant under the upper landing do not block the flight.) The steps it
// climbs and the opening it rises through never count.
//
// Line of sight at camera height h (1.5 m) on one storey is blocked by every footprint whose top
// is above the floor by more than h (walls, tall furniture, the high steps).
//
// Frame W, metres. Immutable after construction; const methods may be called concurrently.

#include <optional>
#include <utility>
#include <vector>

#include "bridge/authoring/worldgen/geometry.h"
#include "bridge/authoring/worldgen/house.h"

namespace navbridge::bridge::worldgen {

enum class ObstacleKind { kWall, kObject, kStep, kRailing, kOpening };

/// Height of the body for the staircase rule, m.
constexpr double kBodyHeightM = 1.8;

struct Obstacle {
  Box2 box;
  ObstacleKind kind = ObstacleKind::kWall;
  int floor = 0;       ///< storey index.
  double top_m = 0.0;  ///< height of its top above that storey's floor (0 for an opening).
  double z_min = 0.0;  ///< its lowest and highest points in W, m.
  double z_max = 0.0;
};

class ObstacleMap {
 public:
  /// The obstacles of a house: walls, steps and railings from house.structure, objects from
  /// house.objects, openings from house.openings.
  explicit ObstacleMap(const House& house);

  const std::vector<Obstacle>& obstacles() const { return obstacles_; }

  /// Distance from p to the nearest obstacle of `floor` (a large number when there is none).
  double clearance(const Eigen::Vector2d& p, int floor) const;
  /// Distance from the segment [a, b] on `floor` to its nearest obstacle.
  double segmentClearance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int floor) const;
  /// Distance from a segment on the staircase's centre line to the obstacles level with the body
  /// (see above); a large number for a house without stairs.
  double stairSegmentClearance(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;
  /// The part of the flight where a body on the stairs is level with heights [z_lo, z_hi]: an
  /// interval [s0, s1] of distances along the centre line from the first riser (may be empty,
  /// s0 > s1; unbounded ends are +-1e9).
  std::pair<double, double> levelSpan(double z_lo, double z_hi) const;
  /// Whether the segment [a, b] on `floor` misses every obstacle taller than `eye_m`.
  bool lineOfSight(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int floor,
                   double eye_m) const;

 private:
  std::vector<Obstacle> obstacles_;
  std::optional<Staircase> stairs_;
  double stairs_z0_ = 0.0;  ///< floor height at the foot of the stairs, m.
};

}  // namespace navbridge::bridge::worldgen
