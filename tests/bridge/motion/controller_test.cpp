// The path-following controller (bridge/motion/controller.h) through Bullet: it arrives and
// brakes to rest within the limits, turns on the spot first, and ends blocked, fell or timeout
// with the reason; under wheel slip it tracks odometry; its settings load strictly.

#include "bridge/motion/controller.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <vector>

#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/physics.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

using Eigen::Vector3d;
using ::testing::HasSubstr;
namespace fx = navbridge::testing;

struct Drive {
  DriveResult result;
  std::vector<sim::BodyState> states;  // after every physics step
};

// Drives a default body (radius 0.1 m, 1 m/s, 1 m/s^2) in `scene` from `start` along `path`.
Drive drive(const sim::Scene& scene, const sim::PlanarPose& start,
            const std::vector<Vector3d>& path, const ControllerConfig& config = {},
            const DriveSlip* slip = nullptr, const sim::BodySpec& body = {}) {
  const sim::PhysicsScene physics(scene);
  sim::PhysicsWorld world(physics, body, config.physics);
  world.reset(start);
  Drive d;
  d.result = drivePath(
      world, path, config, [&](const sim::BodyState& s) { d.states.push_back(s); }, slip);
  return d;
}

TEST(Controller, ReachesTheEndOfThePathAndBrakesToRest) {
  const sim::BodySpec body;
  const ControllerConfig config;
  // An L: 2 m north (+y, heading 0), then 1.5 m east.
  const Drive d = drive(fx::flatFloorScene(), {0, 0, 0, 0}, {{0, 0, 0}, {0, 2, 0}, {1.5, 2, 0}});
  EXPECT_EQ(d.result.outcome, ActionOutcome::kReached) << d.result.reason;
  EXPECT_EQ(d.result.reason, "");
  ASSERT_FALSE(d.states.empty());
  const sim::BodyState& end = d.states.back();
  EXPECT_LT((end.pose.p_WB().head<2>() - Eigen::Vector2d(1.5, 2)).norm(), config.goal_tolerance_m);
  EXPECT_LT(end.v_W_mps.head<2>().norm(), 0.02);
  double max_speed = 0.0;
  double max_off_path = 0.0;
  for (const sim::BodyState& s : d.states) {
    max_speed = std::max(max_speed, s.v_W_mps.head<2>().norm());
    // Distance to the L (the two legs).
    const Eigen::Vector2d p = s.pose.p_WB().head<2>();
    const double leg1 = std::hypot(p.x(), std::max({0.0, p.y() - 2.0, -p.y()}));
    const double leg2 = std::hypot(std::max({0.0, p.x() - 1.5, -p.x()}), p.y() - 2.0);
    max_off_path = std::max(max_off_path, std::min(leg1, leg2));
  }
  EXPECT_LE(max_speed, body.max_linear_velocity_mps + 1e-9);
  EXPECT_GT(max_speed, 0.5 * body.max_linear_velocity_mps);
  EXPECT_LT(max_off_path, 0.5);  // pure pursuit cuts the corner by less than its look-ahead
  // 3.5 m at 1 m/s with 1 m/s^2 to speed up and slow down: a few seconds, not the budget.
  EXPECT_LT(end.time_s, 8.0);
}

TEST(Controller, TurnsOnTheSpotBeforeDrivingToAGoalBehind) {
  const ControllerConfig config;
  const Drive d = drive(fx::flatFloorScene(), {0, 0, 0, 0}, {{0, 0, 0}, {0, -2, 0}});
  EXPECT_EQ(d.result.outcome, ActionOutcome::kReached) << d.result.reason;
  bool turned = false;
  for (const sim::BodyState& s : d.states) {
    const double error = std::abs(wrapPi(s.pose.heading_rad - kPi));
    if (error > config.turn_in_place_rad + 0.1) {
      EXPECT_LT(s.pose.p_WB().head<2>().norm(), 0.05) << "moved away while turning, t " << s.time_s;
    } else {
      turned = true;
    }
  }
  EXPECT_TRUE(turned);
  EXPECT_NEAR(d.states.back().pose.y_m, -2.0, config.goal_tolerance_m);
}

TEST(Controller, AWallAcrossThePathBlocksItAndIsNamed) {
  // The wall's near face is at y = 2.9; the path runs through it.
  const Drive d = drive(fx::wallScene(3.0), {0, 0, 0, 0}, {{0, 0, 0}, {0, 5, 0}});
  EXPECT_EQ(d.result.outcome, ActionOutcome::kBlocked);
  EXPECT_THAT(d.result.reason, HasSubstr("in contact without progress for 1.0 s"));
  EXPECT_EQ(d.result.blocking_object, fx::kWallObjectId);
  const sim::BodyState& end = d.states.back();
  EXPECT_NEAR(end.pose.y_m, 2.9 - sim::BodySpec{}.radius_m, 0.05);
  EXPECT_TRUE(end.in_contact);
}

TEST(Controller, TheBudgetIsTheTimeoutOrTwiceTheNominalDriveForASlowBody) {
  ControllerConfig config;
  const sim::BodySpec body;  // 1 m/s, 90 deg/s: 6 m and a half turn take 8 s
  const std::vector<Vector3d> path{{0, 0, 0}, {0, 6, 0}};
  EXPECT_DOUBLE_EQ(actionBudgetS(config, body, path), 30.0);
  config.action_timeout_s = 1.0;
  EXPECT_NEAR(actionBudgetS(config, body, path), kActionBudgetFactor * 8.0, 1e-9);
  sim::BodySpec locobot;  // 0.2 m/s, 28.6 deg/s: 30 s + 6.3 s
  locobot.max_linear_velocity_mps = 0.2;
  locobot.max_angular_velocity_radps = 0.5;
  config.action_timeout_s = 30.0;
  EXPECT_NEAR(actionBudgetS(config, locobot, path), 2.0 * (30.0 + kPi / 0.5), 1e-9);
}

TEST(Controller, ABudgetSpentIsATimeout) {
  ControllerConfig config;
  config.action_timeout_s = 1.0;
  // A body that accelerates at 0.02 m/s^2 needs 24.5 s for 6 m: past its 16 s budget.
  sim::BodySpec sluggish;
  sluggish.max_linear_acceleration_mps2 = 0.02;
  const Drive d =
      drive(fx::flatFloorScene(), {0, 0, 0, 0}, {{0, 0, 0}, {0, 6, 0}}, config, nullptr, sluggish);
  EXPECT_EQ(d.result.outcome, ActionOutcome::kTimeout);
  EXPECT_EQ(d.result.reason, "16 s budget spent");
  EXPECT_NEAR(d.states.back().time_s, 16.0, 0.02);
  EXPECT_GT(d.states.back().pose.y_m, 0.2);
}

TEST(Controller, DroppingWellBelowThePathIsAFall) {
  // A 1.2 m square hole centred at (0, 3) with a basement 2 m down.
  const Drive d = drive(fx::holeScene(1.2), {0, 0, 0, 0}, {{0, 0, 0}, {0, 6, 0}});
  EXPECT_EQ(d.result.outcome, ActionOutcome::kFell);
  EXPECT_THAT(d.result.reason, HasSubstr("below the path"));
  const sim::BodyState& end = d.states.back();
  EXPECT_LT(end.pose.z_m, -0.5);
  EXPECT_NEAR(end.pose.y_m, 3.0, 0.7);
}

TEST(Controller, UnderWheelSlipItTracksOdometryAndEndsShort) {
  const DriveSlip slip{0.8, 1.0};
  const ControllerConfig config;
  const Drive d = drive(fx::flatFloorScene(), {0, 0, 0, 0}, {{0, 0, 0}, {0, 3, 0}}, config, &slip);
  // It believes it arrived; the wheels slipped, so the body is a fifth of the way short.
  EXPECT_EQ(d.result.outcome, ActionOutcome::kReached) << d.result.reason;
  const double y = d.states.back().pose.y_m;
  EXPECT_LT(y, 3.0 - config.goal_tolerance_m - 0.2);
  EXPECT_GT(y, 0.8 * (3.0 - config.goal_tolerance_m) - 0.1);
  // Without slip the same drive ends at the goal.
  const Drive exact = drive(fx::flatFloorScene(), {0, 0, 0, 0}, {{0, 0, 0}, {0, 3, 0}}, config);
  EXPECT_NEAR(exact.states.back().pose.y_m, 3.0, config.goal_tolerance_m);
}

class ControllerConfigFile : public testing::TempDirTest {
 protected:
  std::string write(const std::string& text) {
    std::ofstream(path("c.yaml")) << text;
    return path("c.yaml");
  }
  // "field" of the InputError that loading `text` throws (its source checked), or "no error".
  std::string fieldOf(const std::string& text) {
    try {
      loadControllerConfig(write(text));
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), path("c.yaml"));
      return e.field();
    }
    return "no error";
  }
};

TEST_F(ControllerConfigFile, EveryKeyIsReadStrictly) {
  const ControllerConfig c = loadControllerConfig(
      write("goal_tolerance_m: 0.3\nlookahead_m: 0.7\nturn_in_place_rad: 0.5\n"
            "heading_gain_per_s: 2\naction_timeout_s: 12\nblocked_time_s: 0.5\nprogress_m: 0.1\n"
            "fall_drop_m: 0.4\nphysics:\n  dt_s: 0.005\n  friction: 0.8\n  stuck_time_s: 1.5\n"
            "  allow_sliding: false\n"));
  EXPECT_DOUBLE_EQ(c.goal_tolerance_m, 0.3);
  EXPECT_DOUBLE_EQ(c.lookahead_m, 0.7);
  EXPECT_DOUBLE_EQ(c.turn_in_place_rad, 0.5);
  EXPECT_DOUBLE_EQ(c.heading_gain_per_s, 2.0);
  EXPECT_DOUBLE_EQ(c.action_timeout_s, 12.0);
  EXPECT_DOUBLE_EQ(c.blocked_time_s, 0.5);
  EXPECT_DOUBLE_EQ(c.progress_m, 0.1);
  EXPECT_DOUBLE_EQ(c.fall_drop_m, 0.4);
  EXPECT_DOUBLE_EQ(c.physics.dt_s, 0.005);
  EXPECT_DOUBLE_EQ(c.physics.friction, 0.8);
  EXPECT_DOUBLE_EQ(c.physics.stuck_time_s, 1.5);
  EXPECT_FALSE(c.physics.allow_sliding);
  EXPECT_DOUBLE_EQ(c.physics.gravity_mps2, sim::PhysicsConfig{}.gravity_mps2);  // untouched
}

TEST_F(ControllerConfigFile, BadKeysAndValuesNameTheFileAndField) {
  EXPECT_EQ(fieldOf("speed: 3\n"), "speed");
  EXPECT_EQ(fieldOf("lookahead_m: far\n"), "lookahead_m");
  EXPECT_EQ(fieldOf("goal_tolerance_m: 0\n"), "goal_tolerance_m");
  EXPECT_EQ(fieldOf("action_timeout_s: -1\n"), "action_timeout_s");
  EXPECT_EQ(fieldOf("physics: 3\n"), "physics");
  EXPECT_EQ(fieldOf("physics:\n  gravity: 3\n"), "physics.gravity");
  EXPECT_EQ(fieldOf("physics:\n  dt_s: 0\n"), "physics.dt_s");
  EXPECT_EQ(fieldOf("physics:\n  allow_sliding: sometimes\n"), "physics.allow_sliding");
  EXPECT_EQ(fieldOf("progress_m: 0\n"), "no error");
}

}  // namespace
}  // namespace navbridge::bridge
