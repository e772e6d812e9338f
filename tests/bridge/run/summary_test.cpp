#include "bridge/run/summary.h"

#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <string>

#include "bridge/episode/record.h"
#include "bridge/run/evaluation.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {
namespace {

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

}  // namespace
}  // namespace navbridge::bridge
