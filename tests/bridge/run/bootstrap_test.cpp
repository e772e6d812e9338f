// The shared percentile bootstrap (bridge/run/bootstrap.h): deterministic draws in range, and
// the 95 % interval of known values.

#include "bridge/run/bootstrap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace navbridge::bridge {
namespace {

TEST(Bootstrap, DrawsAreInRangeAndTheSameForTheSameSeed) {
  const auto draws = bootstrapDraws(7, 50, 3);
  ASSERT_EQ(draws.size(), 50u);
  for (const auto& d : draws) {
    ASSERT_EQ(d.size(), 7u);
    for (std::size_t i : d) EXPECT_LT(i, 7u);
  }
  EXPECT_EQ(bootstrapDraws(7, 50, 3), draws);
  EXPECT_NE(bootstrapDraws(7, 50, 4), draws);
  EXPECT_TRUE(bootstrapDraws(7, 0, 3).empty());
  EXPECT_TRUE(bootstrapDraws(7, -1, 3).empty());
}

TEST(Bootstrap, PercentileIntervalInterpolatesAndLeavesNonFiniteValuesOut) {
  std::vector<double> v;
  for (int i = 100; i >= 0; --i) v.push_back(i);  // unsorted on purpose
  v.push_back(std::numeric_limits<double>::quiet_NaN());
  v.push_back(std::numeric_limits<double>::infinity());
  const BootstrapInterval ci = percentileInterval95(v, -1.0);
  EXPECT_DOUBLE_EQ(ci.lo, 2.5);
  EXPECT_DOUBLE_EQ(ci.hi, 97.5);
  const BootstrapInterval none =
      percentileInterval95({std::numeric_limits<double>::quiet_NaN()}, 0.25);
  EXPECT_EQ(none.lo, 0.25);
  EXPECT_EQ(none.hi, 0.25);
}

}  // namespace
}  // namespace navbridge::bridge
