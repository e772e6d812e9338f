// Localising a body onto the graph (bridge/motion/localiser.h): the nearest visible included
// node within the radius, else off-graph to the nearest visible node, else to the nearest node.

#include "bridge/motion/localiser.h"

#include <gtest/gtest.h>

#include "sim/collision.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/scene_fixtures.h"

namespace navbridge::bridge {
namespace {

using Eigen::Vector3d;
namespace fx = navbridge::testing;

// A floor with a wall across x at y = 3 (2.5 m high, y in [2.9, 3.1]) and a closed booth
// x in [3, 4.5], y in [-1, 1], z in [0.5, 2] that a camera inside sees nothing out of.
sim::Scene scene() {
  return fx::SceneBuilder()
      .floorRect(-5, -5, 5, 10, 0.0)
      .wallAlongX(-5, 5, 3.0, 0.2, 0.0, 2.5, fx::kWallObjectId)
      .box({3.0, -1.0, 0.5}, {4.5, 1.0, 2.0}, 8)
      .build("localiser");
}

// Camera centres 1.5 m above the floor: n0 (0, 0), n1 (0.5, 0), n2 (0, 3.4) behind the wall,
// n3 (0.1, 0.1) excluded.
std::unique_ptr<NavGraph> graph() {
  return fx::makeGraph("loc", {{0, 0, 1.5}, {0.5, 0, 1.5}, {0, 3.4, 1.5}, {0.1, 0.1, 1.5}},
                       {{0, 1}, {1, 2}}, {3});
}

// The body's floor point and its camera 1.25 m above it.
Localisation at(const Localiser& l, double x, double y) {
  return l.localise({x, y, 0.0}, {x, y, 1.25});
}

class LocaliserTest : public ::testing::Test {
 protected:
  sim::Scene scene_ = scene();
  sim::CollisionWorld collision_{scene_};
  std::unique_ptr<NavGraph> graph_ = graph();
};

TEST_F(LocaliserTest, TheNearestIncludedVisibleNodeWithinTheRadius) {
  const Localiser l(*graph_, &collision_);
  const Localisation a = at(l, 0.2, 0.0);  // the excluded n3 is nearer
  EXPECT_EQ(a.node, 0);
  EXPECT_FALSE(a.off_graph);
  EXPECT_TRUE(a.visible);
  EXPECT_NEAR(a.distance_m, 0.2, 1e-12);
  EXPECT_EQ(at(l, 0.4, 0.0).node, 1);
  EXPECT_EQ(at(l, 0.25, 0.0).node, 0);  // a tie goes to the lower index
  // On the far side of the wall n2 is the one in reach.
  const Localisation b = at(l, 0.0, 4.0);
  EXPECT_EQ(b.node, 2);
  EXPECT_FALSE(b.off_graph);
  EXPECT_NEAR(b.distance_m, 0.6, 1e-12);
}

TEST_F(LocaliserTest, ANodeBehindAWallDoesNotCount) {
  // 0.7 m from n2 but the wall is between them; n0 is 2.7 m away but in sight.
  const Localiser l(*graph_, &collision_);
  const Localisation a = at(l, 0.0, 2.7);
  EXPECT_EQ(a.node, 0);
  EXPECT_TRUE(a.off_graph);
  EXPECT_TRUE(a.visible);
  EXPECT_NEAR(a.distance_m, 2.7, 1e-12);
  // With a larger radius n0 is within it: not off-graph.
  const Localiser wide(*graph_, &collision_, 3.0);
  const Localisation b = at(wide, 0.0, 2.7);
  EXPECT_EQ(b.node, 0);
  EXPECT_FALSE(b.off_graph);
  // Without a scene every node is visible: the nearest, n2.
  const Localiser blind(*graph_, nullptr);
  const Localisation c = at(blind, 0.0, 2.7);
  EXPECT_EQ(c.node, 2);
  EXPECT_FALSE(c.off_graph);
  EXPECT_NEAR(c.distance_m, 0.7, 1e-12);
}

TEST_F(LocaliserTest, FarFromEveryNodeIsOffGraphToTheNearestVisible) {
  const Localiser l(*graph_, &collision_);
  const Localisation a = at(l, -3.0, 0.0);
  EXPECT_EQ(a.node, 0);
  EXPECT_TRUE(a.off_graph);
  EXPECT_TRUE(a.visible);
  EXPECT_NEAR(a.distance_m, 3.0, 1e-12);
}

TEST_F(LocaliserTest, SeeingNoNodeGivesTheNearestAndSaysSo) {
  const Localiser l(*graph_, &collision_);
  const Localisation a = at(l, 3.75, 0.0);  // the camera is inside the booth
  EXPECT_EQ(a.node, 1);
  EXPECT_TRUE(a.off_graph);
  EXPECT_FALSE(a.visible);
  EXPECT_NEAR(a.distance_m, 3.25, 1e-12);
}

}  // namespace
}  // namespace navbridge::bridge
