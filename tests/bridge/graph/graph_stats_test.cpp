// Graph statistics (bridge/graph/graph_stats.h) on the 4x3 grid, whose values are known.

#include "bridge/graph/graph_stats.h"

#include <gtest/gtest.h>

// Both statistics structs in one file: graph building's is BuiltGraphStats.
#include "bridge/authoring/graph_build.h"
#include "tests/common/graph_fixtures.h"

namespace navbridge::bridge {
namespace {

TEST(GraphStats, TheGridHasItsKnownCounts) {
  const auto g = navbridge::testing::makeGrid4x3();
  const GraphStats s = computeGraphStats(*g);
  EXPECT_EQ(s.name, "grid");
  EXPECT_EQ(s.viewpoints, 12);
  EXPECT_EQ(s.included, 12);
  EXPECT_EQ(s.edges, 17);  // 3 x 3 across, 4 x 2 up
  EXPECT_DOUBLE_EQ(s.edge_mean_m, 1.0);
  EXPECT_DOUBLE_EQ(s.edge_median_m, 1.0);
  EXPECT_DOUBLE_EQ(s.degree_mean, 34.0 / 12.0);
  EXPECT_DOUBLE_EQ(s.degree_median, 3.0);
  NavGraphSet set;
  set.add(navbridge::testing::makeGrid4x3("a"));
  set.add(navbridge::testing::makeGrid4x3("b"));
  const GraphStats all = computeGraphStats(set);
  EXPECT_EQ(all.name, "all");
  EXPECT_EQ(all.edges, 34);
  EXPECT_EQ(all.viewpoints, 24);
  const BuiltGraphStats built;  // graph building's own statistics type
  EXPECT_EQ(built.nodes, 0);
}

}  // namespace
}  // namespace navbridge::bridge
