#include "bridge/graph/nav_graph.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "bridge/graph/graph_stats.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::makeGraph;
using navbridge::testing::makeGrid4x3;
using navbridge::testing::makeRecords;
using ::testing::HasSubstr;

std::string errorOf(const std::string& text) {
  try {
    parseConnectivity(text, "X_connectivity.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string graphErrorOf(std::vector<ViewpointRecord> r) {
  try {
    NavGraph g("X", std::move(r), "X_connectivity.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(NavGraph, GridDistancesAndPaths) {
  auto g = makeGrid4x3();
  EXPECT_EQ(g->size(), 12);
  EXPECT_EQ(g->edgeCount(), 17);
  EXPECT_DOUBLE_EQ(g->distance(0, 11), 5.0);
  EXPECT_DOUBLE_EQ(g->distance(5, 5), 0.0);
  const auto path = g->shortestPath(0, 11);
  ASSERT_EQ(path.size(), 6u);
  EXPECT_EQ(path.front(), 0);
  EXPECT_EQ(path.back(), 11);
  for (std::size_t i = 1; i < path.size(); ++i) EXPECT_TRUE(g->adjacent(path[i - 1], path[i]));
  EXPECT_EQ(g->shortestPath(3, 3), std::vector<int>{3});
}

TEST(NavGraph, NeighboursInJsonOrderAndExcludedNodes) {
  // Star around node 2 with 0,1,3,4; node 3 excluded.
  auto g = makeGraph("s", {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}},
                     {{2, 4}, {2, 0}, {2, 3}, {2, 1}}, {3});
  std::vector<int> nb(g->neighbours(2).begin(), g->neighbours(2).end());
  EXPECT_EQ(nb, (std::vector<int>{0, 1, 4}));
  EXPECT_TRUE(g->neighbours(3).empty());
  EXPECT_EQ(g->edgeCount(), 3);
  EXPECT_EQ(g->includedCount(), 4);
  EXPECT_EQ(g->distance(0, 3), kInfDistance);
  EXPECT_TRUE(g->shortestPath(0, 3).empty());
  EXPECT_DOUBLE_EQ(g->distance(0, 4), 4.0);
}

TEST(NavGraph, ZeroLengthEdgeHasZeroWeight) {
  auto g = makeGraph("z", {{0, 0, 1.5}, {0, 0, 1.5}, {3, 4, 1.5}}, {{0, 1}, {1, 2}});
  EXPECT_DOUBLE_EQ(g->distance(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(g->distance(0, 2), 5.0);
}

TEST(NavGraph, HeadingAndElevationBetweenNodes) {
  // Node 1 is +x of node 0 (heading pi/2), node 2 is +y (heading 0), node 3 above node 0.
  auto g = makeGraph("h", {{0, 0, 1.5}, {1, 0, 1.5}, {0, 1, 2.5}, {0, 0, 3.0}, {0, 0, 1.5}},
                     {{0, 1}, {0, 2}, {0, 3}, {0, 4}});
  EXPECT_DOUBLE_EQ(g->headingBetween(0, 1), kPi / 2);
  EXPECT_DOUBLE_EQ(g->headingBetween(1, 0), 3 * kPi / 2);
  EXPECT_DOUBLE_EQ(g->headingBetween(0, 2), 0.0);
  EXPECT_DOUBLE_EQ(g->elevationBetween(0, 2), kPi / 4);
  EXPECT_DOUBLE_EQ(g->elevationBetween(0, 3), kPi / 2);
  EXPECT_DOUBLE_EQ(g->headingBetween(0, 3), 0.0);
  EXPECT_DOUBLE_EQ(g->headingBetween(0, 4), 0.0);
  EXPECT_DOUBLE_EQ(g->elevationBetween(0, 4), 0.0);
}

TEST(NavGraph, FloorPointUsesHeight) {
  auto g = makeGrid4x3();
  EXPECT_TRUE(g->floorPoint(5).isApprox(Eigen::Vector3d(1, 1, 0)));
  EXPECT_TRUE(g->find(navbridge::testing::vpId(7)).has_value());
  EXPECT_FALSE(g->find("nope").has_value());
}

TEST(Connectivity, WriteParseRoundTripIsExact) {
  auto records = makeRecords({{0.1, -2.25, 1.53509}, {1e-7, 3.0, 1.0 / 3.0}}, {{0, 1}}, {});
  records[1].height = 1.537;
  const std::string text = writeConnectivity(records);
  const auto back = parseConnectivity(text, "t");
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].image_id, records[i].image_id);
    EXPECT_EQ(back[i].pose, records[i].pose);
    EXPECT_EQ(back[i].visible, records[i].visible);
    EXPECT_EQ(back[i].unobstructed, records[i].unobstructed);
    EXPECT_EQ(back[i].height, records[i].height);
    EXPECT_EQ(back[i].included, records[i].included);
  }
  EXPECT_EQ(writeConnectivity(back), text);
}

TEST(Connectivity, BadInputNamesFileAndField) {
  EXPECT_THAT(errorOf(""), HasSubstr("X_connectivity.json: empty file"));
  EXPECT_THAT(errorOf("[{\"image_id\": 3}]"),
              HasSubstr("X_connectivity.json: [0].image_id: expected a string, got a number"));
  EXPECT_THAT(errorOf("{}"), HasSubstr("(top level): expected an array of viewpoint records"));
  EXPECT_THAT(errorOf("[{\"image_id\":\"a\",\"pose\":[1,2]"), HasSubstr("[0].pose: expected 16"));
  EXPECT_THAT(errorOf("[{\"image_id\":\"a\",\"visible\":[true,1]"),
              HasSubstr("[0].visible[1]: expected a boolean, got a number"));
  EXPECT_THAT(errorOf("[{\"image_id\":\"a\",\"colour\":1}]"),
              HasSubstr("[0].colour: unknown field"));
  EXPECT_THAT(errorOf("[{\"image_id\":\"a\"}]"), HasSubstr("[0].pose: missing field"));
  EXPECT_THAT(errorOf("[{\"image_id\":\"a\",\n\"pose\":[1,2,}"),
              HasSubstr("X_connectivity.json: line 2, column 13: malformed JSON"));
  EXPECT_THAT(errorOf("[{\"image_id\":\"a\",\"height\":1e999}]"), HasSubstr("malformed JSON"));

  auto r = makeRecords({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1}});
  r[1].unobstructed.pop_back();
  EXPECT_THAT(graphErrorOf(r),
              HasSubstr("X_connectivity.json: [1].unobstructed: expected 3 booleans, got 2"));
  r = makeRecords({{0, 0, 0}, {1, 0, 0}}, {{0, 1}});
  r[0].pose[7] = std::nan("");
  EXPECT_THAT(graphErrorOf(r), HasSubstr("[0].pose[7]: not a finite number"));
  r = makeRecords({{0, 0, 0}, {1, 0, 0}}, {{0, 1}});
  r[1].pose[3] = 1e308;
  EXPECT_THAT(
      graphErrorOf(r),
      HasSubstr("[1].pose[3]: a position coordinate of 1e+308 m, expected |x| <= 100000 m"));
  r = makeRecords({{0, 0, 0}, {1, 0, 0}}, {{0, 1}});
  r[0].height = -2e5;
  EXPECT_THAT(graphErrorOf(r), HasSubstr("[0].height: -200000 m, expected |height| <= 100000 m"));
  r = makeRecords({{0, 0, 0}, {1, 0, 0}}, {});
  r[1].image_id = r[0].image_id;
  EXPECT_THAT(graphErrorOf(r), HasSubstr("[1].image_id: duplicate viewpoint id"));
  r = makeRecords({{0, 0, 0}, {1, 0, 0}}, {});
  r[0].unobstructed[1] = true;
  EXPECT_THAT(graphErrorOf(r), HasSubstr("[0].unobstructed[1]: true, but [1].unobstructed[0]"));
  EXPECT_THAT(graphErrorOf({}), HasSubstr("no viewpoint records"));
}

TEST(NavGraphSet, UnknownScanAndMissingDirectory) {
  NavGraphSet set;
  set.add(makeGrid4x3("g"));
  EXPECT_EQ(&set.scan("g"), set.find("g"));
  EXPECT_THROW(set.scan("nope"), InputError);
  EXPECT_THROW(NavGraphSet::load("/nonexistent/dir"), InputError);
}

TEST(RealGraphs, StatisticsMatchTheSpec) {
  NAVBRIDGE_REQUIRE_MP3D();
  const auto set = NavGraphSet::load(navbridge::testing::mp3dConnectivityDir());
  EXPECT_EQ(set.size(), 90u);
  const GraphStats s = computeGraphStats(set);
  EXPECT_EQ(s.viewpoints, 10800);
  EXPECT_EQ(s.included, 10567);
  EXPECT_EQ(s.edges, 21468);
  EXPECT_NEAR(s.edge_mean_m, 2.2689, 5e-4);
  EXPECT_NEAR(s.edge_median_m, 2.0610, 5e-4);
  EXPECT_NEAR(s.degree_mean, 4.063, 5e-4);
  EXPECT_EQ(s.degree_median, 4.0);
  int isolated = 0;
  for (const auto& id : set.scanIds()) {
    const NavGraph& sg = set.scan(id);
    for (int i = 0; i < sg.size(); ++i) isolated += sg.included(i) && sg.neighbours(i).empty();
  }
  EXPECT_EQ(isolated, 8);
  // The node of spec §1.3: position from the pose translation.
  const NavGraph& g = set.scan("17DRP5sb8fy");
  const auto ix = g.find("00ebbf3782c64d74aaf7dd39cd561175");
  ASSERT_TRUE(ix.has_value());
  EXPECT_NEAR(g.position(*ix).x(), 3.50744, 1e-5);
  EXPECT_NEAR(g.position(*ix).y(), -0.492015, 1e-6);
  EXPECT_NEAR(g.position(*ix).z(), 1.57611, 1e-5);
}

// The upstream files separate records with "," or ", " inconsistently, so the check is on
// content: every field of every record survives write + parse exactly, and writing is stable.
TEST(RealGraphs, RoundTripKeepsEveryField) {
  NAVBRIDGE_REQUIRE_MP3D();
  namespace fs = std::filesystem;
  int files = 0;
  for (const auto& e : fs::directory_iterator(navbridge::testing::mp3dConnectivityDir())) {
    if (e.path().extension() != ".json") continue;
    const std::string text = readFileText(e.path().string());
    const auto records = parseConnectivity(text, e.path().filename().string());
    const std::string written = writeConnectivity(records);
    const auto back = parseConnectivity(written, "written");
    ASSERT_EQ(back.size(), records.size());
    bool same = true;
    for (std::size_t i = 0; i < records.size(); ++i) {
      same = same && back[i].image_id == records[i].image_id && back[i].pose == records[i].pose &&
             back[i].included == records[i].included && back[i].visible == records[i].visible &&
             back[i].unobstructed == records[i].unobstructed && back[i].height == records[i].height;
    }
    EXPECT_TRUE(same) << e.path();
    EXPECT_EQ(writeConnectivity(back), written) << e.path();
    // Same JSON document as the original, number for number.
    EXPECT_TRUE(Json::parse(written) == Json::parse(text)) << e.path();
    ++files;
  }
  EXPECT_EQ(files, 90);
}

}  // namespace
}  // namespace navbridge::bridge
