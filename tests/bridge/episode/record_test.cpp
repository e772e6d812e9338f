// The episode record's one writer and reader (bridge/episode/record.h): round trips of real
// records in every mode, with noise and with an error, the name tables, and bad input.

#include "bridge/episode/record.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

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

// The oracle, until it throws at step `throw_at` (as a crashing agent's reader does).
class ThrowingOracle : public agent::Agent {
 public:
  ThrowingOracle(const NavGraphView& view, std::vector<std::string> reference, int throw_at)
      : oracle_(view, std::move(reference)), throw_at_(throw_at) {}
  std::string name() const override { return "throwing"; }
  void reset(const agent::EpisodeStart& start) override { oracle_.reset(start); }
  agent::Action act(const agent::Observation& obs) override {
    if (obs.step == throw_at_) throw std::runtime_error("agent died\nits stderr tail");
    return oracle_.act(obs);
  }

 private:
  agent::OracleAgent oracle_;
  int throw_at_;
};

TEST(Record, AnAbortedEpisodeIsAFailureFromTheLastTruePoseAndRoundTrips) {
  const fx::HouseWorld house;
  const EmbodiedWorld w = house.world();
  const NavGraph& g = *w.graph;
  for (BridgeMode mode : {BridgeMode::kTeleport, BridgeMode::kKinematic}) {
    BridgeConfig cfg;
    cfg.mode = mode;
    EpisodeRunner runner(w, cfg);
    NavGraphView view(*w.graph);
    const Episode e = houseEpisode();
    ThrowingOracle agent(view, e.path, 2);
    EXPECT_THROW(runner.run(e, agent, 5), std::runtime_error);
    const PoseSample last = runner.pose();
    const EpisodeRecord r = runner.abort(e, 5, agent.name(), "agent died");
    EXPECT_EQ(r.end, EpisodeEnd::kError);
    EXPECT_EQ(r.error, "agent died");
    EXPECT_EQ(r.first_failure, "error");
    ASSERT_EQ(r.actions.size(), 2u);  // what the agent did before it threw
    ASSERT_EQ(r.discrete_path.size(), 3u);
    EXPECT_EQ(r.discrete_path.back(), fx::vpId(2));
    // Every rate and score is 0, though the body stands 1 node from the goal (< 3 m).
    EXPECT_EQ(r.discrete.success, 0.0);
    EXPECT_EQ(r.discrete.oracle_success, 0.0);
    EXPECT_EQ(r.discrete.spl, 0.0);
    EXPECT_EQ(r.discrete.ndtw, 0.0);
    EXPECT_EQ(r.discrete.sdtw, 0.0);
    EXPECT_EQ(r.discrete.cls, 0.0);
    EXPECT_EQ(r.continuous.success, 0.0);
    EXPECT_EQ(r.continuous.spl, 0.0);
    EXPECT_EQ(r.continuous.ndtw, 0.0);
    // Distances from where the body was: the last true pose, the path so far.
    EXPECT_DOUBLE_EQ(r.discrete.navigation_error,
                     g.distance(*g.find(fx::vpId(2)), *g.find(fx::vpId(3))));
    EXPECT_GT(r.discrete.navigation_error, 0.0);
    EXPECT_LT(r.discrete.navigation_error, 3.0);  // would have been a success
    EXPECT_GT(r.continuous.navigation_error, 0.0);
    EXPECT_GT(r.continuous.trajectory_length, 0.0);
    EXPECT_EQ(r.trajectory.back().p_W, last.p_W);
    const std::string line = recordToJson(r);
    EXPECT_EQ(recordToJson(recordFromJson(line, "test")), line) << bridgeModeName(mode);

    // An agent that fails before it moves: the distances are the start's.
    ThrowingOracle at_once(view, e.path, 0);
    EXPECT_THROW(runner.run(e, at_once, 5), std::runtime_error);
    const EpisodeRecord r0 = runner.abort(e, 5, at_once.name(), "agent died");
    EXPECT_EQ(r0.discrete_path, std::vector<std::string>{fx::vpId(0)});
    EXPECT_DOUBLE_EQ(r0.discrete.navigation_error,
                     g.distance(*g.find(fx::vpId(0)), *g.find(fx::vpId(3))));
    EXPECT_DOUBLE_EQ(r0.discrete.oracle_error,
                     g.distance(*g.find(fx::vpId(0)), *g.find(fx::vpId(3))));
    EXPECT_EQ(r0.discrete.trajectory_length, 0.0);
    EXPECT_EQ(r0.continuous.trajectory_length, 0.0);
    EXPECT_GT(r0.continuous.navigation_error, 3.0);
    // An episode never started (its agent could not be made) is started to be measured.
    const EpisodeRecord r1 = runner.abort(e, 5, "cmd", "cannot start");
    EXPECT_EQ(r1.agent, "cmd");
    EXPECT_EQ(r1.error, "cannot start");
    EXPECT_EQ(r1.discrete_path, r0.discrete_path);
    EXPECT_EQ(r1.continuous.navigation_error, r0.continuous.navigation_error);
    const EpisodeRecord at_start = errorRecordAtStart(g, e, mode, "cmd", "the bridge failed");
    EXPECT_EQ(at_start.discrete.navigation_error, r0.discrete.navigation_error);
    EXPECT_EQ(at_start.continuous.navigation_error, at_start.discrete.navigation_error);
    EXPECT_FALSE(at_start.continuous.navigation_error_euclidean);
    EXPECT_EQ(at_start.discrete.success, 0.0);
    const std::string start_line = recordToJson(at_start);
    EXPECT_EQ(recordToJson(recordFromJson(start_line, "test")), start_line);
  }
}

TEST(Record, NormalRecordsCarryNoNewFieldsAndOldRecordsStillRead) {
  // The record of a run without errors is what it was: the same keys as before.
  const fx::HouseWorld house;
  const Json j = Json::parse(recordToJson(runHouse(house, BridgeMode::kKinematic, false, false)));
  EXPECT_EQ(j["end"], "stop");
  EXPECT_FALSE(j.contains("error"));
  EXPECT_FALSE(j.contains("stop_reason"));
  std::vector<std::string> keys;
  for (const auto& item : j["continuous"].items()) keys.push_back(item.key());
  // Oracle success and SDTW of the true trajectory were added with the action spaces.
  EXPECT_EQ(keys, (std::vector<std::string>{"collisions", "navigation_error",
                                            "navigation_error_euclidean", "ndtw", "oracle_success",
                                            "sdtw", "spl", "success", "trajectory_length"}));
  EXPECT_FALSE(j.contains("action_space"));
  EXPECT_FALSE(j.contains("fell"));
  EXPECT_FALSE(j.contains("stuck"));
  // A record that errored before this version (metrics 0, no path) still reads.
  const std::string old =
      R"({"actions":[],"agent":"cmd","contact_points":[],"contacts":0,"continuous":)"
      R"({"collisions":0,"navigation_error":0.0,"navigation_error_euclidean":false,"ndtw":0.0,)"
      R"("spl":0.0,"success":0.0,"trajectory_length":0.0},"discrete":{"cls":0.0,)"
      R"("navigation_error":0.0,"ndtw":0.0,"oracle_error":0.0,"oracle_success":0.0,"sdtw":0.0,)"
      R"("spl":0.0,"spl_ref_length":0.0,"steps":0,"success":0.0,"trajectory_length":0.0},)"
      R"("discrete_path":[],"end":"error","error":"boom","first_failure":"error",)"
      R"("instr_id":"1_0","mode":"teleport","reference_path":[],"scan":"house",)"
      R"("sim_time_s":0.0,"trajectory":[],"true_path_length_m":0.0})";
  const EpisodeRecord r = recordFromJson(old, "old");
  EXPECT_EQ(r.end, EpisodeEnd::kError);
  EXPECT_EQ(recordToJson(r), old);
}

TEST(Record, AStopReasonIsRecordedOnlyWhenTheAgentGaveOne) {
  EpisodeRecord r;
  r.instr_id = "1_0";
  r.end = EpisodeEnd::kStop;
  r.stop_reason = "oracle: the move to b failed from this pose";
  const std::string line = recordToJson(r);
  EXPECT_EQ(Json::parse(line)["stop_reason"], r.stop_reason);
  EXPECT_EQ(recordFromJson(line, "test").stop_reason, r.stop_reason);
  EXPECT_EQ(recordToJson(recordFromJson(line, "test")), line);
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
