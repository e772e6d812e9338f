// Planar poses (sim/pose.h): heading 0 faces +y and grows clockwise, the body's forward axis is
// +y of B, and toPlanarPose inverts toIsometry.

#include "sim/pose.h"

#include <gtest/gtest.h>

namespace navbridge::sim {
namespace {

using Eigen::Vector3d;

TEST(Pose, TheForwardAxisFollowsTheHeading) {
  EXPECT_TRUE(headingDirection(0.0).isApprox(Vector3d(0, 1, 0)));
  EXPECT_TRUE(headingDirection(kPi / 2).isApprox(Vector3d(1, 0, 0)));  // clockwise: east
  EXPECT_TRUE(headingDirection(kPi).isApprox(Vector3d(0, -1, 0)));
  const PlanarPose p{1.0, 2.0, 0.5, kPi / 2};
  EXPECT_EQ(p.p_WB(), Vector3d(1.0, 2.0, 0.5));
  const Eigen::Isometry3d X_WB = toIsometry(p);
  EXPECT_TRUE(X_WB.translation().isApprox(p.p_WB()));
  // B's +y (forward) is the heading direction, +x (right) is south, +z stays up.
  EXPECT_TRUE(X_WB.linear().col(1).isApprox(headingDirection(p.heading_rad)));
  EXPECT_TRUE(X_WB.linear().col(0).isApprox(Vector3d(0, -1, 0)));
  EXPECT_TRUE(X_WB.linear().col(2).isApprox(Vector3d::UnitZ()));
  // A point 1 m ahead of the body.
  EXPECT_TRUE((X_WB * Vector3d(0, 1, 0)).isApprox(Vector3d(2.0, 2.0, 0.5)));
}

TEST(Pose, ToPlanarPoseInvertsToIsometryAndDropsTilt) {
  for (double h : {0.0, 0.3, 2.0, 3.5, 6.2}) {
    const PlanarPose back = toPlanarPose(toIsometry({-3.0, 4.0, 1.25, h}));
    EXPECT_DOUBLE_EQ(back.x_m, -3.0);
    EXPECT_DOUBLE_EQ(back.y_m, 4.0);
    EXPECT_DOUBLE_EQ(back.z_m, 1.25);
    EXPECT_NEAR(back.heading_rad, h, 1e-12);
  }
  // A negative heading comes back wrapped into [0, 2 pi).
  EXPECT_NEAR(toPlanarPose(toIsometry({0, 0, 0, -kPi / 2})).heading_rad, 3 * kPi / 2, 1e-12);
  // A pitched body keeps the heading of its forward axis' horizontal part.
  Eigen::Isometry3d tilted = toIsometry({0, 0, 0, kPi / 2});
  tilted.linear() = tilted.linear() * Eigen::AngleAxisd(0.4, Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(toPlanarPose(tilted).heading_rad, kPi / 2, 1e-12);
}

}  // namespace
}  // namespace navbridge::sim
