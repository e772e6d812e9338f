// What blocks a body and the view in a procedural house (bridge/authoring/worldgen/obstacles.h),
// on a hand-made two-storey house: which structure counts, clearances, line of sight by height,
// and the staircase rule (an obstacle counts only where the climbing body is level with it).

#include "bridge/authoring/worldgen/obstacles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <tuple>

namespace navbridge::bridge::worldgen {
namespace {

using Eigen::AlignedBox3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kFar = 1e8;  // clearances at least this large mean "nothing there"

StructureBox structure(StructureKind kind, int floor, const Vector3d& lo, const Vector3d& hi) {
  return {kind, floor, AlignedBox3d(lo, hi)};
}

HouseObject object(int id, int floor, const Vector3d& center, const Vector3d& size,
                   double yaw = 0.0) {
  HouseObject o;
  o.info.id = id;
  o.info.label = "table";
  o.info.center = center;
  o.info.size = size;
  o.info.yaw = yaw;
  o.floor = floor;
  return o;
}

// Storeys at z = 0 and z = 3. Floor 0: a wall along y at x = 0, a 0.8 m table at (3, 2), a
// 2 m wardrobe at (3, 4), a step of the flight; floor 1: a railing and the opening over the
// flight. Floor slabs, ceilings and door frames block nothing. The flight runs along +x from
// (5, 1), 16 risers of 0.1875 m, treads 0.27 m deep.
House house(bool with_stairs) {
  House h;
  h.levels = {{0.0, 2.8}, {3.0, 2.8}};
  h.structure = {
      structure(StructureKind::kWall, 0, {0, 0, 0}, {0.12, 5, 2.8}),
      structure(StructureKind::kFloor, 0, {0, 0, -0.2}, {10, 5, 0}),
      structure(StructureKind::kCeiling, 0, {0, 0, 2.8}, {10, 5, 3.0}),
      structure(StructureKind::kDoorFrame, 0, {1, 1, 2.05}, {2, 1.12, 2.8}),
      structure(StructureKind::kStairs, 0, {5, 0.5, 0}, {5.27, 1.5, 0.1875}),
      structure(StructureKind::kRailing, 1, {5, 1.5, 3.0}, {9.05, 1.55, 4.0}),
  };
  h.openings = {{1, Eigen::AlignedBox2d(Vector2d(5, 0.5), Vector2d(9.05, 1.5))}};
  h.objects = {object(0, 0, {3, 2, 0.4}, {1, 0.6, 0.8}), object(1, 0, {3, 4, 1.0}, {1, 0.6, 2.0})};
  if (with_stairs) {
    Staircase s;
    s.axis_start = {5, 1};
    s.direction = {1, 0};
    s.risers = 16;
    s.rise_m = 0.1875;
    s.run_m = 0.27;
    h.stairs = s;
  }
  return h;
}

TEST(ObstacleMap, WallsStepsRailingsOpeningsAndObjectsCount) {
  const ObstacleMap map(house(false));
  std::map<ObstacleKind, int> kinds;
  for (const Obstacle& o : map.obstacles()) ++kinds[o.kind];
  EXPECT_EQ(kinds, (std::map<ObstacleKind, int>{{ObstacleKind::kWall, 1},
                                                {ObstacleKind::kStep, 1},
                                                {ObstacleKind::kRailing, 1},
                                                {ObstacleKind::kOpening, 1},
                                                {ObstacleKind::kObject, 2}}));
  for (const Obstacle& o : map.obstacles()) {
    if (o.kind == ObstacleKind::kWall) {
      EXPECT_DOUBLE_EQ(o.top_m, 2.8);
    }
    if (o.kind == ObstacleKind::kRailing) {
      EXPECT_EQ(o.floor, 1);
      EXPECT_DOUBLE_EQ(o.top_m, 1.0);  // above its storey's floor
      EXPECT_DOUBLE_EQ(o.z_min, 3.0);
      EXPECT_DOUBLE_EQ(o.z_max, 4.0);
    }
    if (o.kind == ObstacleKind::kOpening) {
      EXPECT_EQ(o.top_m, 0.0);
    }
  }
}

TEST(ObstacleMap, ClearancesArePerStorey) {
  const ObstacleMap map(house(false));
  EXPECT_NEAR(map.clearance({1, 3}, 0), 0.88, 1e-12);   // to the wall's face at x = 0.12
  EXPECT_NEAR(map.clearance({3, 1.2}, 0), 0.5, 1e-12);  // to the table's edge at y = 1.7
  EXPECT_EQ(map.clearance({3, 2}, 0), 0.0);
  EXPECT_NEAR(map.clearance({1, 3}, 1), std::hypot(4.0, 1.45), 1e-12);  // the railing
  EXPECT_GT(map.clearance({1, 3}, 2), kFar);  // a storey with nothing on it
  // The door frame over (1.5, 1.06) blocks nothing, nor the floor slab under everything: the
  // nearest is the table's corner (2.5, 1.7).
  EXPECT_NEAR(map.clearance({1.5, 1.06}, 0), std::hypot(1.0, 0.64), 1e-12);
  EXPECT_EQ(map.segmentClearance({1, 2}, {4.5, 2}, 0), 0.0);  // through the table
  EXPECT_NEAR(map.segmentClearance({1, 1}, {4, 1}, 0), 0.7, 1e-12);
  EXPECT_NEAR(map.segmentClearance({1, 1}, {4, 1}, 1), 1.0, 1e-12);  // to the opening
}

TEST(ObstacleMap, LineOfSightIsBlockedOnlyByWhatIsTallerThanTheEye) {
  const ObstacleMap map(house(false));
  EXPECT_TRUE(map.lineOfSight({1, 2}, {4.5, 2}, 0, 1.5));   // over the table
  EXPECT_FALSE(map.lineOfSight({1, 2}, {4.5, 2}, 0, 0.5));  // a low eye
  EXPECT_FALSE(map.lineOfSight({1, 4}, {4.5, 4}, 0, 1.5));  // the wardrobe
  EXPECT_FALSE(map.lineOfSight({-1, 2}, {1, 2}, 0, 1.5));   // the wall
  EXPECT_TRUE(map.lineOfSight({1, 4}, {4.5, 4}, 1, 1.5));   // upstairs there is no wardrobe
  EXPECT_TRUE(map.lineOfSight({5, 1}, {9, 1}, 1, 1.5));     // an opening hides nothing
}

TEST(ObstacleMap, WithoutStairsThereIsNoFlight) {
  const ObstacleMap map(house(false));
  EXPECT_GT(map.stairSegmentClearance({5, 1}, {9, 1}), kFar);
  const auto [s0, s1] = map.levelSpan(0.0, 1.0);
  EXPECT_GT(s0, s1);
}

TEST(ObstacleMap, TheFlightIsLevelWithWhatTheClimbingBodyMeets) {
  const ObstacleMap map(house(true));
  // Heights 0-0.8 (the table): the body is level with them while its feet are below 0.8 m,
  // on the lower floor or treads 1-4 (0.1875 m each): up to 4 treads along the flight.
  auto [s0, s1] = map.levelSpan(0.0, 0.8);
  EXPECT_LT(s0, -1e8);
  EXPECT_NEAR(s1, 4 * 0.27, 1e-12);
  // The railing (3-4 m): from the tread whose height is above 3 - 1.8 m (tread 7) to the top.
  std::tie(s0, s1) = map.levelSpan(3.0, 4.0);
  EXPECT_NEAR(s0, 6 * 0.27, 1e-12);
  EXPECT_GT(s1, 1e8);
  // Far above the body everywhere.
  std::tie(s0, s1) = map.levelSpan(10.0, 11.0);
  EXPECT_GT(s0, s1);
}

TEST(ObstacleMap, StairSegmentsIgnoreWhatTheBodyPassesAboveOrBelow) {
  House h = house(true);
  // A plant on the centre line under the upper part of the flight (s = 3.5 m, treads at 2.4 m)
  // does not block the flight; the same plant at its foot (s = 0.5 m) does.
  h.objects = {object(0, 0, {8.5, 1, 0.4}, {0.3, 0.3, 0.8})};
  const ObstacleMap high(h);
  EXPECT_EQ(high.segmentClearance({5, 1}, {9.05, 1}, 0), 0.0);  // the 2-D rule alone would block
  EXPECT_GT(high.stairSegmentClearance({5, 1}, {9.05, 1}), 0.3);
  h.objects = {object(0, 0, {5.5, 1, 0.4}, {0.3, 0.3, 0.8})};
  const ObstacleMap low(h);
  EXPECT_EQ(low.stairSegmentClearance({5, 1}, {9.05, 1}), 0.0);
  // The steps climbed and the opening risen through never count; the railing beside the flight
  // does (0.5 m from the centre line).
  h.objects.clear();
  const ObstacleMap bare(h);
  EXPECT_NEAR(bare.stairSegmentClearance({5, 1}, {9.05, 1}), 0.5, 1e-12);
  EXPECT_GT(bare.stairSegmentClearance({5, 1}, {6, 1}), 0.5);  // the railing is not level there
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
