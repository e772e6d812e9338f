// The runner's actions off the graph (bridge/episode/runner_moves_space.cpp): low-level moves,
// waypoints and commands in teleport, kinematic and physics mode, sliding, and the fall and
// stuck flags of the record.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "agent/agent.h"
#include "bridge/episode/record.h"
#include "bridge/episode/runner.h"
#include "sim/collision.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/physics.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/house_world.h"
#include "tests/common/scene_fixtures.h"

namespace navbridge::bridge {
namespace {

namespace fx = navbridge::testing;

// An agent that answers a fixed list of actions in one space, then STOP.
class ScriptedAgent : public agent::Agent {
 public:
  ScriptedAgent(agent::ActionSpace space, std::vector<agent::Action> actions)
      : space_(space), actions_(std::move(actions)) {}
  std::string name() const override { return "scripted"; }
  agent::ActionSpace actionSpace() const override { return space_; }
  void reset(const agent::EpisodeStart&) override { next_ = 0; }
  agent::Action act(const agent::Observation& obs) override {
    observations_.push_back(obs);
    // The geodesic lives as long as the episode: read it now.
    if (obs.geodesic) goals_.push_back(obs.geodesic->goal());
    return next_ < actions_.size() ? actions_[next_++] : agent::Action::Stop();
  }
  std::vector<agent::Observation> observations_;
  std::vector<agent::GeodesicView::Point> goals_;

 private:
  agent::ActionSpace space_;
  std::vector<agent::Action> actions_;
  std::size_t next_ = 0;
};

// A scene with a two-node graph: node 0 at (x0, y0), node 1 at (x1, y1), cameras 1.5 m above
// the floor at `z0` / `z1`.
struct SceneWorld {
  SceneWorld(sim::Scene s, Eigen::Vector3d n0, Eigen::Vector3d n1)
      : scene(std::move(s)),
        collision(scene),
        physics(scene),
        graph(fx::makeGraph("scene", {n0, n1}, {{0, 1}})) {}
  sim::Scene scene;
  sim::CollisionWorld collision;
  sim::PhysicsScene physics;
  std::unique_ptr<NavGraph> graph;
  EmbodiedWorld world() const {
    EmbodiedWorld w;
    w.name = "scene";
    w.graph = graph.get();
    w.collision = &collision;
    w.physics = &physics;
    w.body.name = "test";
    w.body.max_step_height_m = 0.1;
    return w;
  }
};

Episode episode(double heading_rad) {
  Episode e;
  e.instr_id = "1_0";
  e.scan = "scene";
  e.path = {fx::vpId(0), fx::vpId(1)};
  e.heading_rad = heading_rad;
  return e;
}

std::vector<agent::Action> repeat(agent::Action a, int n) { return std::vector(n, a); }

EpisodeRecord run(const EmbodiedWorld& w, BridgeConfig cfg, agent::Agent& a, const Episode& e) {
  EpisodeRunner runner(w, cfg);
  return runner.run(e, a, 3);
}

BridgeConfig config(BridgeMode mode) {
  BridgeConfig cfg;
  cfg.mode = mode;
  return cfg;
}

const Eigen::Vector3d kN0(0.0, 0.0, 1.5), kN1(0.0, 2.0, 1.5);

class LowLevelModes : public ::testing::TestWithParam<BridgeMode> {};

TEST_P(LowLevelModes, ForwardAndTurnsMoveByTheBodysStepAndAngle) {
  const SceneWorld sw(fx::flatFloorScene(), kN0, kN1);
  EmbodiedWorld w = sw.world();
  w.body.forward_step_m = 0.25;
  w.body.turn_angle_rad = degToRad(30.0);
  ScriptedAgent a(agent::ActionSpace::kLowLevel,
                  {agent::Action::Forward(), agent::Action::Forward(), agent::Action::TurnRight(),
                   agent::Action::TurnLeft(), agent::Action::TurnLeft()});
  const EpisodeRecord r = run(w, config(GetParam()), a, episode(0.0));
  EXPECT_EQ(r.action_space, "lowlevel");
  EXPECT_EQ(r.end, EpisodeEnd::kStop);
  ASSERT_EQ(r.actions.size(), 5u);
  EXPECT_EQ(r.actions[0].move, "forward");
  EXPECT_DOUBLE_EQ(r.actions[0].move_distance_m, 0.25);
  EXPECT_EQ(r.actions[2].move, "turn-right");
  EXPECT_DOUBLE_EQ(r.actions[2].move_heading_rad, degToRad(30.0));
  EXPECT_EQ(r.actions[3].move, "turn-left");
  for (const auto& act : r.actions) EXPECT_EQ(act.outcome, ActionOutcome::kReached) << act.reason;
  // Two forward steps along +y, and a net turn of 30 degrees to the left.
  const PoseSample& end = r.trajectory.back();
  EXPECT_NEAR(end.p_W.y(), 0.5, 0.02);
  EXPECT_NEAR(end.p_W.x(), 0.0, 0.02);
  EXPECT_NEAR(wrapPi(end.heading_rad), -degToRad(30.0), 0.02);
  // The agent sees its believed pose and a geodesic to the goal.
  ASSERT_EQ(a.observations_.size(), 6u);
  EXPECT_NEAR(a.observations_[1].y_m, 0.25, 0.02);
  ASSERT_EQ(a.goals_.size(), 6u);
  EXPECT_NEAR(a.goals_[0][1], 2.0, 1e-9);
  // The continuous metrics come from the true trajectory, OSR and SDTW included.
  EXPECT_NEAR(r.continuous.trajectory_length, 0.5, 0.03);
  ASSERT_TRUE(r.continuous.oracle_success.has_value());
  EXPECT_EQ(*r.continuous.oracle_success, 1.0);
  EXPECT_EQ(r.continuous.success, 1.0);
  EXPECT_DOUBLE_EQ(*r.continuous.sdtw, r.continuous.ndtw);
  EXPECT_FALSE(r.fell);
  EXPECT_FALSE(r.stuck);
  // The record round-trips with its moves.
  const std::string line = recordToJson(r);
  EXPECT_EQ(recordToJson(recordFromJson(line, "test")), line);
  EXPECT_EQ(recordFromJson(line, "test").actions[2].move, "turn-right");
}

TEST_P(LowLevelModes, AWaypointIsPlannedAroundTheWallAndCapped) {
  // The wall at y = 3 spans the floor's width: a waypoint beyond it has no plan; one short of
  // it is reached, its distance capped.
  const SceneWorld sw(fx::wallScene(3.0), kN0, kN1);
  BridgeConfig cfg = config(GetParam());
  cfg.waypoint_max_m = 1.5;
  ScriptedAgent a(agent::ActionSpace::kWaypoint,
                  {agent::Action::Waypoint(0.0, 10.0), agent::Action::Waypoint(kPi / 2, 1.0)});
  const EpisodeRecord r = run(sw.world(), cfg, a, episode(0.0));
  ASSERT_EQ(r.actions.size(), 2u);
  EXPECT_EQ(r.actions[0].move, "waypoint");
  EXPECT_DOUBLE_EQ(r.actions[0].move_distance_m, 1.5);
  EXPECT_EQ(r.actions[0].outcome, ActionOutcome::kReached) << r.actions[0].reason;
  EXPECT_EQ(r.actions[1].outcome, ActionOutcome::kReached) << r.actions[1].reason;
  const PoseSample& end = r.trajectory.back();
  EXPECT_NEAR(end.p_W.x(), 1.0, 0.25);
  EXPECT_NEAR(end.p_W.y(), 1.5, 0.25);
}

TEST_P(LowLevelModes, ACommandTurnsThenMovesBackward) {
  const SceneWorld sw(fx::flatFloorScene(), kN0, kN1);
  ScriptedAgent a(agent::ActionSpace::kCommand, {agent::Action::Command(kPi / 2, -0.75)});
  const EpisodeRecord r = run(sw.world(), config(GetParam()), a, episode(0.0));
  ASSERT_EQ(r.actions.size(), 1u);
  EXPECT_EQ(r.actions[0].outcome, ActionOutcome::kReached) << r.actions[0].reason;
  // Turned to face +x, then backed up along -x.
  EXPECT_NEAR(r.trajectory.back().p_W.x(), -0.75, 0.03);
  EXPECT_NEAR(r.trajectory.back().p_W.y(), 0.0, 0.03);
  EXPECT_NEAR(r.trajectory.back().heading_rad, kPi / 2, 0.03);
}

TEST_P(LowLevelModes, ABodyDrivenIntoAWallIsStuckAndCollides) {
  // Facing the wall 0.8 m ahead: after three steps every FORWARD hits it.
  const SceneWorld sw(fx::wallScene(3.0), Eigen::Vector3d(0, 2.0, 1.5),
                      Eigen::Vector3d(0, -2, 1.5));
  BridgeConfig cfg = config(GetParam());
  cfg.sliding = false;
  ScriptedAgent a(agent::ActionSpace::kLowLevel, repeat(agent::Action::Forward(), 16));
  const EpisodeRecord r = run(sw.world(), cfg, a, episode(0.0));
  ASSERT_EQ(r.actions.size(), 16u);
  EXPECT_TRUE(r.stuck);
  EXPECT_GE(r.stuck_action, 10);
  EXPECT_GT(r.contacts, 0);
  // Teleport and kinematic moves are blocked; in physics the controller says blocked or the
  // physics world's stuck detector fires first.
  const ActionOutcome last = r.actions.back().outcome;
  EXPECT_TRUE(last == ActionOutcome::kBlocked || last == ActionOutcome::kStuck) << last;
  EXPECT_LT(r.trajectory.back().p_W.y(), 2.9 - 0.1 + 1e-6);
  EXPECT_GT(r.trajectory.back().p_W.y(), 2.6);
  const Json j = Json::parse(recordToJson(r));
  EXPECT_TRUE(j["stuck"].get<bool>());
  EXPECT_FALSE(j.contains("fell"));
}

TEST_P(LowLevelModes, TurningOnTheSpotIsNotStuckButOscillatingIs) {
  const SceneWorld sw(fx::flatFloorScene(), kN0, kN1);
  ScriptedAgent turner(agent::ActionSpace::kLowLevel, repeat(agent::Action::TurnLeft(), 12));
  EXPECT_FALSE(run(sw.world(), config(GetParam()), turner, episode(0.0)).stuck);
  std::vector<agent::Action> back_and_forth;
  for (int i = 0; i < 6; ++i) {
    back_and_forth.push_back(agent::Action::TurnLeft());
    back_and_forth.push_back(agent::Action::TurnRight());
  }
  ScriptedAgent dithering(agent::ActionSpace::kLowLevel, back_and_forth);
  const EpisodeRecord r = run(sw.world(), config(GetParam()), dithering, episode(0.0));
  EXPECT_TRUE(r.stuck);
  EXPECT_EQ(r.stuck_action, 9);  // the first window of 10 actions ends at action 9
}

INSTANTIATE_TEST_SUITE_P(Modes, LowLevelModes,
                         ::testing::Values(BridgeMode::kTeleport, BridgeMode::kKinematic,
                                           BridgeMode::kPhysics),
                         [](const auto& p) { return std::string(bridgeModeName(p.param)); });

TEST(LowLevelTeleport, SlidingMovesAlongTheWallAndNoSlidingStays) {
  // 45 degrees into the wall from 0.1 m short of touching it: with sliding the body ends
  // along the wall; without, where it was.
  const SceneWorld sw(fx::wallScene(3.0), Eigen::Vector3d(0, 2.7, 1.5),
                      Eigen::Vector3d(0, -2, 1.5));
  for (const bool sliding : {true, false}) {
    BridgeConfig cfg = config(BridgeMode::kTeleport);
    cfg.sliding = sliding;
    ScriptedAgent a(agent::ActionSpace::kLowLevel, {agent::Action::Forward()});
    EmbodiedWorld w = sw.world();
    w.body.forward_step_m = 0.5;
    const EpisodeRecord r = run(w, cfg, a, episode(kPi / 4));
    ASSERT_EQ(r.actions.size(), 1u);
    EXPECT_EQ(r.actions[0].outcome, ActionOutcome::kBlocked);
    EXPECT_EQ(r.actions[0].blocking_object, fx::kWallObjectId);
    EXPECT_EQ(r.contacts, 1);
    const Eigen::Vector3d end = r.trajectory.back().p_W;
    if (sliding) {
      // The move's part along the wall is kept, its part into the wall dropped.
      EXPECT_NEAR(end.x(), 0.5 * std::sqrt(0.5), 0.02);
      EXPECT_NEAR(end.y(), 2.8, 0.02);  // against the wall (radius 0.1)
    } else {
      EXPECT_NEAR(end.x(), 0.0, 1e-9);
      EXPECT_NEAR(end.y(), 2.7, 1e-9);
    }
  }
}

TEST(LowLevelPhysics, ABodyDrivenOffALedgeFalls) {
  // On a 1 m platform (y >= 2) facing its edge: FORWARD steps take the body over it.
  const SceneWorld sw(fx::ledgeScene(1.0), Eigen::Vector3d(0, 2.6, 2.5),
                      Eigen::Vector3d(0, 0, 1.5));
  ScriptedAgent a(agent::ActionSpace::kLowLevel, repeat(agent::Action::Forward(), 8));
  const EpisodeRecord r = run(sw.world(), config(BridgeMode::kPhysics), a, episode(kPi));
  EXPECT_EQ(r.end, EpisodeEnd::kFell);
  EXPECT_TRUE(r.fell);
  EXPECT_EQ(r.actions.back().outcome, ActionOutcome::kFell);
  EXPECT_NE(r.actions.back().reason.find("below where the move began"), std::string::npos)
      << r.actions.back().reason;
  EXPECT_TRUE(recordFromJson(recordToJson(r), "test").fell);
}

TEST(LowLevelTeleport, ALedgeStopsADiscreteMoveWithoutAFall) {
  // Teleport moves are checked as on a navmesh: the body stops at the edge.
  const SceneWorld sw(fx::ledgeScene(1.0), Eigen::Vector3d(0, 2.6, 2.5),
                      Eigen::Vector3d(0, 0, 1.5));
  ScriptedAgent a(agent::ActionSpace::kLowLevel, repeat(agent::Action::Forward(), 8));
  const EpisodeRecord r = run(sw.world(), config(BridgeMode::kTeleport), a, episode(kPi));
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.end, EpisodeEnd::kStop);
  EXPECT_GT(r.trajectory.back().p_W.y(), 1.9);
  EXPECT_NEAR(r.trajectory.back().p_W.z(), 1.0, 1e-6);
}

TEST(LowLevelInput, InvalidMovesEndTheEpisodeWithAnError) {
  const SceneWorld sw(fx::flatFloorScene(), kN0, kN1);
  ScriptedAgent waypoint(agent::ActionSpace::kWaypoint,
                         {agent::Action::Waypoint(std::nan(""), 1.0)});
  const EpisodeRecord r = run(sw.world(), config(BridgeMode::kKinematic), waypoint, episode(0.0));
  EXPECT_EQ(r.end, EpisodeEnd::kError);
  EXPECT_NE(r.error.find("waypoint"), std::string::npos) << r.error;
  ScriptedAgent command(agent::ActionSpace::kCommand, {agent::Action::Command(0.0, 1e6)});
  const EpisodeRecord c = run(sw.world(), config(BridgeMode::kKinematic), command, episode(0.0));
  EXPECT_EQ(c.end, EpisodeEnd::kError);
  EXPECT_NE(c.error.find("at most 100 m"), std::string::npos) << c.error;
}

TEST(LowLevelInput, ActionsOffTheGraphNeedAScene) {
  const auto graph = fx::makeGraph("scene", {kN0, kN1}, {{0, 1}});
  EmbodiedWorld w;
  w.name = "scene";
  w.graph = graph.get();
  EpisodeRunner runner(w, config(BridgeMode::kTeleport));
  EXPECT_THROW(runner.reset(episode(0.0), 1, "scripted", agent::ActionSpace::kLowLevel),
               InputError);
}

TEST(LowLevelGraph, GraphAgentsAreUnchangedAndNotStuck) {
  // The graph space still records no move and no action space; the oracle is never stuck.
  const fx::HouseWorld house;
  ScriptedAgent a(agent::ActionSpace::kGraph, {agent::Action::MoveTo(0)});
  Episode e;
  e.instr_id = "1_0";
  e.scan = "house";
  e.path = {fx::vpId(0), fx::vpId(1)};
  const EpisodeRecord r = run(house.world(), config(BridgeMode::kPhysics), a, e);
  EXPECT_EQ(r.action_space, "graph");
  EXPECT_TRUE(r.actions[0].move.empty());
  const Json j = Json::parse(recordToJson(r));
  EXPECT_FALSE(j.contains("action_space"));
  EXPECT_FALSE(j["actions"][0].contains("move"));
  EXPECT_FALSE(r.stuck);
}

}  // namespace
}  // namespace navbridge::bridge
