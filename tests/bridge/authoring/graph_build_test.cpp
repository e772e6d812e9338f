// Tests of bridge/graph_build: the walkable floor, the edge rule, the spanning tree, determinism
// and the fit against a bundled world's own graph.

#include "bridge/authoring/graph_build.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "bridge/motion/planner.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::SceneBuilder;

sim::BodySpec vlnce() {
  sim::BodySpec b;  // the defaults are the vlnce body: r 0.1, h 1.5, step 0.2, slope 45
  b.name = "vlnce";
  return b;
}

GraphBuildConfig allRegions() {
  GraphBuildConfig c;
  c.largest_region_only = false;
  return c;
}

struct Built {
  sim::Scene scene;
  sim::CollisionWorld world;
  WalkableGrid grid;
  Built(sim::Scene s, const sim::BodySpec& body, const GraphBuildConfig& c)
      : scene(std::move(s)), world(scene), grid(scene, world, body, c) {}
};

TEST(WalkableGrid, HoleHasNoFloorAndItsRimIsNotWalkable) {
  // The z = 0 floor is the scene's top: not a roof here.
  GraphBuildConfig c = allRegions();
  c.exclude_roofs = false;
  const Built b(navbridge::testing::holeScene(1.2), vlnce(), c);
  // The hole spans x, y in [-0.6, 0.6] x [2.4, 3.6] of the z = 0 floor.
  EXPECT_EQ(b.grid.findWalkable(0.05, 3.05, 0.0, 0.05), -1);
  // Within the body radius of the rim: part of the footprint is over the hole.
  EXPECT_EQ(b.grid.findWalkable(0.05, 3.65, 0.0, 0.05), -1);
  EXPECT_GE(b.grid.findWalkable(0.05, 3.85, 0.0, 0.05), 0);
  EXPECT_GE(b.grid.findWalkable(0.05, 6.05, 0.0, 0.05), 0);
  // The basement under the hole is floor too (2 m of headroom there).
  EXPECT_GE(b.grid.findWalkable(0.05, 3.05, -2.0, 0.05), 0);
}

TEST(WalkableGrid, StepsWithinTheStepHeightJoinRegionsAndHigherOnesDoNot) {
  for (const double h : {0.15, 0.4}) {
    const Built b(navbridge::testing::ledgeScene(h), vlnce(), allRegions());
    const int low = b.grid.findWalkable(0.05, 0.05, 0.0, 0.05);
    const int high = b.grid.findWalkable(0.05, 4.05, h, 0.05);
    ASSERT_GE(low, 0) << h;
    ASSERT_GE(high, 0) << h;
    if (h < 0.2) {
      EXPECT_EQ(b.grid.cell(low).region, b.grid.cell(high).region) << h;
    } else {
      EXPECT_NE(b.grid.cell(low).region, b.grid.cell(high).region) << h;
    }
  }
}

TEST(WalkableGrid, DroppedRegionsSayWhereTheyAreAndHowLarge) {
  // Two floors apart: 8 x 8 m kept, a 2 x 3 m island 2 m to its east dropped.
  const sim::Scene scene = navbridge::testing::SceneBuilder()
                               .floorRect(0, 0, 8, 8, 0.0)
                               .floorRect(10, 1, 12, 4, 0.0)
                               .build("two_floors");
  GraphBuildConfig c;
  c.exclude_roofs = false;
  const Built b(scene, vlnce(), c);
  ASSERT_EQ(b.grid.droppedRegions().size(), 1u);
  const DroppedRegion& r = b.grid.droppedRegions()[0];
  EXPECT_NEAR(r.area_m2, b.grid.droppedAreaM2(), 1e-9);
  // The body's radius keeps the rim: somewhat under 2 x 3 m.
  EXPECT_GT(r.area_m2, 3.0);
  EXPECT_LT(r.area_m2, 6.0);
  EXPECT_NEAR(r.centroid_W.x(), 11.0, 0.1);
  EXPECT_NEAR(r.centroid_W.y(), 2.5, 0.1);
  EXPECT_GT(r.min_W.x(), 10.0);
  EXPECT_LT(r.max_W.y(), 4.0);
  EXPECT_TRUE(Built(scene, vlnce(), allRegions()).grid.droppedRegions().empty());
}

TEST(WalkableGrid, SlopesUpToTheMaxSlopeAreWalkable) {
  {
    const Built b(navbridge::testing::rampScene(degToRad(30.0)), vlnce(), allRegions());
    EXPECT_GE(b.grid.findWalkable(0.05, 1.55, 0.55 * std::tan(degToRad(30.0)), 0.1), 0);
  }
  {
    const Built b(navbridge::testing::rampScene(degToRad(60.0)), vlnce(), allRegions());
    EXPECT_EQ(b.grid.findWalkable(0.05, 1.15, 0.15 * std::tan(degToRad(60.0)), 0.1), -1);
  }
}

TEST(WalkableGrid, ClearanceOfTheBodyAndHeadroom) {
  const Built b(navbridge::testing::houseScene(), vlnce(), GraphBuildConfig{});
  EXPECT_EQ(b.grid.findWalkable(1.55, 1.55, 0.0, 0.05), -1);  // under / on the bed: no
  EXPECT_EQ(b.grid.findWalkable(4.05, 1.05, 0.0, 0.05), -1);  // inside the interior wall
  EXPECT_EQ(b.grid.findWalkable(6.05, 2.15, 0.0, 0.05), -1);  // under the hanging lamp
  EXPECT_GE(b.grid.findWalkable(4.05, 2.95, 0.0, 0.05), 0);   // in the doorway
  EXPECT_GE(b.grid.findWalkable(3.05, 4.55, 0.0, 0.05), 0);
  // The roof (the ceiling's top) is not floor; the only region is the house's floor.
  EXPECT_EQ(b.grid.findWalkable(3.05, 4.55, 2.6, 0.05), -1);
  EXPECT_EQ(b.grid.regionCount(), 1);
}

PairScore pair(int i, int j, double s, double g, double p, double dz = 0.0) {
  PairScore ps;
  ps.i = i;
  ps.j = j;
  ps.s_m = s;
  ps.g_m = g;
  ps.p = p;
  ps.dz_m = dz;
  return ps;
}

TEST(EdgeRule, HandMadeCases) {
  const GraphBuildConfig c;
  const double inf = std::numeric_limits<double>::infinity();
  // lambda_d * g / s - lambda_p * p <= 1, s <= 3.5, |dz| <= 3.
  EXPECT_TRUE(ruleEdge(pair(0, 1, 2.0, 2.0, 1.0), 1.0, 0.2, c));
  EXPECT_DOUBLE_EQ(ruleWeight(pair(0, 1, 2.0, 2.0, 1.0), 1.0, 0.2), 0.8);
  EXPECT_TRUE(ruleEdge(pair(0, 1, 2.0, 2.3, 0.8), 1.0, 0.2, c));        // 1.15 - 0.16 = 0.99
  EXPECT_FALSE(ruleEdge(pair(0, 1, 2.0, 2.6, 1.0), 1.0, 0.2, c));       // 1.3 - 0.2 = 1.1
  EXPECT_FALSE(ruleEdge(pair(0, 1, 2.0, 2.0, 0.0), 1.5, 0.4, c));       // 1.5 > 1
  EXPECT_TRUE(ruleEdge(pair(0, 1, 2.0, 2.0, 1.0), 1.3, 0.4, c));        // 1.3 - 0.4 = 0.9
  EXPECT_FALSE(ruleEdge(pair(0, 1, 3.6, 3.6, 1.0), 1.0, 0.2, c));       // s > 3.5
  EXPECT_TRUE(ruleEdge(pair(0, 1, 3.5, 3.5, 1.0), 1.0, 0.2, c));        // s = 3.5
  EXPECT_FALSE(ruleEdge(pair(0, 1, 3.4, 3.4, 1.0, 3.1), 1.0, 0.2, c));  // |dz| > 3
  EXPECT_FALSE(ruleEdge(pair(0, 1, 2.0, inf, 1.0), 1.0, 0.2, c));       // no geodesic
}

TEST(EdgeSelection, SpanningTreeConnectsWhatTheRuleLeavesApart) {
  const GraphBuildConfig c;
  // A chain 0-1-2-3 of 2 m pairs the rule rejects (lambda_d = 2), plus a triangle 0-2.
  std::vector<PairScore> pairs = {pair(0, 1, 2.0, 2.0, 0.5), pair(0, 2, 3.0, 3.3, 0.0),
                                  pair(1, 2, 2.0, 2.0, 0.9), pair(2, 3, 2.0, 2.0, 0.1)};
  const EdgeSelection sel = selectEdges(4, pairs, 2.0, 0.2, c);
  EXPECT_EQ(sel.rule_edges, 0);
  EXPECT_EQ(sel.mst_added, 3);
  EXPECT_EQ(sel.components, 1);
  // Kruskal on 2 g/s - 0.2 p: 1-2 (1.82), 0-1 (1.9), 2-3 (1.98); 0-2 (2.2) closes a cycle.
  const std::vector<std::pair<int, int>> want = {{0, 1}, {1, 2}, {2, 3}};
  EXPECT_EQ(sel.edges, want);

  // Two clusters 4 m apart: the longer pair within the geodesic cap joins them.
  std::vector<PairScore> two = {pair(0, 1, 2.0, 2.0, 1.0), pair(2, 3, 2.0, 2.0, 1.0),
                                pair(1, 2, 4.0, 4.5, 0.0)};
  const EdgeSelection joined = selectEdges(4, two, 1.0, 0.2, c);
  EXPECT_EQ(joined.rule_edges, 2);
  EXPECT_EQ(joined.bridge_added, 1);
  EXPECT_EQ(joined.components, 1);
  EXPECT_EQ(joined.edges.size(), 3u);

  // Nothing joins node 3: it is a component of its own, not the largest.
  std::vector<PairScore> apart = {pair(0, 1, 2.0, 2.0, 1.0), pair(1, 2, 2.0, 2.0, 1.0)};
  const EdgeSelection sel2 = selectEdges(4, apart, 1.0, 0.2, c);
  EXPECT_EQ(sel2.components, 2);
  EXPECT_EQ(sel2.component[0], 0);
  EXPECT_EQ(sel2.component[3], 1);
}

TEST(EdgeFit, PrecisionRecallF1) {
  const EdgeFit f = compareEdges({{0, 1}, {1, 2}, {2, 3}, {0, 3}}, {{0, 1}, {1, 2}, {1, 3}});
  EXPECT_EQ(f.true_positive, 2);
  EXPECT_EQ(f.false_positive, 2);
  EXPECT_EQ(f.false_negative, 1);
  EXPECT_DOUBLE_EQ(f.precision(), 0.5);
  EXPECT_DOUBLE_EQ(f.recall(), 2.0 / 3.0);
  EXPECT_NEAR(f.f1(), 4.0 / 7.0, 1e-12);
}

TEST(BuildGraph, HouseFixtureGivesOneConnectedGraphDeterministically) {
  const sim::Scene scene = navbridge::testing::houseScene();
  const sim::CollisionWorld world(scene);
  GraphBuildConfig c;
  c.seed = 5;
  const BuiltGraph a = buildGraph(scene, world, vlnce(), c);
  EXPECT_GE(a.stats.nodes, 6);
  EXPECT_EQ(a.stats.components, 1);
  EXPECT_GE(a.stats.min_degree, 1);
  for (const Eigen::Vector3d& p : a.cameras) {
    EXPECT_NEAR(p.z(), vlnce().camera_height_m, 1e-6);  // camera height above the z = 0 floor
  }
  for (const auto& [i, j] : a.edges) {
    EXPECT_LE(
        (a.cameras[static_cast<std::size_t>(i)] - a.cameras[static_cast<std::size_t>(j)]).norm(),
        kGeodesicRatioCap * c.max_edge_m);
    EXPECT_TRUE(a.records[static_cast<std::size_t>(i)].unobstructed[static_cast<std::size_t>(j)]);
  }
  // The same seed gives the same bytes, with any number of threads; another seed differs.
  c.threads = 2;
  const BuiltGraph b = buildGraph(scene, world, vlnce(), c);
  EXPECT_EQ(writeConnectivity(a.records), writeConnectivity(b.records));
  c.seed = 6;
  const BuiltGraph d = buildGraph(scene, world, vlnce(), c);
  EXPECT_NE(writeConnectivity(a.records), writeConnectivity(d.records));
  // The records load as a graph.
  const NavGraph g("house", a.records, "test");
  EXPECT_EQ(g.edgeCount(), a.stats.edges);
}

TEST(BuildGraph, StairsJoinStoreysForABodyThatClimbsThem) {
  const navbridge::testing::StaircaseFixture f = navbridge::testing::staircaseScene();
  const sim::CollisionWorld world(f.scene);
  const BuiltGraph g = buildGraph(f.scene, world, vlnce(), GraphBuildConfig{});
  EXPECT_EQ(g.stats.components, 1);
  double lowest = 1e9;
  double highest = -1e9;
  for (const Eigen::Vector3d& p : g.cameras) {
    lowest = std::min(lowest, p.z());
    highest = std::max(highest, p.z());
  }
  EXPECT_NEAR(lowest, vlnce().camera_height_m, 1e-3);
  EXPECT_NEAR(highest, f.upper_floor_z_m + vlnce().camera_height_m, 1e-3);
  for (const auto& [i, j] : g.edges) {
    EXPECT_LE(std::abs(g.cameras[static_cast<std::size_t>(i)].z() -
                       g.cameras[static_cast<std::size_t>(j)].z()),
              3.0);
  }
  // A body that climbs 0.1 m cannot take 0.17 m steps: the storeys are apart, and the graph
  // keeps the larger one.
  sim::BodySpec low = vlnce();
  low.max_step_height_m = 0.1;
  const GraphBuildConfig all = allRegions();
  const WalkableGrid grid(f.scene, world, low, all);
  const int down = grid.findWalkable(0.05, -2.05, 0.0, 0.05);
  const int up = grid.findWalkable(0.05, f.upper_floor_y_m + 2.05, f.upper_floor_z_m, 0.05);
  ASSERT_GE(down, 0);
  ASSERT_GE(up, 0);
  EXPECT_NE(grid.cell(down).region, grid.cell(up).region);
}

// Floor points of the nodes of `g` without floor under the body at some pose `arrival_m` from
// them (16 directions), as the planner finds floor.
int nodesWithoutFloorNearby(const sim::CollisionWorld& world, const BuiltGraph& g,
                            double arrival_m) {
  const Planner planner(world, vlnce(), PlannerConfig{});
  int out = 0;
  for (const Eigen::Vector3d& camera : g.cameras) {
    const Eigen::Vector3d p = camera - Eigen::Vector3d(0, 0, vlnce().camera_height_m);
    const double top = planner.surfaceTop(p.z(), p.z());
    for (int k = 0; k < 16; ++k) {
      const double a = kTwoPi * k / 16.0;
      const auto s = planner.surfacePoint(p.x() + arrival_m * std::cos(a),
                                          p.y() + arrival_m * std::sin(a), top);
      if (!s || std::abs(s->z() - p.z()) > vlnce().max_step_height_m) {
        ++out;
        break;
      }
    }
  }
  return out;
}

TEST(BuildGraph, NodesStandWhereABodyArrivingNearThemHasFloor) {
  // A comb: a 1 m strip along x and 0.8 m teeth along y with 0.4 m gaps (drop-offs) between
  // them. Nodes are sampled densely on every walkable cell (no clearance preferred).
  SceneBuilder b;
  b.floorRect(0, 0, 12, 1, 0.0);
  for (int i = 0; i < 10; ++i) b.floorRect(1.2 * i, 1, 1.2 * i + 0.8, 6, 0.0);
  const sim::Scene scene = b.build("comb");
  const sim::CollisionWorld world(scene);
  GraphBuildConfig c;
  c.exclude_roofs = false;
  c.node_clearance_m = 0.0;
  c.spacing_m = 0.5;
  c.verify_edges = false;
  const BuiltGraph g = buildGraph(scene, world, vlnce(), c);
  EXPECT_GT(g.stats.nodes, 40);
  EXPECT_GT(g.unsupported_rejected, 0);
  EXPECT_EQ(nodesWithoutFloorNearby(world, g, c.arrival_tolerance_m), 0);
  // Without the arrival check, nodes stand where a body arriving 0.2 m off finds no floor.
  c.arrival_tolerance_m = 0.0;
  const BuiltGraph loose = buildGraph(scene, world, vlnce(), c);
  EXPECT_GT(nodesWithoutFloorNearby(world, loose, 0.2), 0);
  EXPECT_EQ(loose.unsupported_rejected, 0);
}

TEST(BuildGraph, NoFloorIsAnInputError) {
  // Only a 70-degree slope: no surface the body stands on.
  const sim::Scene scene = SceneBuilder().ramp(-3, 3, 0, 0, degToRad(70.0), 2.0).build("steep");
  const sim::CollisionWorld world(scene);
  EXPECT_THROW(buildGraph(scene, world, vlnce(), GraphBuildConfig{}), InputError);
}

TEST(BuildGraph, ConfigErrorsNameTheOption) {
  GraphBuildConfig c;
  c.spacing_m = -1.0;
  try {
    validateGraphBuildConfig(c, "build-graph");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--spacing");
  }
  for (const double v : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    GraphBuildConfig a;
    a.arrival_tolerance_m = v;
    try {
      validateGraphBuildConfig(a, "build-graph");
      ADD_FAILURE() << v;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "--arrival-tolerance");
    }
  }
}

TEST(GraphFit, DefaultRuleReachesF1OfPointSevenOnABundledWorld) {
  const World w = loadWorld(navbridge::testing::sourceDir() + "/worlds/house0001");
  const sim::CollisionWorld cw(*w.scene);
  GraphBuildConfig c = allRegions();
  const WalkableGrid grid(*w.scene, cw, vlnce(), c);
  std::vector<Eigen::Vector3d> cameras;
  std::vector<int> cells;
  for (int k = 0; k < w.graph->size(); ++k) {
    cameras.push_back(w.graph->position(k));
    cells.push_back(grid.nearestWalkable(w.graph->floorPoint(k), 0.5, 0.3));
    EXPECT_GE(cells.back(), 0) << k;
  }
  std::vector<std::pair<int, int>> reference;
  for (int a = 0; a < w.graph->size(); ++a) {
    for (int b : w.graph->neighbours(a)) {
      if (a < b) reference.emplace_back(a, b);
    }
  }
  const SightClearanceProbability source(c.clearance_ref_m);
  const std::vector<PairScore> pairs = scorePairs(grid, cw, cameras, cells, source, c);
  const EdgeSelection sel =
      selectEdges(static_cast<int>(cameras.size()), pairs, c.lambda_d, c.lambda_p, c);
  const EdgeFit f = compareEdges(sel.edges, reference);
  EXPECT_GE(f.f1(), 0.7) << "precision " << f.precision() << " recall " << f.recall();
}

}  // namespace
}  // namespace navbridge::bridge
