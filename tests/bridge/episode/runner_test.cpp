#include "bridge/episode/runner.h"
#include "bridge/run/nav_graph_view.h"

#include <gtest/gtest.h>

#include "agent/oracle_agent.h"
#include "agent/replay_agent.h"
#include "sim/collision.h"
#include "sim/physics.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/house_world.h"
#include "tests/common/scene_fixtures.h"

namespace navbridge::bridge {
namespace {

namespace fx = navbridge::testing;

using HouseWorld = navbridge::testing::HouseWorld;

Episode episode(std::vector<int> path, double heading = 0.0) {
  Episode e;
  e.instr_id = "1_0";
  e.scan = "house";
  for (int i : path) e.path.push_back(fx::vpId(i));
  e.heading_rad = heading;
  return e;
}

EpisodeRecord runOracle(const EmbodiedWorld& w, BridgeMode mode, const Episode& e,
                        std::uint64_t seed = 7) {
  BridgeConfig cfg;
  cfg.mode = mode;
  EpisodeRunner runner(w, cfg);
  NavGraphView view(*w.graph);
  agent::OracleAgent oracle(view, e.path);
  return runner.run(e, oracle, seed);
}

class EmbodiedModes : public ::testing::TestWithParam<BridgeMode> {};

TEST_P(EmbodiedModes, OracleReachesTheGoal) {
  const HouseWorld house;
  const EmbodiedWorld w = house.world();
  const Episode e = episode({0, 1, 3}, 1.0);
  const EpisodeRecord r = runOracle(w, GetParam(), e);
  EXPECT_EQ(r.end, EpisodeEnd::kStop);
  ASSERT_EQ(r.actions.size(), 2u);
  for (const auto& a : r.actions) EXPECT_EQ(a.outcome, ActionOutcome::kReached) << a.reason;
  EXPECT_EQ(r.discrete_path, (std::vector<std::string>{fx::vpId(0), fx::vpId(1), fx::vpId(3)}));
  EXPECT_EQ(r.discrete.success, 1.0);
  EXPECT_EQ(r.discrete.ndtw, 1.0);
  EXPECT_EQ(r.continuous.success, 1.0);
  EXPECT_LT(r.continuous.navigation_error, 0.25);
  EXPECT_GT(r.continuous.ndtw, 0.8);
  EXPECT_GT(r.trajectory.size(), 2u);
  if (GetParam() != BridgeMode::kTeleport) {
    // n1 -> n3 crosses the wall at y = 3.5 in a straight line: the plan detours.
    EXPECT_FALSE(r.actions[1].straight);
    EXPECT_GT(r.continuous.trajectory_length, w.graph->distance(0, 3));
    EXPECT_GT(r.sim_time_s, 3.0);
  }
  // Trajectory samples are at least every record period while moving.
  for (std::size_t i = 1; i < r.trajectory.size(); ++i) {
    EXPECT_LE(r.trajectory[i].t_s - r.trajectory[i - 1].t_s, 0.25 + 1e-9);
  }
}

TEST_P(EmbodiedModes, SameSeedSameRecord) {
  const HouseWorld house;
  const EmbodiedWorld w = house.world();
  const Episode e = episode({0, 1, 2, 3}, 2.0);
  EXPECT_EQ(recordToJson(runOracle(w, GetParam(), e)), recordToJson(runOracle(w, GetParam(), e)));
}

INSTANTIATE_TEST_SUITE_P(Modes, EmbodiedModes,
                         ::testing::Values(BridgeMode::kTeleport, BridgeMode::kKinematic,
                                           BridgeMode::kPhysics),
                         [](const auto& p) { return std::string(bridgeModeName(p.param)); });

TEST(Embodied, WideBodyCannotPassTheDoorway) {
  const HouseWorld house;
  // 0.9 m doorways: a body of radius 0.5 does not fit.
  const EmbodiedWorld w = house.world(0.5, 1.2);
  const EpisodeRecord r = runOracle(w, BridgeMode::kPhysics, episode({0, 1, 3}));
  ASSERT_FALSE(r.actions.empty());
  EXPECT_EQ(r.actions[0].outcome, ActionOutcome::kNoPlan);
  EXPECT_EQ(r.discrete.success, 0.0);
  EXPECT_EQ(r.continuous.success, 0.0);
  EXPECT_EQ(r.first_failure, "no-plan");
}

TEST(Embodied, CandidatesAreRelativeToTheTruePose) {
  const HouseWorld house;
  const EmbodiedWorld w = house.world();
  // A replay agent that records what it saw: n0's only neighbour n1 is due +x (heading pi/2);
  // facing heading 0, it is 90 degrees to the right.
  struct Probe : agent::Agent {
    agent::Observation seen;
    std::string name() const override { return "probe"; }
    void reset(const agent::EpisodeStart&) override {}
    agent::Action act(const agent::Observation& o) override {
      seen = o;
      return agent::Action::Stop();
    }
  } probe;
  BridgeConfig cfg;
  cfg.mode = BridgeMode::kKinematic;
  EpisodeRunner runner(w, cfg);
  const EpisodeRecord r = runner.run(episode({0, 1}, 0.0), probe, 1);
  ASSERT_EQ(probe.seen.candidates.size(), 1u);
  EXPECT_EQ(probe.seen.candidates[0].viewpoint_id, fx::vpId(1));
  EXPECT_NEAR(probe.seen.candidates[0].rel_heading_rad, kPi / 2, 1e-9);
  // The body's camera is 1.25 m above the floor, the graph's 1.5 m: candidates are measured
  // from the graph's camera height (candidateOrigin), so n1, on the same floor, is
  // level, as teleport sees it, and not 7 degrees up.
  EXPECT_NEAR(probe.seen.candidates[0].rel_elevation_rad, 0.0, 1e-9);
  EXPECT_EQ(r.end, EpisodeEnd::kStop);
  EXPECT_EQ(r.continuous.success, 1.0);  // 2 m from the goal
  // From the body's camera (how older MARVAL checkpoints were trained) it looks up at n1.
  cfg.candidates = CandidateOrigin::kBodyCamera;
  EpisodeRunner body_camera(w, cfg);
  body_camera.run(episode({0, 1}, 0.0), probe, 1);
  EXPECT_NEAR(probe.seen.candidates[0].rel_elevation_rad, std::atan2(0.25, 2.0), 1e-9);
  EXPECT_NEAR(probe.seen.candidates[0].rel_heading_rad, kPi / 2, 1e-9);
}

TEST(Embodied, ReplayOffTheGraphStops) {
  const HouseWorld house;
  const EmbodiedWorld w = house.world();
  BridgeConfig cfg;
  cfg.mode = BridgeMode::kTeleport;
  EpisodeRunner runner(w, cfg);
  agent::ReplayAgent replay({fx::vpId(0), fx::vpId(2)});  // 0 and 2 are not adjacent
  const EpisodeRecord r = runner.run(episode({0, 1, 2}), replay, 1);
  EXPECT_TRUE(replay.diverged());
  EXPECT_TRUE(r.actions.empty());
  EXPECT_EQ(r.end, EpisodeEnd::kStop);
  EXPECT_EQ(r.discrete.success, 0.0);
}

TEST(Embodied, EpisodeSeedsDependOnRunSeedAndId) {
  EXPECT_EQ(episodeSeed(1, "5_0"), episodeSeed(1, "5_0"));
  EXPECT_NE(episodeSeed(1, "5_0"), episodeSeed(2, "5_0"));
  EXPECT_NE(episodeSeed(1, "5_0"), episodeSeed(1, "5_1"));
}

}  // namespace
}  // namespace navbridge::bridge
