#include "sim/core/angles.h"

#include <gtest/gtest.h>

namespace navbridge {
namespace {

TEST(Angles, HeadingZeroFacesPlusYAndTurnsClockwise) {
  EXPECT_DOUBLE_EQ(headingOf(0.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(headingOf(1.0, 0.0), kPi / 2);
  EXPECT_DOUBLE_EQ(headingOf(0.0, -1.0), kPi);
  EXPECT_DOUBLE_EQ(headingOf(-1.0, 0.0), 3 * kPi / 2);
  EXPECT_DOUBLE_EQ(headingOf(0.0, 0.0), 0.0);
  for (double h = 0.0; h < kTwoPi; h += 0.1) {
    EXPECT_NEAR(headingOf(std::sin(h), std::cos(h)), h, 1e-12) << h;
  }
}

TEST(Angles, Wrapping) {
  EXPECT_DOUBLE_EQ(wrapTwoPi(-kPi / 2), 3 * kPi / 2);
  EXPECT_DOUBLE_EQ(wrapTwoPi(kTwoPi), 0.0);
  EXPECT_DOUBLE_EQ(wrapTwoPi(5 * kPi), kPi);
  EXPECT_GE(wrapTwoPi(-1e-20), 0.0);
  EXPECT_LT(wrapTwoPi(-1e-20), kTwoPi);
  EXPECT_DOUBLE_EQ(wrapPi(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrapPi(-kPi), kPi);
  EXPECT_NEAR(wrapPi(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(elevationOf(1.0, 0.0, 1.0), kPi / 4, 1e-15);
  EXPECT_DOUBLE_EQ(degToRad(180.0), kPi);
  EXPECT_DOUBLE_EQ(radToDeg(kPi / 2), 90.0);
}

}  // namespace
}  // namespace navbridge
