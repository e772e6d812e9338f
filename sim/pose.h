#pragma once

// Planar poses of an upright robot body, and their conversion to rigid transforms.
//
// The body frame B: origin on the body's vertical axis at the bottom of the body (the floor point
// it stands on), +z up, +y forward (along the heading), +x to the right. A pose X_WB places B in
// the world frame W (z up, metres). The heading h follows sim/core/angles.h: 0 faces +y, increasing
// clockwise seen from above, so B's forward axis is (sin h, cos h, 0) in W and the rotation R_WB
// is the rotation by -h about +z.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/core/angles.h"

namespace navbridge::sim {

/// Position of the body origin in W (metres) and its heading (radians, navbridge convention).
struct PlanarPose {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  double heading_rad = 0.0;

  Eigen::Vector3d p_WB() const { return {x_m, y_m, z_m}; }
};

/// The rigid transform X_WB of an upright body at `pose`.
inline Eigen::Isometry3d toIsometry(const PlanarPose& pose) {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.linear() = Eigen::AngleAxisd(-pose.heading_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WB.translation() = pose.p_WB();
  return X_WB;
}

/// The planar pose of X_WB: its translation and the heading of its forward axis (+y of B)
/// projected on the x-y plane, wrapped into [0, 2*pi). Any tilt of X_WB is dropped.
inline PlanarPose toPlanarPose(const Eigen::Isometry3d& X_WB) {
  const Eigen::Vector3d forward_W = X_WB.linear().col(1);
  PlanarPose pose;
  pose.x_m = X_WB.translation().x();
  pose.y_m = X_WB.translation().y();
  pose.z_m = X_WB.translation().z();
  pose.heading_rad = headingOf(forward_W.x(), forward_W.y());
  return pose;
}

/// The unit horizontal direction of heading `heading_rad` in W: (sin h, cos h, 0).
inline Eigen::Vector3d headingDirection(double heading_rad) {
  return {std::sin(heading_rad), std::cos(heading_rad), 0.0};
}

}  // namespace navbridge::sim
