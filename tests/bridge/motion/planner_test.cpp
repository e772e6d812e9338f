#include "bridge/motion/planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim/body_spec.h"
#include "sim/collision.h"
#include "tests/common/scene_fixtures.h"

namespace navbridge::bridge {
namespace {

namespace fx = navbridge::testing;

sim::BodySpec body(double radius = 0.1, double height = 1.5, double step = 0.2) {
  sim::BodySpec b;
  b.name = "test";
  b.radius_m = radius;
  b.height_m = height;
  b.max_step_height_m = step;
  b.camera_height_m = std::min(1.25, height);
  return b;
}

// Every segment of a plan is a valid straight surface walk, it starts and ends where asked.
void expectValidPlan(const Planner& planner, const PlanResult& plan, const Eigen::Vector3d& from,
                     const Eigen::Vector3d& to) {
  ASSERT_EQ(plan.status, PlanStatus::kPlanned) << plan.reason;
  ASSERT_GE(plan.path_W.size(), 2u);
  EXPECT_LT((plan.path_W.front() - from).head<2>().norm(), 1e-9);
  EXPECT_LT((plan.path_W.back() - to).head<2>().norm(), planner.config().goal_snap_m + 1e-9);
  const double top = planner.surfaceTop(from.z(), to.z());
  for (std::size_t i = 1; i < plan.path_W.size(); ++i) {
    const SurfaceWalk w = planner.walkStraight(plan.path_W[i - 1], plan.path_W[i], top);
    EXPECT_TRUE(w.ok) << "segment " << i << ": " << w.cause;
  }
}

TEST(Planner, StraightOnAFlatFloor) {
  const sim::CollisionWorld world(fx::flatFloorScene());
  const sim::BodySpec b = body();
  const Planner planner(world, b);
  const PlanResult plan = planner.plan({0, 0, 0}, {2, 1.5, 0}, 1);
  expectValidPlan(planner, plan, {0, 0, 0}, {2, 1.5, 0});
  EXPECT_TRUE(plan.straight);
  EXPECT_NEAR(plan.length_m, 2.5, 1e-9);
}

TEST(Planner, AGoalUnderAnUpperFloorIsNotReachedOnThatFloor) {
  // A ground floor and, 2.8 m above part of it, an upper floor with no way down: a goal on the
  // ground floor right under the upper floor's edge must not be "reached" up there (the
  // regression: a body stuck upstairs scored as within 0.65 m of its goal downstairs).
  const sim::CollisionWorld world(
      fx::SceneBuilder().floorRect(-2, -2, 8, 8, 0.0).floorRect(-2, -2, 3, 8, 2.8).build());
  const sim::BodySpec b = body();
  PlannerConfig cfg;
  cfg.max_iterations = 200;
  const Planner planner(world, b, cfg);
  const PlanResult plan = planner.plan({1.5, 1.0, 2.8}, {1.5, 1.6, 0.0}, 1);
  EXPECT_EQ(plan.status, PlanStatus::kNoPlan) << plan.length_m;
  EXPECT_NE(plan.reason.find("lies under another floor"), std::string::npos) << plan.reason;
  // The same goal from the ground floor is an ordinary straight walk.
  const PlanResult below = planner.plan({5.0, 1.0, 0.0}, {1.5, 1.6, 0.0}, 1);
  EXPECT_EQ(below.status, PlanStatus::kPlanned) << below.reason;
}

TEST(Planner, WallWithoutOpeningHasNoPlanAndNamesTheWall) {
  const sim::CollisionWorld world(fx::wallScene(3.0));
  const sim::BodySpec b = body();
  PlannerConfig cfg;
  cfg.max_iterations = 500;
  const Planner planner(world, b, cfg);
  const PlanResult plan = planner.plan({0, 0, 0}, {0, 6, 0}, 1);
  EXPECT_EQ(plan.status, PlanStatus::kNoPlan);
  EXPECT_EQ(plan.blocking_object, fx::kWallObjectId);
  EXPECT_EQ(plan.blocking_cause, "collision");
  EXPECT_NE(plan.reason.find("no path"), std::string::npos) << plan.reason;
}

// Only the iteration budget decides: when the wall-clock guard ends a query first, the query
// is an error, not a no-plan that would depend on the machine's load.
TEST(Planner, TheWallClockGuardNeverDecidesAResult) {
  const sim::CollisionWorld world(fx::wallScene(3.0));
  PlannerConfig cfg;
  cfg.max_iterations = 1000000000;
  cfg.max_time_s = 1e-3;
  const sim::BodySpec b = body();  // the planner keeps a reference
  const Planner planner(world, b, cfg);
  try {
    planner.plan({0, 0, 0}, {0, 6, 0}, 1);
    FAIL() << "the guard's end of a query was taken as a result";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("wall-clock guard of 0.001 s (max_time_s)"));
  }
  // A straight segment needs no OMPL and is never cut short.
  EXPECT_EQ(planner.plan({0, 0, 0}, {0, 2, 0}, 1).status, PlanStatus::kPlanned);
}

TEST(Planner, DetoursThroughADoorwayDeterministically) {
  const sim::CollisionWorld world(fx::houseScene());
  const sim::BodySpec b = body(0.18, 0.88, 0.1);
  const Planner planner(world, b);
  // From the left room to the right room through the doorway at x = 4, y in [2.5, 3.4].
  const Eigen::Vector3d from(3.0, 5.0, 0.0);
  const Eigen::Vector3d to(5.0, 5.0, 0.0);
  const PlanResult plan = planner.plan(from, to, 42);
  expectValidPlan(planner, plan, from, to);
  EXPECT_FALSE(plan.straight);
  EXPECT_EQ(plan.blocking_object, 2);  // the interior wall
  EXPECT_GT(plan.length_m, 2.0 + 0.5);
  const PlanResult again = planner.plan(from, to, 42);
  ASSERT_EQ(again.path_W.size(), plan.path_W.size());
  for (std::size_t i = 0; i < plan.path_W.size(); ++i) EXPECT_EQ(again.path_W[i], plan.path_W[i]);
}

TEST(Planner, StepsAndLedges) {
  const sim::CollisionWorld low(fx::ledgeScene(0.15));
  const sim::CollisionWorld high(fx::ledgeScene(0.3));
  const sim::BodySpec b = body(0.1, 1.5, 0.2);
  PlannerConfig cfg;
  cfg.max_iterations = 300;
  const Planner up_low(low, b, cfg);
  const PlanResult ok = up_low.plan({0, 0, 0}, {0, 4, 0.15}, 1);
  EXPECT_EQ(ok.status, PlanStatus::kPlanned) << ok.reason;
  EXPECT_TRUE(ok.straight);
  EXPECT_NEAR(ok.path_W.back().z(), 0.15, 1e-6);
  const Planner up_high(high, b, cfg);
  const PlanResult blocked = up_high.plan({0, 0, 0}, {0, 4, 0.3}, 1);
  EXPECT_EQ(blocked.status, PlanStatus::kNoPlan);
  EXPECT_EQ(blocked.blocking_cause, "step");
}

TEST(Planner, AStepTooHighIsAStepWhereverTheWalkStartsEvenPastSomethingInTheWay) {
  // A short wall at y = 1, a 0.1 m tread at y = 1.5 (a step the body takes) and a 0.3 m rise
  // onto a platform at y = 2 (one it does not). Walked in order, the tread's level change would
  // sweep into the wall first and call the segment `collision`; the rise decides.
  const sim::Scene scene = fx::SceneBuilder()
                               .floorRect(-3, -3, 3, 1.5, 0.0)
                               .box({-3, 1.5, 0}, {3, 2, 0.1})
                               .box({-3, 2, 0}, {3, 8, 0.4}, 3)
                               .wallAlongX(-0.3, 0.3, 1.0, 0.2, 0.0, 2.5, 5)
                               .build("ledge_behind_a_wall");
  const sim::CollisionWorld world(scene);
  const Planner planner(world, body(0.1, 1.5, 0.2));
  for (const double y0 : {0.0, -0.5, 1.3}) {
    const SurfaceWalk w = planner.walkStraight({0, y0, 0}, {0, 4, 0.4}, planner.surfaceTop(0, 0.4));
    EXPECT_FALSE(w.ok);
    EXPECT_EQ(w.cause, "step") << "from y " << y0;
  }
  // Without the ledge the wall is what stops it.
  const sim::Scene flat = fx::SceneBuilder()
                              .floorRect(-3, -3, 3, 8, 0.0)
                              .wallAlongX(-0.3, 0.3, 1.0, 0.2, 0.0, 2.5, 5)
                              .build("wall");
  const sim::CollisionWorld flat_world(flat);
  const Planner flat_planner(flat_world, body(0.1, 1.5, 0.2));
  const SurfaceWalk w =
      flat_planner.walkStraight({0, 0, 0}, {0, 4, 0}, flat_planner.surfaceTop(0, 0));
  EXPECT_EQ(w.cause, "collision");
  EXPECT_EQ(w.object_id, 5);
}

TEST(Planner, StairsArePlannedOnTheTreads) {
  const auto stairs = fx::staircaseScene(0.17, 0.28, 16);
  const sim::CollisionWorld world(stairs.scene);
  const Eigen::Vector3d from(0.0, -1.0, 0.0);
  const Eigen::Vector3d to(0.0, stairs.upper_floor_y_m + 1.0, stairs.upper_floor_z_m);
  const sim::BodySpec climber = body(0.1, 1.5, 0.2);
  const Planner planner(world, climber);
  const PlanResult plan = planner.plan(from, to, 3);
  expectValidPlan(planner, plan, from, to);
  EXPECT_NEAR(plan.path_W.back().z(), stairs.upper_floor_z_m, 1e-6);
  const SurfaceWalk walk = planner.walkStraight(plan.path_W.front(), plan.path_W.back(),
                                                planner.surfaceTop(from.z(), to.z()));
  // The walk climbs tread by tread.
  double max_rise = 0.0;
  for (std::size_t i = 1; i < walk.points_W.size(); ++i) {
    max_rise = std::max(max_rise, walk.points_W[i].z() - walk.points_W[i - 1].z());
  }
  EXPECT_NEAR(max_rise, 0.17, 1e-6);
  PlannerConfig cfg;
  cfg.max_iterations = 300;
  const sim::BodySpec low_step = body(0.1, 1.5, 0.05);
  const Planner cannot(world, low_step, cfg);
  EXPECT_EQ(cannot.plan(from, to, 3).status, PlanStatus::kNoPlan);
}

TEST(Planner, HeadHeightObstaclesBlockTallBodiesOnly) {
  // The hanging lamp of houseScene() spans z 1.4-1.8 over (5.8-6.2, 1.9-2.3).
  const sim::CollisionWorld world(fx::houseScene());
  const Eigen::Vector3d from(6.0, 1.6, 0.0);
  const Eigen::Vector3d to(6.0, 2.8, 0.0);
  const sim::BodySpec tall = body(0.1, 1.5, 0.2);
  const sim::BodySpec short_body = body(0.1, 0.9, 0.2);
  const Planner tall_planner(world, tall);
  const Planner short_planner(world, short_body);
  const PlanResult t = tall_planner.plan(from, to, 5);
  const PlanResult s = short_planner.plan(from, to, 5);
  EXPECT_TRUE(s.straight);
  EXPECT_FALSE(t.straight);
  EXPECT_EQ(t.blocking_object, 20);
}

TEST(Planner, StartAndGoalInCollision) {
  const sim::CollisionWorld world(fx::houseScene());
  const sim::BodySpec b = body(0.1, 1.5, 0.1);
  PlannerConfig cfg;
  cfg.goal_snap_m = 0.0;
  cfg.start_snap_m = 0.0;
  const Planner strict(world, b, cfg);
  // Overlapping the wardrobe's face at x = 7.2 (scene meshes are surfaces: a body wholly inside
  // a closed box touches no triangle, so the test overlaps the face).
  EXPECT_EQ(strict.plan({7.15, 5.0, 0.0}, {6.0, 5.0, 0.0}, 1).status,
            PlanStatus::kStartInCollision);
  EXPECT_EQ(strict.plan({6.0, 5.0, 0.0}, {7.15, 5.0, 0.0}, 1).status, PlanStatus::kGoalInCollision);
  cfg.goal_snap_m = 0.2;
  cfg.start_snap_m = 0.15;
  const Planner planner(world, b, cfg);
  EXPECT_EQ(planner.plan({6.0, 5.0, 0.0}, {7.15, 5.0, 0.0}, 1).status, PlanStatus::kPlanned);
  // A body touching the wardrobe starts from the free point next to it; the path still begins
  // where the body is.
  const PlanResult nudged = planner.plan({7.15, 5.0, 0.0}, {6.0, 5.0, 0.0}, 1);
  ASSERT_EQ(nudged.status, PlanStatus::kPlanned) << nudged.reason;
  ASSERT_GE(nudged.path_W.size(), 3u);
  EXPECT_NEAR(nudged.path_W[0].x(), 7.15, 1e-12);
  EXPECT_LT(nudged.path_W[1].x(), 7.1 + 1e-9);
  // A goal just inside the sofa's edge snaps to free floor nearby.
  const PlanResult snapped = planner.plan({6.0, 2.8, 0.0}, {5.7, 1.25, 0.0}, 1);
  EXPECT_EQ(snapped.status, PlanStatus::kPlanned) << snapped.reason;
}

TEST(PlanCache, StoresAndFinds) {
  PlanCache cache;
  EXPECT_FALSE(cache.find(1, 2).has_value());
  PlanResult p;
  p.status = PlanStatus::kPlanned;
  p.length_m = 3.5;
  cache.store(1, 2, p);
  ASSERT_TRUE(cache.find(1, 2).has_value());
  EXPECT_EQ(cache.find(1, 2)->length_m, 3.5);
  EXPECT_FALSE(cache.find(2, 1).has_value());
  EXPECT_EQ(cache.size(), 1u);
}

}  // namespace
}  // namespace navbridge::bridge
