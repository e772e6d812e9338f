// Plane geometry of the world generator (bridge/authoring/worldgen/geometry.h): oriented
// rectangles and the distances to them, on boxes whose answers are known.

#include "bridge/authoring/worldgen/geometry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navbridge::bridge::worldgen {
namespace {

using Eigen::Vector2d;
constexpr double kPi = 3.14159265358979323846;

// A 4 x 2 box centred at (1, 1), turned by `yaw` counter-clockwise.
Box2 box(double yaw = 0.0) {
  Box2 b;
  b.center = {1, 1};
  b.half = {2, 1};
  b.yaw_rad = yaw;
  return b;
}

TEST(Box2, FromAlignedAndBounds) {
  const Box2 b = Box2::fromAligned(Eigen::AlignedBox2d(Vector2d(-1, 0), Vector2d(3, 2)));
  EXPECT_EQ(b.center, Vector2d(1, 1));
  EXPECT_EQ(b.half, Vector2d(2, 1));
  EXPECT_EQ(b.yaw_rad, 0.0);
  EXPECT_TRUE(b.bounds().min().isApprox(Vector2d(-1, 0)));
  EXPECT_TRUE(b.bounds().max().isApprox(Vector2d(3, 2)));
  // A quarter turn swaps the extents.
  const Eigen::AlignedBox2d q = box(kPi / 2).bounds();
  EXPECT_TRUE(q.min().isApprox(Vector2d(0, -1)));
  EXPECT_TRUE(q.max().isApprox(Vector2d(2, 3)));
  // At 45 degrees the bounds grow to (2 + 1) / sqrt(2) on both axes.
  const double h = 3.0 / std::sqrt(2.0);
  EXPECT_TRUE(box(kPi / 4).bounds().sizes().isApprox(Vector2d(2 * h, 2 * h)));
  const Box2 grown = b.inflated(0.5);
  EXPECT_EQ(grown.half, Vector2d(2.5, 1.5));
  EXPECT_EQ(grown.center, b.center);
}

TEST(Box2, ToLocalTurnsWithTheBox) {
  EXPECT_TRUE(box().toLocal({3, 1}).isApprox(Vector2d(2, 0)));
  // Turned a quarter counter-clockwise, the box's +x axis points along +y in W.
  EXPECT_TRUE(box(kPi / 2).toLocal({1, 3}).isApprox(Vector2d(2, 0)));
  EXPECT_TRUE(box(kPi / 2).toLocal({0, 1}).isApprox(Vector2d(0, 1)));
}

TEST(Distances, PointToBox) {
  EXPECT_EQ(pointBoxDistance({1, 1}, box()), 0.0);
  EXPECT_EQ(pointBoxDistance({3, 2}, box()), 0.0);  // on a corner
  EXPECT_DOUBLE_EQ(pointBoxDistance({5, 1}, box()), 2.0);
  EXPECT_DOUBLE_EQ(pointBoxDistance({1, -1.5}, box()), 1.5);
  EXPECT_DOUBLE_EQ(pointBoxDistance({6, 6}, box()), 5.0);  // (3, 4) from the corner (3, 2)
  // Turned a quarter the box covers x in [0, 2], y in [-1, 3].
  EXPECT_NEAR(pointBoxDistance({5, 1}, box(kPi / 2)), 3.0, 1e-12);
  EXPECT_NEAR(pointBoxDistance({1, 5}, box(kPi / 2)), 2.0, 1e-12);
}

TEST(Distances, PointToSegment) {
  EXPECT_DOUBLE_EQ(pointSegmentDistance({1, 2}, {0, 0}, {2, 0}), 2.0);
  EXPECT_DOUBLE_EQ(pointSegmentDistance({-3, 4}, {0, 0}, {2, 0}), 5.0);  // to the end
  EXPECT_DOUBLE_EQ(pointSegmentDistance({5, 4}, {0, 0}, {2, 0}), 5.0);
  EXPECT_DOUBLE_EQ(pointSegmentDistance({3, 4}, {0, 0}, {0, 0}), 5.0);  // a point segment
  EXPECT_EQ(pointSegmentDistance({1, 0}, {0, 0}, {2, 0}), 0.0);
}

TEST(Distances, SegmentToBox) {
  EXPECT_EQ(segmentBoxDistance({-5, 1}, {5, 1}, box()), 0.0);         // through it
  EXPECT_EQ(segmentBoxDistance({0, 0.5}, {0.5, 1}, box()), 0.0);      // inside
  EXPECT_DOUBLE_EQ(segmentBoxDistance({-5, 3}, {5, 3}, box()), 1.0);  // parallel, above
  EXPECT_DOUBLE_EQ(segmentBoxDistance({5, -5}, {5, 5}, box()), 2.0);
  // Nearest at a corner of the box: (3, 2) to the line x + y = 7 is 2 / sqrt(2).
  EXPECT_NEAR(segmentBoxDistance({7, 0}, {0, 7}, box()), std::sqrt(2.0), 1e-12);
  // Nearest at an end of the segment.
  EXPECT_DOUBLE_EQ(segmentBoxDistance({6, 1}, {9, 1}, box()), 3.0);
  // The turned box (x in [0, 2], y in [-1, 3]).
  EXPECT_EQ(segmentBoxDistance({1, -5}, {1, 5}, box(kPi / 2)), 0.0);
  EXPECT_NEAR(segmentBoxDistance({2.5, -5}, {2.5, 5}, box(kPi / 2)), 0.5, 1e-12);
}

TEST(Overlap, SeparatingAxes) {
  Box2 other;
  other.half = {0.5, 0.5};
  other.center = {4, 1};
  EXPECT_FALSE(boxesOverlap(box(), other));
  other.center = {3.5, 1};  // touching
  EXPECT_TRUE(boxesOverlap(box(), other));
  other.center = {3.4, 2.4};
  EXPECT_TRUE(boxesOverlap(box(), other));
  // Corner to corner: aligned they overlap, turned 45 degrees the small one clears the corner.
  other.center = {3.6, 2.6};
  EXPECT_TRUE(boxesOverlap(box(), other.inflated(0.2)));
  other.yaw_rad = kPi / 4;
  other.center = {3.75, 2.75};
  EXPECT_FALSE(boxesOverlap(box(), other));
  EXPECT_TRUE(boxesOverlap(box(kPi / 3), box(kPi / 3)));
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
