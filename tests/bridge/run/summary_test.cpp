#include "bridge/run/summary.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <string>

#include "bridge/episode/record.h"
#include "bridge/run/evaluation.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

EpisodeRecord record(const std::string& id, double success, double ne) {
  EpisodeRecord r;
  r.instr_id = id;
  r.scan = "house";
  r.agent = "oracle";
  r.discrete.success = success;
  r.discrete.navigation_error = ne;
  r.continuous.success = success;
  r.continuous.navigation_error = ne;
  return r;
}

TEST(Summary, MeansOverRecordsAndCountsOutcomesAndDisagreements) {
  std::map<std::string, std::string> lines;
  EpisodeRecord a = record("1_0", 1.0, 1.0);
  ActionRecord act;
  act.outcome = ActionOutcome::kReached;
  a.actions = {act, act};
  EpisodeRecord b = record("2_0", 0.0, 5.0);
  b.continuous.success = 1.0;  // succeeds in the continuous metric only
  b.first_failure = "blocked";
  lines[a.instr_id] = recordToJson(a);
  lines[b.instr_id] = recordToJson(b);
  const EvalSummary s = summarizeLines(lines, "run/episodes.jsonl");
  EXPECT_EQ(s.episodes, 2);
  EXPECT_DOUBLE_EQ(s.discrete.at("success"), 0.5);
  EXPECT_DOUBLE_EQ(s.discrete.at("navigation_error"), 3.0);
  EXPECT_DOUBLE_EQ(s.continuous.at("success"), 1.0);
  EXPECT_EQ(s.outcomes.at("reached"), 2);
  EXPECT_EQ(s.success_disagreements, 1);
  EXPECT_EQ(s.disagreement_causes.at("blocked"), 1);
}

TEST(Summary, EachScanHasItsOwnMeansAndTheyMakeUpTheWhole) {
  std::map<std::string, std::string> lines;
  EpisodeRecord a = record("1_0", 1.0, 1.0);
  EpisodeRecord b = record("2_0", 0.0, 5.0);
  EpisodeRecord c = record("3_0", 1.0, 2.0);
  c.scan = "flat";
  c.end = EpisodeEnd::kError;
  c.error = "agent died";
  scoreAsFailure(c);
  for (const EpisodeRecord* r : {&a, &b, &c}) lines[r->instr_id] = recordToJson(*r);
  const EvalSummary s = summarizeLines(lines, "run/episodes.jsonl");
  ASSERT_EQ(s.by_scan.size(), 2u);
  const ScanSummary& house = s.by_scan.at("house");
  EXPECT_EQ(house.episodes, 2);
  EXPECT_EQ(house.errored, 0);
  EXPECT_DOUBLE_EQ(house.discrete.at("success"), 0.5);
  EXPECT_DOUBLE_EQ(house.discrete.at("navigation_error"), 3.0);
  const ScanSummary& flat = s.by_scan.at("flat");
  EXPECT_EQ(flat.episodes, 1);
  EXPECT_EQ(flat.errored, 1);
  EXPECT_DOUBLE_EQ(flat.discrete.at("success"), 0.0);  // errored: a failure
  // The whole is the episode-weighted mean of the parts.
  EXPECT_DOUBLE_EQ(s.discrete.at("success"),
                   (2 * house.discrete.at("success") + flat.discrete.at("success")) / 3.0);
  const Json j = parseJson(evalSummaryJson(s, EvalOptions{}), "summary.json");
  EXPECT_EQ(j["by_scan"]["flat"]["errored"], 1);
  EXPECT_EQ(j["by_scan"]["house"]["episodes"], 2);
  EXPECT_DOUBLE_EQ(j["by_scan"]["house"]["continuous"]["success"].get<double>(), 0.5);
}

TEST(Summary, EachSplitHasItsOwnMeansAcrossScansAndRecordsWithoutOneAreInNone) {
  std::map<std::string, std::string> lines;
  EpisodeRecord a = record("1_0", 1.0, 1.0);
  a.split = "val_seen_r2r";
  EpisodeRecord b = record("2_0", 0.0, 5.0);
  b.split = "val_seen_r2r";
  b.scan = "flat";  // the same split in another world: one group
  EpisodeRecord c = record("3_0", 1.0, 2.0);
  c.split = "train_r2r";
  EpisodeRecord d = record("4_0", 1.0, 2.0);  // an older run's record: no split
  for (const EpisodeRecord* r : {&a, &b, &c, &d}) lines[r->instr_id] = recordToJson(*r);
  EXPECT_THAT(lines["1_0"], HasSubstr("\"split\":\"val_seen_r2r\""));
  EXPECT_THAT(lines["4_0"], Not(HasSubstr("\"split\"")));
  const EvalSummary s = summarizeLines(lines, "run/episodes.jsonl");
  ASSERT_EQ(s.by_split.size(), 2u);
  const ScanSummary& val = s.by_split.at("val_seen_r2r");
  EXPECT_EQ(val.episodes, 2);
  EXPECT_DOUBLE_EQ(val.discrete.at("success"), 0.5);
  EXPECT_DOUBLE_EQ(val.continuous.at("navigation_error"), 3.0);
  EXPECT_EQ(s.by_split.at("train_r2r").episodes, 1);
  EXPECT_EQ(s.episodes, 4);
  const Json j = parseJson(evalSummaryJson(s, EvalOptions{}), "summary.json");
  EXPECT_EQ(j["by_split"]["val_seen_r2r"]["episodes"], 2);
  EXPECT_DOUBLE_EQ(j["by_split"]["val_seen_r2r"]["discrete"]["success"].get<double>(), 0.5);
  EXPECT_EQ(j["by_split"]["train_r2r"]["errored"], 0);
  EXPECT_FALSE(j["by_split"].contains(""));
}

TEST(Summary, JsonHoldsTheRunSettingsAndBothFamilies) {
  std::map<std::string, std::string> lines;
  lines["1_0"] = recordToJson(record("1_0", 1.0, 0.5));
  EvalOptions options;
  options.agent = "oracle";
  options.seed = 7;
  options.bridge.mode = BridgeMode::kPhysics;
  const Json j = parseJson(evalSummaryJson(summarizeLines(lines, "e.jsonl"), options), "summary");
  EXPECT_EQ(j.at("episodes"), 1);
  EXPECT_EQ(j.at("mode"), "physics");
  EXPECT_EQ(j.at("seed"), 7);
  EXPECT_EQ(j.at("discrete").at("success"), 1.0);
  EXPECT_EQ(j.at("continuous").at("navigation_error"), 0.5);
  EXPECT_FALSE(j.contains("noise"));
}

// An episode whose goal the graph cannot reach and the body has no path to: discrete
// distances infinite (null), the continuous NE the straight-line distance, `straight_m`.
EpisodeRecord unreachable(const std::string& id, double straight_m) {
  const double inf = std::numeric_limits<double>::infinity();
  EpisodeRecord r = record(id, 0.0, inf);
  r.discrete.oracle_error = inf;
  r.continuous.navigation_error = straight_m;
  r.continuous.navigation_error_euclidean = true;
  return r;
}

TEST(Summary, UnreachableGoalsCountAsFailuresInEveryRateAndAreCounted) {
  std::map<std::string, std::string> lines;
  EpisodeRecord ok = record("1_0", 1.0, 1.0);
  ok.discrete.spl = ok.continuous.spl = 1.0;
  lines["1_0"] = recordToJson(ok);
  lines["2_0"] = recordToJson(unreachable("2_0", 2.0));
  lines["3_0"] = recordToJson(unreachable("3_0", 2.5));
  lines["4_0"] = recordToJson(unreachable("4_0", 7.0));
  ASSERT_NE(lines["2_0"].find("\"navigation_error\":null"), std::string::npos);
  const EvalSummary s = summarizeLines(lines, "e.jsonl");
  EXPECT_EQ(s.episodes, 4);
  // Rates and scores: every episode, the 3 unreachable ones as 0.
  EXPECT_DOUBLE_EQ(s.discrete.at("success"), 0.25);
  EXPECT_DOUBLE_EQ(s.discrete.at("spl"), 0.25);
  EXPECT_DOUBLE_EQ(s.continuous.at("success"), 0.25);
  EXPECT_DOUBLE_EQ(s.continuous.at("spl"), 0.25);
  // Distances: discrete over the one finite episode, the others counted as left out;
  // continuous over every episode, with the straight-line distances the records state.
  EXPECT_DOUBLE_EQ(s.discrete.at("navigation_error"), 1.0);
  EXPECT_EQ(s.discrete_left_out.at("navigation_error"), 3);
  EXPECT_EQ(s.discrete_left_out.at("oracle_error"), 3);
  EXPECT_FALSE(s.discrete_left_out.count("trajectory_length"));
  EXPECT_DOUBLE_EQ(s.continuous.at("navigation_error"), (1.0 + 2.0 + 2.5 + 7.0) / 4);
  EXPECT_TRUE(s.continuous_left_out.empty());
  EXPECT_EQ(s.unreachable_discrete, 3);
  EXPECT_EQ(s.unreachable_continuous, 3);
  EXPECT_EQ(s.ne_euclidean, 3);
  EXPECT_EQ(s.near_without_path, 2);
  EXPECT_EQ(s.near_without_path_episodes, (std::vector<std::string>{"2_0", "3_0"}));
  EXPECT_EQ(s.errored, 0);
  EXPECT_EQ(evalExitStatus(s, false), 0);
  EXPECT_EQ(erroredText(s, false), "");

  const Json j = parseJson(evalSummaryJson(s, EvalOptions{}), "summary");
  EXPECT_EQ(j["unreachable"]["discrete"], 3);
  EXPECT_EQ(j["unreachable"]["continuous"], 3);
  EXPECT_EQ(j["left_out_of_means"]["discrete"]["navigation_error"], 3);
  EXPECT_EQ(j["continuous_ne_euclidean"]["count"], 3);
  EXPECT_EQ(j["continuous_ne_euclidean"]["sr0_ne_below_3m"]["count"], 2);
  EXPECT_EQ(j["discrete"]["spl"], 0.25);

  const std::string text = evalSummaryText(s);
  EXPECT_THAT(text, HasSubstr("1.0000 (1/4)"));
  EXPECT_THAT(text, HasSubstr("goal unreachable: 3 on the graph, 3 for the body"));
  EXPECT_THAT(text, HasSubstr("straight-line distance in 3 episodes"));
  EXPECT_THAT(text, HasSubstr("SR 0 with NE < 3 m (straight-line distance, no path for the "
                              "body): 2 2_0 3_0"));
}

TEST(Summary, ErroredEpisodesAreFailuresListedWithTheirFirstLineAndFailTheExitStatus) {
  std::map<std::string, std::string> lines;
  lines["00_0"] = recordToJson(record("00_0", 1.0, 0.5));
  for (int i = 1; i <= 12; ++i) {
    const std::string id = fmt::format("{:02d}_0", i);
    EpisodeRecord r = record(id, 0.0, 4.0);
    r.end = EpisodeEnd::kError;
    r.error = "agent " + id + " exited with status 3\nTraceback (most recent call last):";
    r.first_failure = "error";
    lines[id] = recordToJson(r);
  }
  const EvalSummary s = summarizeLines(lines, "e.jsonl");
  EXPECT_EQ(s.errored, 12);
  EXPECT_EQ(s.outcomes.at("episode-error"), 12);
  ASSERT_EQ(s.errored_episodes.size(), 10u);
  EXPECT_EQ(s.errored_episodes[0].instr_id, "01_0");
  EXPECT_EQ(s.errored_episodes[0].message, "agent 01_0 exited with status 3");
  EXPECT_DOUBLE_EQ(s.discrete.at("success"), 1.0 / 13);
  EXPECT_DOUBLE_EQ(s.discrete.at("navigation_error"), (0.5 + 12 * 4.0) / 13);
  EXPECT_EQ(evalExitStatus(s, false), 1);
  EXPECT_EQ(evalExitStatus(s, true), 0);
  const std::string failed = erroredText(s, false);
  EXPECT_THAT(failed, HasSubstr("12 of 13 episodes errored (scored as failures); the first 10:"));
  EXPECT_THAT(failed, HasSubstr("  01_0: agent 01_0 exited with status 3\n"));
  EXPECT_THAT(failed, HasSubstr("10_0"));
  EXPECT_THAT(failed, Not(HasSubstr("11_0")));
  EXPECT_THAT(failed, Not(HasSubstr("Traceback")));
  EXPECT_THAT(failed, HasSubstr("exit status 1 (--allow-errors"));
  EXPECT_THAT(erroredText(s, true), HasSubstr("--allow-errors: exit status 0"));
  EXPECT_THAT(evalSummaryText(s), HasSubstr("errored: 12 of 13 episodes (scored as failures)"));
  const Json j = parseJson(evalSummaryJson(s, EvalOptions{}), "summary");
  EXPECT_EQ(j["errored"]["count"], 12);
  ASSERT_EQ(j["errored"]["first"].size(), 10u);
  EXPECT_EQ(j["errored"]["first"][0]["instr_id"], "01_0");
  EXPECT_EQ(j["errored"]["first"][0]["error"], "agent 01_0 exited with status 3");
}

TEST(Summary, EpisodeRatesAreSharesOfEveryEpisodeWithTheRulesTheyCount) {
  std::map<std::string, std::string> lines;
  EpisodeRecord fell = record("1_0", 0.0, 4.0);
  fell.fell = true;
  fell.contacts = 2;
  EpisodeRecord stuck = record("2_0", 1.0, 0.5);
  stuck.stuck = true;
  EpisodeRecord errored = record("3_0", 0.0, 4.0);  // in the denominator, neither fell nor stuck
  errored.end = EpisodeEnd::kError;
  errored.error = "agent exited";
  EpisodeRecord plain = record("4_0", 1.0, 0.5);
  for (const EpisodeRecord* r : {&fell, &stuck, &errored, &plain})
    lines[r->instr_id] = recordToJson(*r);
  EvalOptions options;
  options.bridge.controller.fall_drop_m = 0.75;
  options.bridge.stuck.window_actions = 6;
  const Json j = parseJson(evalSummaryJson(summarizeLines(lines, "e.jsonl"), options),
                           "summary")["episode_rates"];
  EXPECT_EQ(j["fall_rate"], 0.25);
  EXPECT_EQ(j["stuck_rate"], 0.25);
  EXPECT_EQ(j["collision_rate"], 0.25);
  EXPECT_EQ(j["fell"], 1);
  EXPECT_EQ(j["fall_rule"]["drop_m"], 0.75);
  EXPECT_EQ(j["stuck_rule"]["window_actions"], 6);
  EXPECT_EQ(j["stuck_rule"]["distance_m"], options.bridge.stuck.distance_m);
}

}  // namespace
}  // namespace navbridge::bridge
