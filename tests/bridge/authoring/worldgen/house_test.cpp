// The procedural house's plain data (bridge/authoring/worldgen/house.h): the names written to
// objects.json and the mesh, and the staircase's treads.

#include "bridge/authoring/worldgen/house.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace navbridge::bridge::worldgen {
namespace {

TEST(House, RoomTypesHaveTheirObjectsJsonNames) {
  EXPECT_STREQ(roomTypeName(RoomType::kBedroom), "bedroom");
  EXPECT_STREQ(roomTypeName(RoomType::kBathroom), "bathroom");
  EXPECT_STREQ(roomTypeName(RoomType::kKitchen), "kitchen");
  EXPECT_STREQ(roomTypeName(RoomType::kLivingRoom), "living_room");
  EXPECT_STREQ(roomTypeName(RoomType::kDiningRoom), "dining_room");
  EXPECT_STREQ(roomTypeName(RoomType::kOffice), "office");
  EXPECT_STREQ(roomTypeName(RoomType::kHallway), "hallway");
}

TEST(House, StructureKindsNameTheirMeshesAndRailingsAreStairs) {
  EXPECT_STREQ(structureKindName(StructureKind::kFloor), "floor");
  EXPECT_STREQ(structureKindName(StructureKind::kCeiling), "ceiling");
  EXPECT_STREQ(structureKindName(StructureKind::kWall), "wall");
  EXPECT_STREQ(structureKindName(StructureKind::kStairs), "stairs");
  EXPECT_STREQ(structureKindName(StructureKind::kRailing), "stairs");
  EXPECT_STREQ(structureKindName(StructureKind::kDoorFrame), "door_frame");
}

TEST(Staircase, TreadHeightsClimbOneRiseARun) {
  Staircase s;
  s.risers = 4;
  s.rise_m = 0.2;
  s.run_m = 0.3;
  EXPECT_DOUBLE_EQ(s.lengthM(), 0.9);    // three treads
  EXPECT_EQ(s.treadHeight(-0.01), 0.0);  // before the first riser: the lower floor
  EXPECT_DOUBLE_EQ(s.treadHeight(0.0), 0.2);
  EXPECT_DOUBLE_EQ(s.treadHeight(0.29), 0.2);
  EXPECT_DOUBLE_EQ(s.treadHeight(0.31), 0.4);
  EXPECT_DOUBLE_EQ(s.treadHeight(0.61), 0.6);
  EXPECT_DOUBLE_EQ(s.treadHeight(0.91), 0.8);  // past the last tread: the upper floor
  EXPECT_DOUBLE_EQ(s.treadHeight(50.0), 0.8);
  double last = -1.0;
  for (double d = -0.5; d < 2.0; d += 0.01) {
    EXPECT_GE(s.treadHeight(d), last);
    last = s.treadHeight(d);
  }
}

TEST(Staircase, PointsAlongTheCentreLine) {
  Staircase s;
  s.axis_start = {2, 3};
  s.direction = {0, -1};
  EXPECT_EQ(s.pointAt(0.0), Eigen::Vector2d(2, 3));
  EXPECT_EQ(s.pointAt(1.5), Eigen::Vector2d(2, 1.5));
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
