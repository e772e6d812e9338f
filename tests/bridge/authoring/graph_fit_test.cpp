// Tests of bridge/authoring/graph_fit: grid specs, a world's nodes and reference edges, the
// grid search and its JSON Lines file.

#include "bridge/authoring/graph_fit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/input_error.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::inputErrorOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

const std::string kHouse = navbridge::testing::sourceDir() + "/worlds/house0001";

sim::BodySpec vlnce() {
  return sim::loadBodySpec(navbridge::testing::sourceDir() + "/configs/robots/vlnce.yaml");
}

TEST(ParseGridSpec, RangesAndSingleValues) {
  EXPECT_THAT(parseGridSpec("0.8:1.0:0.1", "--g"), ElementsAre(0.8, 0.9, 1.0));
  EXPECT_THAT(parseGridSpec("0:1:0.25", "--g"), ElementsAre(0.0, 0.25, 0.5, 0.75, 1.0));
  // HI need not be on the grid; LO == HI is one value.
  EXPECT_THAT(parseGridSpec("0:0.5:0.2", "--g"), ElementsAre(0.0, 0.2, 0.4));
  EXPECT_THAT(parseGridSpec("2:2:0.5", "--g"), ElementsAre(2.0));
  EXPECT_THAT(parseGridSpec("1.5", "--g"), ElementsAre(1.5));
  EXPECT_THAT(parseGridSpec("-0.25", "--g"), ElementsAre(-0.25));
  // The largest grid accepted: 10001 values.
  const std::vector<double> big = parseGridSpec("0:1:0.0001", "--g");
  ASSERT_EQ(big.size(), 10001u);
  EXPECT_EQ(big.back(), 1.0);
}

TEST(ParseGridSpec, BadSpecsNameTheOption) {
  for (const char* bad : {"", "a", "1x", "1:2", "1:2:0", "1:2:-0.1", "2:1:0.1", "1:2:3:4", "nan",
                          "inf", "0:inf:1", "0:1:", ":1:0.1"}) {
    SCOPED_TRACE(bad);
    const std::string message = inputErrorOf([&] { parseGridSpec(bad, "--grid-lambda-d"); });
    EXPECT_THAT(message, HasSubstr("--grid-lambda-d"));
    EXPECT_THAT(message, HasSubstr("expected LO:HI:STEP"));
    EXPECT_THAT(message, HasSubstr("'" + std::string(bad) + "'"));
  }
}

TEST(ParseGridSpec, HugeStepCountsAreRefused) {
  EXPECT_THAT(inputErrorOf([] { parseGridSpec("0:1:0.00001", "--g"); }), HasSubstr("--g"));
  EXPECT_THAT(inputErrorOf([] { parseGridSpec("0:100000:1", "--g"); }), HasSubstr("--g"));
  // Far beyond int: the count must not wrap into a small or negative one.
  EXPECT_THAT(inputErrorOf([] { parseGridSpec("0:1e300:1e-300", "--g"); }), HasSubstr("--g"));
  EXPECT_THAT(inputErrorOf([] { parseGridSpec("-1e308:1e308:1e-5", "--g"); }), HasSubstr("--g"));
}

TEST(ScoreFitWorld, NumbersIncludedNodesAndCountsUnplacedOnes) {
  // The fixture house (8 x 6 m): nodes 0-2 on the floor of its right room, node 3 excluded,
  // node 4 far outside.
  const sim::Scene scene = navbridge::testing::houseScene();
  const auto graph = navbridge::testing::makeGraph(
      "fixture",
      {{5.0, 1.5, 1.5}, {7.0, 1.5, 1.5}, {7.0, 2.8, 1.5}, {6.0, 3.0, 1.5}, {50, 50, 1.5}},
      {{0, 1}, {1, 2}, {0, 3}, {3, 2}, {2, 4}}, /*excluded=*/{3});
  const FitWorld w = scoreFitWorld("fixture", scene, *graph, vlnce(), GraphBuildConfig{});
  EXPECT_EQ(w.name, "fixture");
  EXPECT_EQ(w.nodes, 4);
  EXPECT_EQ(w.unplaced, 1);
  // Edges through the excluded node are dropped; node 4 is number 3.
  EXPECT_THAT(w.reference, ElementsAre(std::pair<int, int>{0, 1}, std::pair<int, int>{1, 2},
                                       std::pair<int, int>{2, 3}));
  for (const PairScore& p : w.pairs) {
    EXPECT_LT(p.i, p.j);
    EXPECT_LT(p.j, 3) << "node 3 is 48 m from the others";
  }
  EXPECT_EQ(w.pairs.size(), 3u);
}

TEST(FitEdgeRule, GridOrderBestPointAndPooledWorlds) {
  const FitWorld w = loadFitWorld(kHouse, vlnce(), GraphBuildConfig{});
  const World world = loadWorld(kHouse);
  EXPECT_EQ(w.name, "house0001");
  EXPECT_EQ(w.nodes, world.graph->size());
  EXPECT_EQ(w.unplaced, 0);
  EXPECT_EQ(w.reference.size(), 48u);  // the house's undirected edges
  EXPECT_FALSE(w.pairs.empty());

  const GraphBuildConfig config;
  const std::vector<double> grid_d = {0.9, 1.0, 1.1};
  const std::vector<double> grid_p = {0.0, 0.2};
  const GraphFitResult one = fitEdgeRule({w}, grid_d, grid_p, config);
  ASSERT_EQ(one.points.size(), 6u);
  for (std::size_t k = 0; k < one.points.size(); ++k) {
    EXPECT_EQ(one.points[k].lambda_d, grid_d[k / 2]) << k;
    EXPECT_EQ(one.points[k].lambda_p, grid_p[k % 2]) << k;
    const EdgeFit& f = one.points[k].fit;
    // Every reference edge is a true positive or a false negative.
    EXPECT_EQ(f.true_positive + f.false_negative, 48) << k;
    EXPECT_LE(f.f1(), one.points[one.best].fit.f1()) << k;
    if (k < one.best) {
      EXPECT_LT(f.f1(), one.points[one.best].fit.f1() - 1e-12) << k;
    }
  }
  // The default weights (1.0, 0.2) fit the house's graph (as graph_build_test finds).
  EXPECT_GE(one.points[3].fit.f1(), 0.7);
  ASSERT_EQ(one.best_world_fits.size(), 1u);
  EXPECT_EQ(one.best_world_fits[0].true_positive, one.points[one.best].fit.true_positive);
  EXPECT_EQ(one.best_world_fits[0].false_positive, one.points[one.best].fit.false_positive);

  // Two worlds are pooled: the same house twice doubles every count.
  const GraphFitResult two = fitEdgeRule({w, w}, grid_d, grid_p, config);
  ASSERT_EQ(two.points.size(), 6u);
  for (std::size_t k = 0; k < two.points.size(); ++k) {
    EXPECT_EQ(two.points[k].fit.true_positive, 2 * one.points[k].fit.true_positive);
    EXPECT_EQ(two.points[k].fit.false_positive, 2 * one.points[k].fit.false_positive);
    EXPECT_EQ(two.points[k].fit.false_negative, 2 * one.points[k].fit.false_negative);
  }
  EXPECT_EQ(two.best, one.best);
  EXPECT_EQ(two.best_world_fits.size(), 2u);
}

TEST(FitEdgeRule, TiesGoToTheFirstGridPoint) {
  // No pairs: every point has F1 0, so the first is best.
  FitWorld w;
  w.name = "empty";
  w.nodes = 2;
  w.reference = {{0, 1}};
  const GraphFitResult r = fitEdgeRule({w}, {1.0, 2.0}, {0.0, 0.5}, GraphBuildConfig{});
  ASSERT_EQ(r.points.size(), 4u);
  EXPECT_EQ(r.best, 0u);
  EXPECT_EQ(r.points[0].fit.false_negative, 1);
}

class GraphFitFile : public navbridge::testing::TempDirTest {};

TEST_F(GraphFitFile, OneJsonLinePerGridPoint) {
  GraphFitResult r;
  r.points.push_back({0.9, 0.0, {}});
  r.points.push_back({1.05, 0.2, {}});
  r.points[1].fit.true_positive = 3;
  r.points[1].fit.false_positive = 1;
  r.points[1].fit.false_negative = 2;
  writeGraphFitJsonl(r, path("fit.jsonl"));
  const std::string text = readFileText(path("fit.jsonl"));
  EXPECT_EQ(text.substr(text.find('\n') + 1),
            "{\"lambda_d\":1.05,\"lambda_p\":0.2,\"precision\":0.750000,\"recall\":0.600000,"
            "\"f1\":0.666667,\"tp\":3,\"fp\":1,\"fn\":2}\n");
  EXPECT_EQ(parseJsonLines(text, "fit.jsonl").size(), 2u);

  const std::string bad = path("no/such/folder/fit.jsonl");
  EXPECT_THAT(inputErrorOf([&] { writeGraphFitJsonl(r, bad); }), HasSubstr(bad));
}

}  // namespace
}  // namespace navbridge::bridge
