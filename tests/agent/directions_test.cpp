// MARVAL's direction bins (agent/directions.h): the 36 directions of the discretised panorama
// and STOP.

#include "agent/directions.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navbridge::agent {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

TEST(Directions, RelativeBinsSnapToTheNearestOfThe36) {
  EXPECT_EQ(directionBin(0.0, 0.0), 12);          // ahead, horizon
  EXPECT_EQ(directionBin(29.0 * kDeg, 0.0), 13);  // nearest 30 deg to the right
  EXPECT_EQ(directionBin(14.9 * kDeg, 0.0), 12);
  EXPECT_EQ(directionBin(15.0 * kDeg, 0.0), 13);        // halfway rounds up
  EXPECT_EQ(directionBin(-90.0 * kDeg, 0.0), 12 + 9);   // left = 270 deg
  EXPECT_EQ(directionBin(-14.0 * kDeg, 0.0), 12);       // just left of ahead
  EXPECT_EQ(directionBin(-16.0 * kDeg, 0.0), 12 + 11);  // nearer 330 deg
  EXPECT_EQ(directionBin(M_PI, 0.0), 12 + 6);           // behind
  EXPECT_EQ(directionBin(0.0, 20.0 * kDeg), 24);        // above
  EXPECT_EQ(directionBin(0.0, -20.0 * kDeg), 0);        // below
  EXPECT_EQ(directionBin(0.0, 15.0 * kDeg), 12);        // 15 deg is still the horizon
  EXPECT_EQ(kStopDirectionBin, 36);
  EXPECT_EQ(kDirectionBins, 37);
}

}  // namespace
}  // namespace navbridge::agent
