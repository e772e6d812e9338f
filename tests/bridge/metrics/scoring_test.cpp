#include "bridge/metrics/scoring.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/input_error.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::vpId;
using ::testing::HasSubstr;

// A line of 5 nodes 1 m apart (0-1-2-3-4) plus an isolated node 5.
NavGraphSet lineGraphs() {
  NavGraphSet set;
  set.add(navbridge::testing::makeGraph(
      "line", {{0, 0, 1.5}, {1, 0, 1.5}, {2, 0, 1.5}, {3, 0, 1.5}, {4, 0, 1.5}, {9, 9, 1.5}},
      {{0, 1}, {1, 2}, {2, 3}, {3, 4}}));
  return set;
}

Episode episode(const std::string& id, std::vector<int> path,
                const std::string& source = "a.json") {
  Episode e;
  e.instr_id = id;
  e.scan = "line";
  for (int i : path) e.path.push_back(vpId(i));
  e.source = source;
  e.field = "[0]";
  return e;
}

Prediction prediction(const std::string& id, std::vector<int> path) {
  Prediction p;
  p.instr_id = id;
  for (int i : path) {
    p.viewpoints.push_back(vpId(i));
    p.headings_rad.push_back(0.0);
    p.elevations_rad.push_back(0.0);
  }
  p.field = "[0]";
  return p;
}

using navbridge::testing::inputErrorOf;

TEST(Scoring, MeansOverEpisodesAndGroups) {
  const auto graphs = lineGraphs();
  const std::vector<Episode> eps = {episode("1_0", {0, 1, 2, 3, 4}),
                                    episode("2_0", {0, 1, 2, 3, 4}, "b.json")};
  // 1_0 reaches the goal along the reference; 2_0 stops at node 1 (NE 3 m, not a success).
  const std::vector<Prediction> preds = {prediction("1_0", {0, 1, 2, 3, 4}),
                                         prediction("2_0", {0, 1}), prediction("9_9", {0})};
  const auto r = scoreSubmission(graphs, eps, preds, "sub.json", {});
  ASSERT_EQ(r.episodes.size(), 2u);
  EXPECT_EQ(r.ignored_predictions, 1);
  EXPECT_DOUBLE_EQ(r.episodes[0].metrics.success, 1.0);
  EXPECT_DOUBLE_EQ(r.episodes[1].metrics.navigation_error, 3.0);
  EXPECT_DOUBLE_EQ(r.episodes[1].metrics.success, 0.0);
  EXPECT_DOUBLE_EQ(r.overall.mean("success"), 0.5);
  EXPECT_DOUBLE_EQ(r.overall.mean("trajectory_length"), 2.5);
  EXPECT_DOUBLE_EQ(r.overall.mean("steps"), 2.5);
  ASSERT_EQ(r.groups.size(), 2u);
  EXPECT_DOUBLE_EQ(r.groups.at("a.json").mean("success"), 1.0);
  EXPECT_DOUBLE_EQ(r.groups.at("b.json").mean("navigation_error"), 3.0);
  const Json line = Json::parse(episodeJsonLine(r.episodes[1]));
  EXPECT_EQ(line["instr_id"], "2_0");
  EXPECT_EQ(line.size(), metricNames().size() + 1);
  for (const auto& name : metricNames()) EXPECT_TRUE(line.contains(name)) << name;
  EXPECT_TRUE(line["steps"].is_number_integer());
  const Json summary = Json::parse(summaryJson(r, {}));
  EXPECT_EQ(summary["overall"]["episodes"], 2);
  EXPECT_DOUBLE_EQ(summary["overall"]["mean"]["success"].get<double>(), 0.5);
}

TEST(Scoring, MissingEpisodesAreAnErrorUnlessAllowed) {
  const auto graphs = lineGraphs();
  const std::vector<Episode> eps = {episode("1_0", {0, 1, 2}), episode("2_0", {0, 1, 2, 3}),
                                    episode("3_0", {4, 3})};
  const std::vector<Prediction> preds = {prediction("1_0", {0, 1, 2})};
  EXPECT_THAT(inputErrorOf([&] { scoreSubmission(graphs, eps, preds, "sub.json", {}); }),
              HasSubstr("sub.json: no trajectory for 2 of 3 episodes (first: 2_0, 3_0)"));
  ScoreOptions allow;
  allow.allow_missing = true;
  const auto r = scoreSubmission(graphs, eps, preds, "sub.json", allow);
  EXPECT_EQ(r.overall.missing, 2);
  EXPECT_TRUE(r.episodes[1].missing);
  // A missing episode scores as a failure even where staying put would succeed (3_0: 1 m).
  EXPECT_DOUBLE_EQ(r.episodes[2].metrics.success, 0.0);
  EXPECT_DOUBLE_EQ(r.episodes[2].metrics.navigation_error, 1.0);
  EXPECT_DOUBLE_EQ(r.episodes[2].metrics.ndtw, 0.0);
  EXPECT_NEAR(r.overall.mean("success"), 1.0 / 3.0, 1e-15);
}

TEST(Scoring, BadTrajectories) {
  const auto graphs = lineGraphs();
  const std::vector<Episode> eps = {episode("1_0", {0, 1, 2})};
  EXPECT_THAT(inputErrorOf([&] {
                scoreSubmission(graphs, eps, {prediction("1_0", {1, 2})}, "sub.json", {});
              }),
              HasSubstr("sub.json: [0].trajectory[0]: trajectory of 1_0 starts at"));
  auto bad = prediction("1_0", {0, 1});
  bad.viewpoints[1] = "nope";
  EXPECT_THAT(inputErrorOf([&] { scoreSubmission(graphs, eps, {bad}, "sub.json", {}); }),
              HasSubstr("sub.json: [0].trajectory[1][0]: unknown viewpoint nope in scan line"));
}

TEST(Scoring, UnreachableGoalIsNullInJsonAndLeftOutOfMeans) {
  const auto graphs = lineGraphs();
  const std::vector<Episode> eps = {episode("1_0", {0, 1}), episode("2_0", {5})};
  const auto r = scoreSubmission(graphs, eps, {prediction("1_0", {0, 1}), prediction("2_0", {5})},
                                 "sub.json", {});
  EXPECT_EQ(r.overall.unreachable, 0);
  // Episode 2_0 starts and ends on the isolated node: NE 0, a success.
  EXPECT_DOUBLE_EQ(r.episodes[1].metrics.success, 1.0);
  const std::vector<Episode> far = {episode("3_0", {0, 1})};
  auto p = prediction("3_0", {0, 5});
  const auto r2 = scoreSubmission(graphs, far, {p}, "sub.json", {});
  EXPECT_EQ(r2.overall.unreachable, 1);
  EXPECT_EQ(r2.non_adjacent_moves, 1);
  EXPECT_TRUE(Json::parse(episodeJsonLine(r2.episodes[0]))["navigation_error"].is_null());
  EXPECT_TRUE(std::isnan(r2.overall.mean("navigation_error")));
  EXPECT_DOUBLE_EQ(r2.overall.mean("success"), 0.0);
}

}  // namespace
}  // namespace navbridge::bridge
