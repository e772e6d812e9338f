// The navigation graph of a procedural house (bridge/authoring/worldgen/graph_builder.h): the
// nodes it places, edges a 0.2 m body passes by the 2-D rule, Matterport3D-style records
// (symmetric, no diagonal, 32-hex ids), statistics in the configured ranges, one component that
// reaches every room, and determinism.

#include "bridge/authoring/worldgen/graph_builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "bridge/authoring/worldgen/floor_plan.h"
#include "bridge/authoring/worldgen/furnisher.h"
#include "bridge/authoring/worldgen/obstacles.h"

namespace navbridge::bridge::worldgen {
namespace {

struct Built {
  House house;
  HouseGraph graph;
};

// A house of `floors` storeys and its graph, as the world generator draws them (a plan, a
// furnishing, a graph; redrawn until the graph is built).
Built build(int floors, std::uint64_t seed, const GraphConfig& config = {}) {
  Rng root(seed);
  Rng plan_rng = root.fork(1), furnish_rng = root.fork(2), graph_rng = root.fork(3);
  HouseOptions o;
  o.floors = floors;
  o.min_rooms = 6;
  o.max_rooms = 9;
  for (int k = 0; k < 200; ++k) {
    std::optional<House> plan = generateFloorPlan(o, plan_rng);
    if (!plan) continue;
    furnishHouse(*plan, furnish_rng);
    if (auto g = buildHouseGraph(*plan, graph_rng, config)) return {*plan, *g};
  }
  ADD_FAILURE() << "no graph for seed " << seed;
  return {};
}

const std::vector<Built>& houses() {
  static const std::vector<Built> h = {build(1, 11), build(1, 12), build(2, 13)};
  return h;
}

TEST(HouseGraph, RecordsAreMatterportStyle) {
  for (const Built& b : houses()) {
    const HouseGraph& g = b.graph;
    const std::size_t n = g.nodes.size();
    ASSERT_EQ(g.records.size(), n);
    std::set<std::string> ids;
    std::set<std::pair<int, int>> from_records;
    for (std::size_t i = 0; i < n; ++i) {
      const ViewpointRecord& r = g.records[i];
      EXPECT_EQ(r.image_id.size(), 32u);
      EXPECT_EQ(r.image_id.find_first_not_of("0123456789abcdef"), std::string::npos);
      EXPECT_TRUE(ids.insert(r.image_id).second);
      EXPECT_TRUE(r.included);
      EXPECT_DOUBLE_EQ(r.height, 1.5);
      EXPECT_EQ(Eigen::Vector3d(r.pose[3], r.pose[7], r.pose[11]), g.nodes[i].position);
      ASSERT_EQ(r.unobstructed.size(), n);
      ASSERT_EQ(r.visible.size(), n);
      EXPECT_FALSE(r.unobstructed[i]);
      for (std::size_t j = 0; j < n; ++j) {
        EXPECT_EQ(r.unobstructed[j], g.records[j].unobstructed[i]);
        EXPECT_EQ(r.visible[j], g.records[j].visible[i]);
        if (r.unobstructed[j]) {
          EXPECT_TRUE(r.visible[j]) << "an edge between nodes that cannot see each other";
          if (i < j) from_records.insert({static_cast<int>(i), static_cast<int>(j)});
        }
      }
    }
    // The edge list is the records' edges, (i, j) with i < j, sorted.
    const std::set<std::pair<int, int>> edges(g.edges.begin(), g.edges.end());
    EXPECT_EQ(edges, from_records);
    EXPECT_TRUE(std::is_sorted(g.edges.begin(), g.edges.end()));
    EXPECT_EQ(g.edges.size(), from_records.size());
  }
}

TEST(HouseGraph, NodesStandAtCameraHeightInEveryRoom) {
  for (const Built& b : houses()) {
    const HouseGraph& g = b.graph;
    std::map<NodeKind, int> kinds;
    std::set<int> rooms;
    for (const GraphNode& node : g.nodes) {
      ++kinds[node.kind];
      rooms.insert(node.room);
      if (node.kind == NodeKind::kStairs) continue;
      const double floor_z = b.house.levels[static_cast<std::size_t>(node.floor)].floor_z;
      EXPECT_NEAR(node.position.z(), floor_z + 1.5, 1e-9);
      const PlanRoom& room = b.house.rooms[static_cast<std::size_t>(node.room)];
      EXPECT_EQ(room.floor, node.floor);
      EXPECT_LT(room.box.exteriorDistance(node.position.head<2>()), 1e-6);
    }
    EXPECT_EQ(rooms.size(), b.house.rooms.size()) << "a room without a node";
    EXPECT_GT(kinds[NodeKind::kDoorway], 0);
    EXPECT_GT(kinds[NodeKind::kRoom], 0);
    EXPECT_EQ(kinds[NodeKind::kStairs], b.house.stairs ? 4 : 0);
  }
}

TEST(HouseGraph, EveryEdgeLetsTheBodyPassAndTheGraphIsOneComponent) {
  const GraphConfig config;
  for (const Built& b : houses()) {
    const HouseGraph& g = b.graph;
    const ObstacleMap map(b.house);
    double total = 0.0;
    std::vector<int> degree(g.nodes.size(), 0);
    for (const auto& [i, j] : g.edges) {
      const GraphNode& a = g.nodes[static_cast<std::size_t>(i)];
      const GraphNode& c = g.nodes[static_cast<std::size_t>(j)];
      const double len = (a.position - c.position).norm();
      total += len;
      ++degree[static_cast<std::size_t>(i)];
      ++degree[static_cast<std::size_t>(j)];
      if (a.kind == NodeKind::kStairs && c.kind == NodeKind::kStairs) continue;
      ASSERT_EQ(a.floor, c.floor) << "an edge between storeys off the staircase";
      EXPECT_LE(len, config.max_edge_m + 1e-9);
      EXPECT_GE(map.segmentClearance(a.position.head<2>(), c.position.head<2>(), a.floor),
                config.body_radius_m - 1e-9)
          << i << "-" << j;
    }
    EXPECT_NEAR(g.mean_edge_m, total / static_cast<double>(g.edges.size()), 1e-9);
    EXPECT_NEAR(g.mean_degree,
                2.0 * static_cast<double>(g.edges.size()) / static_cast<double>(g.nodes.size()),
                1e-9);
    EXPECT_GE(g.mean_edge_m, config.mean_edge_min_m);
    EXPECT_LE(g.mean_edge_m, config.mean_edge_max_m);
    EXPECT_GE(g.mean_degree, config.mean_degree_min);
    EXPECT_LE(g.mean_degree, config.mean_degree_max);
    // One connected component.
    const NavGraph nav("house", g.records, "house");
    for (int i = 1; i < nav.size(); ++i) {
      EXPECT_FALSE(nav.shortestPath(0, i).empty()) << "node " << i << " is cut off";
    }
  }
}

TEST(HouseGraph, TheSameHouseAndGeneratorGiveTheSameGraph) {
  const Built a = build(1, 11);
  const HouseGraph& b = houses()[0].graph;
  ASSERT_EQ(a.graph.nodes.size(), b.nodes.size());
  EXPECT_EQ(a.graph.edges, b.edges);
  for (std::size_t i = 0; i < b.nodes.size(); ++i) {
    EXPECT_EQ(a.graph.nodes[i].position, b.nodes[i].position);
    EXPECT_EQ(a.graph.records[i].image_id, b.records[i].image_id);
  }
}

TEST(HouseGraph, RangesNoScheduleEntryMeetsGiveNoGraph) {
  GraphConfig impossible;
  impossible.mean_edge_min_m = 10.0;
  impossible.mean_edge_max_m = 11.0;
  Rng rng(5);
  EXPECT_FALSE(buildHouseGraph(houses()[0].house, rng, impossible).has_value());
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
