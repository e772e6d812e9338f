#include "bridge/episode/session.h"

#include <gtest/gtest.h>

#include "agent/oracle_agent.h"
#include "bridge/run/nav_graph_view.h"
#include "sim/collision.h"
#include "sim/physics.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/house_world.h"
#include "tests/common/scene_fixtures.h"

namespace navbridge::bridge {
namespace {

namespace fx = navbridge::testing;

using HouseWorld = navbridge::testing::HouseWorld;

Episode episode(std::vector<int> path, const std::string& id = "1_0") {
  Episode e;
  e.instr_id = id;
  e.scan = "house";
  for (int i : path) e.path.push_back(fx::vpId(i));
  e.heading_rad = 1.0;
  return e;
}

class SessionModes : public ::testing::TestWithParam<BridgeMode> {};

// Driving a session with the oracle's choices gives exactly EpisodeRunner::run's record.
TEST_P(SessionModes, StepByStepEqualsRun) {
  const HouseWorld house;
  const EmbodiedWorld w = house.world();
  BridgeConfig cfg;
  cfg.mode = GetParam();
  const NavGraphView view(*w.graph);
  for (const auto& e : {episode({0, 1, 3}), episode({3, 2, 1, 0}, "2_0")}) {
    EpisodeRunner runner(w, cfg);
    agent::OracleAgent oracle(view, e.path);
    const EpisodeRecord expected = runner.run(e, oracle, 7);

    EmbodiedSession session(w, cfg);
    session.reset(e, 7, "oracle");
    agent::OracleAgent driver(view, e.path);
    driver.reset({});
    int steps = 0;
    while (!session.done()) {
      EXPECT_EQ(session.observation().step, steps);
      const agent::Action a = driver.act(session.observation());
      session.step(a);
      if (!a.stop) {
        ASSERT_NE(session.lastAction(), nullptr);
        EXPECT_EQ(session.lastAction()->step, steps);
      }
      ++steps;
    }
    EXPECT_EQ(recordToJson(session.record()), recordToJson(expected));
    EXPECT_EQ(session.pose().p_W, expected.trajectory.back().p_W);
    EXPECT_FALSE(session.step(agent::Action::MoveTo(0)));  // ignored after the end
  }
}

INSTANTIATE_TEST_SUITE_P(All, SessionModes,
                         ::testing::Values(BridgeMode::kTeleport, BridgeMode::kKinematic,
                                           BridgeMode::kPhysics),
                         [](const auto& param_info) {
                           return std::string(bridgeModeName(param_info.param));
                         });

TEST(EmbodiedSession, ResetDuringAnEpisodeEndsItAndDestructionMidEpisodeIsClean) {
  const HouseWorld house;
  const EmbodiedWorld w = house.world();
  BridgeConfig cfg;
  cfg.mode = BridgeMode::kTeleport;
  EmbodiedSession session(w, cfg);
  session.reset(episode({0, 1, 3}), 1);
  EXPECT_EQ(session.lastAction(), nullptr);
  ASSERT_TRUE(session.step(agent::Action::MoveTo(0)));
  EXPECT_EQ(session.observation().viewpoint_id, fx::vpId(1));
  session.reset(episode({3, 2}), 1);  // ends the first episode as a STOP
  EXPECT_FALSE(session.done());
  EXPECT_EQ(session.observation().viewpoint_id, fx::vpId(3));
  EXPECT_EQ(session.observation().step, 0);
  EXPECT_TRUE(session.step(agent::Action::MoveTo(1)));
  // Bad action: the episode ends with an error, as in run().
  EXPECT_FALSE(session.step(agent::Action::MoveTo(7)));
  EXPECT_EQ(session.record().end, EpisodeEnd::kError);
  session.reset(episode({0, 1}), 2);
  EXPECT_TRUE(session.step(agent::Action::MoveTo(0)));
  // Destroyed here, mid-episode.
}

}  // namespace
}  // namespace navbridge::bridge
