// Continuous path metrics (bridge/metrics/continuous.h) on paths whose values are known.

#include "bridge/metrics/continuous.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navbridge::bridge {
namespace {

using Path = std::vector<Eigen::Vector3d>;

TEST(Continuous, LengthIsTheSumOfTheSegments) {
  EXPECT_EQ(polyLength({}), 0.0);
  EXPECT_EQ(polyLength({{1, 2, 3}}), 0.0);
  EXPECT_DOUBLE_EQ(polyLength({{0, 0, 0}, {3, 4, 0}, {3, 4, 2}}), 7.0);
}

TEST(Continuous, ResamplingKeepsTheEndsAndTheSpacing) {
  const Path p = resample({{0, 0, 0}, {1, 0, 0}, {1, 1.1, 0}}, 0.5);
  // 2.1 m of path: samples at 0, 0.5, ..., 2.0 m, then the end point.
  ASSERT_EQ(p.size(), 6u);
  EXPECT_EQ(p.front(), Eigen::Vector3d(0, 0, 0));
  EXPECT_TRUE(p[2].isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(p[4].isApprox(Eigen::Vector3d(1, 1, 0)));
  EXPECT_EQ(p.back(), Eigen::Vector3d(1, 1.1, 0));
  for (std::size_t i = 1; i + 1 < p.size(); ++i) EXPECT_NEAR((p[i] - p[i - 1]).norm(), 0.5, 1e-12);
  EXPECT_TRUE(resample({}, 0.5).empty());
  EXPECT_EQ(resample({{2, 2, 2}}, 0.5).size(), 1u);
}

TEST(Continuous, NdtwIsOneOnThePathAndFallsWithDistance) {
  const Path r = resample({{0, 0, 0}, {4, 0, 0}}, 0.25);
  EXPECT_DOUBLE_EQ(euclideanNdtw(r, r, 3.0), 1.0);
  // A parallel path 1 m away: every one of the m reference points is matched at cost 1.
  Path q = r;
  for (auto& p : q) p.y() += 1.0;
  EXPECT_NEAR(euclideanNdtw(q, r, 3.0), std::exp(-1.0 / 3.0), 1e-12);
  Path far = r;
  for (auto& p : far) p.y() += 2.0;
  EXPECT_LT(euclideanNdtw(far, r, 3.0), euclideanNdtw(q, r, 3.0));
}

}  // namespace
}  // namespace navbridge::bridge
