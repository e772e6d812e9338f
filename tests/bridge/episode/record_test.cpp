// The episode record's one writer and reader (bridge/episode/record.h): round trips of real
// records in every mode, with noise and with an error, the name tables, and bad input.

#include "bridge/episode/record.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "agent/oracle_agent.h"
#include "agent/replay_agent.h"
#include "bridge/episode/runner.h"
#include "bridge/run/nav_graph_view.h"
#include "sim/core/json_input.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/house_world.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fx = navbridge::testing;
using ::testing::HasSubstr;

Episode houseEpisode() {
  Episode e;
  e.instr_id = "1_0";
  e.scan = "house";
  for (int i : {0, 1, 2, 3}) e.path.push_back(fx::vpId(i));
  e.heading_rad = 1.0;
  return e;
}

EpisodeRecord runHouse(const fx::HouseWorld& h, BridgeMode mode, bool noisy, bool random) {
  const EmbodiedWorld w = h.world();
  BridgeConfig cfg;
  cfg.mode = mode;
  if (noisy) cfg.noise = loadNoiseConfig(fx::sourceDir() + "/configs/noise/locobot.yaml");
  EpisodeRunner runner(w, cfg);
  NavGraphView view(*w.graph);
  if (random) {
    agent::RandomAgent agent(0.2);
    return runner.run(houseEpisode(), agent, 5);
  }
  agent::OracleAgent oracle(view, houseEpisode().path);
  return runner.run(houseEpisode(), oracle, 5);
}

TEST(Record, RoundTripsEveryModeWithAndWithoutNoise) {
  const fx::HouseWorld house;
  int actions = 0;
  for (BridgeMode mode : {BridgeMode::kTeleport, BridgeMode::kKinematic, BridgeMode::kPhysics}) {
    for (bool noisy : {false, true}) {
      if (noisy && mode == BridgeMode::kTeleport) continue;
      for (bool random : {false, true}) {
        const EpisodeRecord r = runHouse(house, mode, noisy, random);
        const std::string line = recordToJson(r);
        const EpisodeRecord back = recordFromJson(line, "test");
        EXPECT_EQ(recordToJson(back), line) << bridgeModeName(mode) << " noisy " << noisy;
        EXPECT_EQ(back.mode, mode);
        EXPECT_EQ(back.end, r.end);
        EXPECT_EQ(back.noisy, noisy && !r.actions.empty());
        ASSERT_EQ(back.actions.size(), r.actions.size());
        for (std::size_t i = 0; i < r.actions.size(); ++i) {
          EXPECT_EQ(back.actions[i].outcome, r.actions[i].outcome);
          EXPECT_EQ(back.actions[i].planned_path, r.actions[i].planned_path);
        }
        EXPECT_EQ(back.trajectory.size(), r.trajectory.size());
        EXPECT_EQ(back.contact_points.size(), r.contact_points.size());
        actions += static_cast<int>(r.actions.size());
      }
    }
  }
  EXPECT_GT(actions, 10);
}

TEST(Record, AFailedEpisodeAndANonFiniteMetricRoundTrip) {
  EpisodeRecord r;
  r.instr_id = "7_2";
  r.scan = "house";
  r.mode = BridgeMode::kKinematic;
  r.agent = "cmd";
  r.end = EpisodeEnd::kError;
  r.error = "agent crashed";
  r.first_failure = "error";
  r.discrete.navigation_error = std::numeric_limits<double>::infinity();
  r.continuous.navigation_error = std::numeric_limits<double>::infinity();
  const std::string line = recordToJson(r);
  EXPECT_THAT(line, HasSubstr("\"navigation_error\":null"));
  const EpisodeRecord back = recordFromJson(line, "test");
  EXPECT_EQ(back.end, EpisodeEnd::kError);
  EXPECT_EQ(back.error, "agent crashed");
  EXPECT_TRUE(std::isinf(back.discrete.navigation_error));
  EXPECT_TRUE(std::isinf(back.continuous.navigation_error));
  EXPECT_EQ(recordToJson(back), line);
}

TEST(Record, NameTablesAreOneToOne) {
  for (const auto& [outcome, name] : kActionOutcomeNames) {
    EXPECT_EQ(actionOutcomeName(outcome), name);
    EXPECT_EQ(parseActionOutcome(name), outcome);
  }
  for (const auto& [end, name] : kEpisodeEndNames) {
    EXPECT_EQ(episodeEndName(end), name);
    EXPECT_EQ(parseEpisodeEnd(name), end);
  }
  for (const auto& [mode, name] : kBridgeModeNames) {
    EXPECT_EQ(bridgeModeName(mode), name);
    EXPECT_EQ(parseBridgeMode(std::string(name)), mode);
  }
  EXPECT_FALSE(parseActionOutcome("arrived").has_value());
  EXPECT_FALSE(parseEpisodeEnd("done").has_value());
  EXPECT_EQ(planFailureOutcome(PlanStatus::kGoalInCollision), ActionOutcome::kGoalInCollision);
}

TEST(Record, BadRecordsNameTheSourceAndTheField) {
  const fx::HouseWorld house;
  const std::string line = recordToJson(runHouse(house, BridgeMode::kKinematic, false, false));
  Json j = Json::parse(line);
  j["actions"][0]["outcome"] = "arrived";
  EXPECT_THAT(fx::inputErrorOf([&] { recordFromJson(j.dump(), "run/episodes.jsonl: line 3"); }),
              HasSubstr("run/episodes.jsonl: line 3"));
  EXPECT_THAT(fx::inputErrorOf([&] { recordFromJson(j.dump(), "f"); }),
              HasSubstr("actions[0].outcome"));
  j = Json::parse(line);
  j.erase("discrete");
  EXPECT_THAT(fx::inputErrorOf([&] { recordFromJson(j.dump(), "f"); }), HasSubstr("discrete"));
  j = Json::parse(line);
  j["end"] = "done";
  EXPECT_THAT(fx::inputErrorOf([&] { recordFromJson(j.dump(), "f"); }),
              HasSubstr("expected stop, max-actions, fell or error, got done"));
  EXPECT_THAT(fx::inputErrorOf([&] { recordFromJson("{\"instr_id\": ", "f"); }), HasSubstr("f"));
  j = Json::parse(line);
  ASSERT_GE(j["trajectory"].size(), 2u);
  j["trajectory"][1][2] = "x";
  EXPECT_THAT(fx::inputErrorOf([&] { recordFromJson(j.dump(), "f"); }),
              HasSubstr("trajectory[1][2]"));
  j["trajectory"][1] = {1.0, 2.0};
  EXPECT_THAT(fx::inputErrorOf([&] { recordFromJson(j.dump(), "f"); }),
              HasSubstr("expected [t_s, x, y, z, heading_rad]"));
}

class RecordFile : public fx::TempDirTest {};

TEST_F(RecordFile, ReadsEveryLineAndNamesABadOne) {
  const fx::HouseWorld house;
  const EpisodeRecord r = runHouse(house, BridgeMode::kTeleport, false, false);
  const std::string file = path("episodes.jsonl");
  std::ofstream(file) << recordToJson(r) << "\n\n" << recordToJson(r) << "\n{}\n";
  EXPECT_THAT(fx::inputErrorOf([&] { readRecordFile(file); }), HasSubstr(file + ": line 4"));
  std::ofstream(file) << recordToJson(r) << "\n\n" << recordToJson(r) << "\n";
  const std::vector<EpisodeRecord> all = readRecordFile(file);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(recordToJson(all[1]), recordToJson(r));
}

TEST(Record, MetricValuesHaveTheRecordsNames) {
  EpisodeMetrics d;
  d.steps = 4;
  ContinuousMetrics c;
  c.collisions = 2;
  const std::string line = [&] {
    EpisodeRecord r;
    r.discrete = d;
    r.continuous = c;
    return recordToJson(r);
  }();
  const Json j = Json::parse(line);
  for (const auto& [name, v] : metricValues(d)) EXPECT_TRUE(j["discrete"].contains(name)) << name;
  for (const auto& [name, v] : metricValues(c)) EXPECT_TRUE(j["continuous"].contains(name)) << name;
  EXPECT_EQ(metricValues(d).size() + 0, j["discrete"].size());
  EXPECT_EQ(metricValues(c).size() + 1, j["continuous"].size());  // less the boolean
}

}  // namespace
}  // namespace navbridge::bridge
