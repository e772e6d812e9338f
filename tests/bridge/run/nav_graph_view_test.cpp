// The navigation graph seen through the agent API (bridge/run/nav_graph_view.h): shortest
// paths and distances by viewpoint id, and unknown ids.

#include "bridge/run/nav_graph_view.h"

#include <gtest/gtest.h>

#include "tests/common/graph_fixtures.h"

namespace navbridge::bridge {
namespace {

namespace fx = navbridge::testing;

TEST(NavGraphView, PathsAndDistancesByViewpointId) {
  const auto graph = fx::makeGrid4x3();  // node (x, y) is x + 4 y, 1 m apart
  const NavGraphView view(*graph);
  const std::vector<std::string> path = view.shortestPath(fx::vpId(0), fx::vpId(3));
  EXPECT_EQ(path, (std::vector<std::string>{fx::vpId(0), fx::vpId(1), fx::vpId(2), fx::vpId(3)}));
  EXPECT_DOUBLE_EQ(view.distance(fx::vpId(0), fx::vpId(3)), 3.0);
  EXPECT_DOUBLE_EQ(view.distance(fx::vpId(0), fx::vpId(11)), 5.0);  // 3 across, 2 up
  EXPECT_EQ(view.shortestPath(fx::vpId(5), fx::vpId(5)), std::vector<std::string>{fx::vpId(5)});
  EXPECT_EQ(view.distance(fx::vpId(5), fx::vpId(5)), 0.0);
}

TEST(NavGraphView, UnknownIdsGiveNoPathAndAnInfiniteDistance) {
  const auto graph = fx::makeGrid4x3();
  const NavGraphView view(*graph);
  EXPECT_TRUE(view.shortestPath("nowhere", fx::vpId(3)).empty());
  EXPECT_TRUE(view.shortestPath(fx::vpId(3), "nowhere").empty());
  EXPECT_EQ(view.distance("nowhere", fx::vpId(3)), kInfDistance);
  EXPECT_EQ(view.distance(fx::vpId(3), ""), kInfDistance);
}

}  // namespace
}  // namespace navbridge::bridge
