#pragma once

// Plane geometry for the world generator: oriented rectangles and distances to them.
//
// Everything is in the x-y plane of the world frame W, metres. A Box2 is a rectangle with centre
// `center`, half extents `half` along its own axes, and rotation `yaw_rad` about +z
// (counter-clockwise seen from above), the convention of objects.json.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace navbridge::bridge::worldgen {

struct Box2 {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d half = Eigen::Vector2d::Zero();  ///< half extents along the box axes, m.
  double yaw_rad = 0.0;

  /// The axis-aligned rectangle [lo, hi].
  static Box2 fromAligned(const Eigen::AlignedBox2d& box);
  /// `p` (in W) in the box's own frame (centre at the origin, axes along the box).
  Eigen::Vector2d toLocal(const Eigen::Vector2d& p) const;
  /// The box grown by `margin` on every side.
  Box2 inflated(double margin) const;
  /// The axis-aligned bounding rectangle in W.
  Eigen::AlignedBox2d bounds() const;
};

/// Distance from a point to the filled rectangle (0 inside).
double pointBoxDistance(const Eigen::Vector2d& p, const Box2& box);

/// Distance from the segment [a, b] to the filled rectangle (0 when they intersect).
double segmentBoxDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Box2& box);

/// Distance from a point to the segment [a, b].
double pointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                            const Eigen::Vector2d& b);

/// Whether two filled rectangles overlap (separating-axis test; touching counts as overlap).
bool boxesOverlap(const Box2& a, const Box2& b);

}  // namespace navbridge::bridge::worldgen
