// Issue 4's acceptance checks on generated worlds: the Bullet body (sim/physics.h) and the FCL
// queries (sim/collision.h) in the bundled two-storey procedural house worlds/house0002
// (written by `navbridge worldgen --seed 2 --floors 2`), driven by the planner and the
// path-following controller of physics mode.
//
// The fixture scenes of tests/sim/ check each mechanism in isolation; these check that they hold
// in a whole generated house: its staircase (climbed and descended by the vlnce body, refused to
// a body with a 5 cm step), FCL and Bullet agreeing at random floor poses, a wall hit at full
// speed, and bit-identical replays.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "bridge/authoring/worldgen/worldgen.h"
#include "bridge/motion/controller.h"
#include "bridge/motion/planner.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/physics.h"
#include "sim/pose.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using Eigen::Vector3d;

// A graph edge whose ends' floor points differ in height by more than this is a staircase edge.
constexpr double kStairEdgeRiseM = 0.5;

sim::BodySpec robot(const std::string& name) {
  return sim::loadBodySpec(testing::sourceDir() + "/configs/robots/" + name + ".yaml");
}

// A bundled world with its collision and physics structures, built once for all tests.
struct LoadedWorld {
  explicit LoadedWorld(const std::string& dir)
      : world(loadWorld(dir)), collision(*world.scene), physics(*world.scene) {
    std::set<double> heights;
    for (const RoomInfo& room : world.rooms) heights.insert(room.floor_z);
    floor_z.assign(heights.begin(), heights.end());
  }
  World world;
  sim::CollisionWorld collision;
  sim::PhysicsScene physics;
  std::vector<double> floor_z;  // distinct storey floor heights, ascending
};

const LoadedWorld& bundled(const std::string& name) {
  static std::map<std::string, std::unique_ptr<LoadedWorld>> worlds;
  std::unique_ptr<LoadedWorld>& w = worlds[name];
  if (!w) w = std::make_unique<LoadedWorld>(testing::sourceDir() + "/worlds/" + name);
  return *w;
}

const LoadedWorld& house0002() { return bundled("house0002"); }

// A two-storey house generated here (not one of the bundled ones), written to a temporary folder
// and loaded back as any world is, with the generator's own description of its staircase.
struct FreshWorld {
  worldgen::GeneratedWorld generated;
  std::unique_ptr<LoadedWorld> loaded;
};

const FreshWorld& freshTwoStorey() {
  static const FreshWorld w = [] {
    worldgen::WorldgenOptions o;
    o.seed = 4711;
    o.floors = 2;
    o.min_rooms = 8;
    o.max_rooms = 10;
    o.r2r_paths = 0;
    o.rxr_paths = 0;
    FreshWorld f;
    f.generated = worldgen::generateWorld(o);
    // Per process: gtest_discover_tests runs the tests of this program in parallel processes.
    const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                      ("navbridge_worldgen_physics_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    worldgen::writeWorld(f.generated, dir.string());
    f.loaded = std::make_unique<LoadedWorld>(dir.string());
    std::filesystem::remove_all(dir);
    return f;
  }();
  return w;
}

// The staircase of a graph: the nodes from the lowest to the highest end of its staircase edges,
// along the graph's shortest path.
struct StairChain {
  std::vector<int> nodes;  // foot first
  int stair_edges = 0;     // edges of the graph (each counted once) rising > kStairEdgeRiseM
};

StairChain findStairs(const NavGraph& g) {
  StairChain out;
  int foot = -1;
  int head = -1;
  for (int i = 0; i < g.size(); ++i) {
    for (const int j : g.neighbours(i)) {
      const double rise = g.floorPoint(j).z() - g.floorPoint(i).z();
      if (rise <= kStairEdgeRiseM) continue;
      ++out.stair_edges;
      if (foot < 0 || g.floorPoint(i).z() < g.floorPoint(foot).z()) foot = i;
      if (head < 0 || g.floorPoint(j).z() > g.floorPoint(head).z()) head = j;
    }
  }
  if (foot >= 0) out.nodes = g.shortestPath(foot, head);
  return out;
}

// Where a body standing at floor point p_W (a node's floor point) is supported.
sim::PlanarPose standAt(const sim::CollisionWorld& collision, const sim::BodySpec& body,
                        const Vector3d& p_W, double heading_rad) {
  const sim::SupportResult s = collision.supportBelow(body, p_W.x(), p_W.y(), p_W.z() + 0.3, 1.0);
  EXPECT_TRUE(s.found) << "no floor under " << p_W.transpose();
  return {p_W.x(), p_W.y(), s.found ? s.z_m : p_W.z(), heading_rad};
}

double headingTowards(const Vector3d& from, const Vector3d& to) {
  const Vector3d d = to - from;
  return headingOf(d.x(), d.y());
}

// One drive along a chain of graph nodes, edge by edge, as physics mode does it: plan from the
// body's position to the next node's floor point, then drivePath along the plan.
struct ChainDrive {
  std::vector<PlanStatus> plans;    // one per edge attempted
  std::vector<std::string> drives;  // outcome of each drive
  std::vector<double> trajectory;   // x, y, z, heading of every step
  double min_z = 0.0;
  double max_z = 0.0;
  sim::BodyState final_state;
  std::size_t contact_events = 0;
  bool completed = false;  // every edge planned and reached
};

ChainDrive driveChain(const LoadedWorld& w, const sim::BodySpec& body,
                      const std::vector<int>& nodes) {
  const NavGraph& g = *w.world.graph;
  PlannerConfig planner_config;
  planner_config.max_iterations = 300;
  const Planner planner(w.collision, body, planner_config);
  const ControllerConfig controller;
  sim::PhysicsWorld physics(w.physics, body, controller.physics);
  physics.reset(standAt(w.collision, body, g.floorPoint(nodes[0]),
                        headingTowards(g.floorPoint(nodes[0]), g.floorPoint(nodes[1]))));
  ChainDrive out;
  out.min_z = out.max_z = physics.state().pose.z_m;
  const auto on_step = [&](const sim::BodyState& s) {
    out.trajectory.insert(out.trajectory.end(),
                          {s.pose.x_m, s.pose.y_m, s.pose.z_m, s.pose.heading_rad});
    out.min_z = std::min(out.min_z, s.pose.z_m);
    out.max_z = std::max(out.max_z, s.pose.z_m);
  };
  out.completed = true;
  for (std::size_t k = 1; k < nodes.size() && out.completed; ++k) {
    const PlanResult plan =
        planner.plan(physics.state().pose.p_WB(), g.floorPoint(nodes[k]), 1000 + k);
    out.plans.push_back(plan.status);
    if (plan.status != PlanStatus::kPlanned) {
      out.completed = false;
      break;
    }
    const DriveResult drive = drivePath(physics, plan.path_W, controller, on_step);
    out.drives.emplace_back(actionOutcomeName(drive.outcome));
    out.completed = drive.outcome == ActionOutcome::kReached;
  }
  // Come to rest where the drive ended.
  for (int i = 0; i < 60; ++i) {
    (void)physics.step({});
    on_step(physics.state());
  }
  out.final_state = physics.state();
  out.contact_events = physics.contactEvents().size();
  return out;
}

// The two-storey worlds the staircase tests run in: the bundled ones and a fresh one.
const LoadedWorld& twoStorey(const std::string& which) {
  return which == "generated" ? *freshTwoStorey().loaded : bundled(which);
}

class Staircase : public ::testing::TestWithParam<std::string> {
 protected:
  const LoadedWorld& world() const { return twoStorey(GetParam()); }
};

TEST_P(Staircase, TheGraphHasOneStaircaseBetweenTheStoreys) {
  const LoadedWorld& w = world();
  ASSERT_EQ(w.floor_z.size(), 2u);
  EXPECT_EQ(w.floor_z[0], 0.0);
  EXPECT_GT(w.floor_z[1], 2.5);
  const StairChain stairs = findStairs(*w.world.graph);
  // Foot, two nodes on the flight, head: three edges, every one of them a stair edge.
  ASSERT_EQ(stairs.nodes.size(), 4u);
  EXPECT_EQ(stairs.stair_edges, 3);
  const NavGraph& g = *w.world.graph;
  EXPECT_NEAR(g.floorPoint(stairs.nodes.front()).z(), w.floor_z[0], 1e-9);
  EXPECT_NEAR(g.floorPoint(stairs.nodes.back()).z(), w.floor_z[1], 1e-9);
  for (std::size_t k = 1; k < stairs.nodes.size(); ++k) {
    EXPECT_GT(g.floorPoint(stairs.nodes[k]).z() - g.floorPoint(stairs.nodes[k - 1]).z(),
              kStairEdgeRiseM);
  }
}

TEST_P(Staircase, VlnceBodyClimbsAndDescendsIt) {
  const LoadedWorld& w = world();
  const StairChain stairs = findStairs(*w.world.graph);
  ASSERT_EQ(stairs.nodes.size(), 4u);
  const double lower_z = w.floor_z.front();
  const double upper_z = w.floor_z.back();
  const sim::BodySpec vlnce = robot("vlnce");

  const ChainDrive up = driveChain(w, vlnce, stairs.nodes);
  ASSERT_EQ(up.plans.size(), stairs.nodes.size() - 1);
  EXPECT_TRUE(up.completed);
  for (const std::string& outcome : up.drives) EXPECT_EQ(outcome, "reached");
  EXPECT_TRUE(up.final_state.grounded);
  EXPECT_NEAR(up.final_state.support_z_m, upper_z, 0.02);
  EXPECT_NEAR(up.final_state.pose.z_m, upper_z, 0.02);
  EXPECT_GE(up.min_z, lower_z - 0.01);
  const Vector3d head = w.world.graph->floorPoint(stairs.nodes.back());
  EXPECT_LT((up.final_state.pose.p_WB() - head).head<2>().norm(), 0.25);
  std::cout << "[ climb ] " << GetParam() << ": vlnce from z " << lower_z << " to support z "
            << up.final_state.support_z_m << " (climbed " << up.final_state.support_z_m - lower_z
            << " m of " << upper_z - lower_z << "), " << up.trajectory.size() / 4 << " steps, "
            << up.contact_events << " contact events\n";

  const std::vector<int> down_nodes(stairs.nodes.rbegin(), stairs.nodes.rend());
  const ChainDrive down = driveChain(w, vlnce, down_nodes);
  EXPECT_TRUE(down.completed);
  for (const std::string& outcome : down.drives) EXPECT_EQ(outcome, "reached");
  EXPECT_TRUE(down.final_state.grounded);
  EXPECT_NEAR(down.final_state.support_z_m, lower_z, 0.02);
  EXPECT_NEAR(down.final_state.pose.z_m, lower_z, 0.02);
  EXPECT_LE(down.max_z, upper_z + 0.01);
  const Vector3d foot = w.world.graph->floorPoint(stairs.nodes.front());
  EXPECT_LT((down.final_state.pose.p_WB() - foot).head<2>().norm(), 0.25);
  std::cout << "[ descend ] " << GetParam() << ": vlnce to support z "
            << down.final_state.support_z_m << ", " << down.trajectory.size() / 4 << " steps\n";
}

TEST_P(Staircase, BodyWithA5cmStepCannotClimbIt) {
  const LoadedWorld& w = world();
  const StairChain stairs = findStairs(*w.world.graph);
  ASSERT_EQ(stairs.nodes.size(), 4u);
  const double lower_z = w.floor_z.front();
  sim::BodySpec low = robot("vlnce");
  low.name = "vlnce_step_5cm";
  low.max_step_height_m = 0.05;

  // The planner finds no way up the first flight edge.
  const ChainDrive planned = driveChain(w, low, stairs.nodes);
  EXPECT_FALSE(planned.completed);
  ASSERT_EQ(planned.plans.size(), 1u);
  EXPECT_EQ(planned.plans[0], PlanStatus::kNoPlan);
  EXPECT_NEAR(planned.final_state.pose.z_m, lower_z, 0.01);

  // Driven anyway along the staircase's floor points, it stops at the first riser.
  const NavGraph& g = *w.world.graph;
  std::vector<Vector3d> path_W;
  for (const int n : stairs.nodes) path_W.push_back(g.floorPoint(n));
  const ControllerConfig controller;
  sim::PhysicsWorld physics(w.physics, low, controller.physics);
  physics.reset(standAt(w.collision, low, path_W[0], headingTowards(path_W[0], path_W[1])));
  double max_z = physics.state().pose.z_m;
  const DriveResult drive = drivePath(physics, path_W, controller, [&](const sim::BodyState& s) {
    max_z = std::max(max_z, s.pose.z_m);
  });
  EXPECT_TRUE(drive.outcome == ActionOutcome::kBlocked || drive.outcome == ActionOutcome::kStuck)
      << drive.outcome << ": " << drive.reason;
  EXPECT_LT(max_z, lower_z + low.max_step_height_m);
  EXPECT_NEAR(physics.state().pose.z_m, lower_z, 0.01);
  ASSERT_FALSE(physics.contactEvents().empty());
  // It got no further than the foot of the flight: under a third of the way to the first flight
  // node.
  const double progress = (physics.state().pose.p_WB() - path_W[0]).head<2>().norm();
  EXPECT_LT(progress, (path_W[1] - path_W[0]).head<2>().norm() / 3.0);
  std::cout << "[ 5 cm step ] " << GetParam() << ": plan " << planStatusName(planned.plans[0])
            << "; drive " << drive.outcome << " after " << progress << " m at z "
            << physics.state().pose.z_m << " (max " << max_z << "), first contact object "
            << physics.contactEvents().front().object_id << "\n";
}

INSTANTIATE_TEST_SUITE_P(TwoStoreyWorlds, Staircase,
                         ::testing::Values("house0002", "house0005", "generated"));

// The chain found in the graph is the generator's staircase: the flight nodes stand over its
// footprint, the foot and head on the storeys it joins, and it ends stopped at its first riser.
TEST(WorldgenPhysics, TheGraphStaircaseIsTheGeneratorsStaircase) {
  const FreshWorld& f = freshTwoStorey();
  ASSERT_TRUE(f.generated.house.stairs.has_value());
  const worldgen::Staircase& stairs = *f.generated.house.stairs;
  const NavGraph& g = *f.loaded->world.graph;
  const StairChain chain = findStairs(g);
  ASSERT_EQ(chain.nodes.size(), 4u);
  EXPECT_EQ(f.loaded->floor_z.back(), f.generated.house.levels[1].floor_z);
  EXPECT_NEAR(stairs.risers * stairs.rise_m, f.generated.house.levels[1].floor_z, 1e-9);
  for (std::size_t k = 1; k + 1 < chain.nodes.size(); ++k) {
    const Vector3d p = g.floorPoint(chain.nodes[k]);
    EXPECT_TRUE(stairs.footprint.contains(p.head<2>())) << p.transpose();
    // On the flight: its floor point is the tread under it.
    const double s = (p.head<2>() - stairs.axis_start).dot(stairs.direction);
    EXPECT_NEAR(p.z(), stairs.treadHeight(s), 0.02) << "s " << s;
  }
  EXPECT_FALSE(stairs.footprint.contains(g.floorPoint(chain.nodes.front()).head<2>()));
  EXPECT_FALSE(stairs.footprint.contains(g.floorPoint(chain.nodes.back()).head<2>()));
  // The 5 cm body driven at the flight stops in front of the first riser.
  sim::BodySpec low = robot("vlnce");
  low.max_step_height_m = 0.05;
  const Vector3d foot = g.floorPoint(chain.nodes.front());
  const Vector3d ahead = g.floorPoint(chain.nodes[1]);
  sim::PhysicsWorld physics(f.loaded->physics, low);
  physics.reset(standAt(f.loaded->collision, low, foot, headingTowards(foot, ahead)));
  for (int i = 0; i < 6 * 120; ++i) (void)physics.step({0.5, 0.0, 0.0});
  const Vector3d p = physics.state().pose.p_WB();
  const double to_riser = (stairs.axis_start - p.head<2>()).dot(stairs.direction);
  EXPECT_NEAR(to_riser, low.radius_m, 0.02) << p.transpose();
}

TEST(WorldgenPhysics, FclAndBulletAgreeAtRandomFloorPoses) {
  const LoadedWorld& w = house0002();
  const Eigen::AlignedBox3d& bounds = w.world.scene->bounds;
  for (const char* name : {"vlnce", "fetch"}) {
    const sim::BodySpec body = robot(name);
    sim::PhysicsWorld physics(w.physics, body);
    std::mt19937 rng(4242);
    std::uniform_real_distribution<double> x(bounds.min().x(), bounds.max().x());
    std::uniform_real_distribution<double> y(bounds.min().y(), bounds.max().y());
    std::uniform_int_distribution<std::size_t> storey(0, w.floor_z.size() - 1);
    std::uniform_real_distribution<double> heading(0.0, kTwoPi);
    const int n = 1000;
    int poses = 0;
    int agree = 0;
    int fcl_collides = 0;
    int upper = 0;
    for (int tries = 0; tries < 20 * n && poses < n; ++tries) {
      const std::size_t f = storey(rng);
      const double px = x(rng);
      const double py = y(rng);
      const double h = heading(rng);
      // The walking surface of that storey under (x, y): floor, stair tread or furniture top.
      const sim::SupportResult s = w.collision.supportBelow(body, px, py, w.floor_z[f] + 0.5, 1.0);
      if (!s.found) continue;
      ++poses;
      upper += f > 0 ? 1 : 0;
      const Eigen::Isometry3d X_WB = sim::toIsometry({px, py, s.z_m, h});
      const bool fcl_hit = !w.collision.isFree(body, X_WB);
      const sim::BulletContactTest bullet = physics.contactTest(X_WB);
      fcl_collides += fcl_hit ? 1 : 0;
      if (fcl_hit == bullet.colliding) {
        ++agree;
      } else {
        // Disagreement is only allowed at grazing contact.
        const sim::ClearanceResult c = w.collision.clearance(body, X_WB);
        EXPECT_LT(c.distance_m + bullet.penetration_m, 0.01)
            << name << " at " << X_WB.translation().transpose() << ": fcl " << fcl_hit
            << ", bullet " << bullet.colliding;
      }
    }
    ASSERT_EQ(poses, n) << name;
    EXPECT_GE(agree, 990) << name;
    // Both storeys and both outcomes are well represented.
    EXPECT_GT(upper, n / 4) << name;
    EXPECT_LT(upper, n - n / 4) << name;
    EXPECT_GT(fcl_collides, n / 10) << name;
    EXPECT_LT(fcl_collides, n - n / 10) << name;
    std::cout << "[ agreement ] " << name << ": " << agree << " / " << n << " poses agree, "
              << fcl_collides << " colliding (FCL), " << upper << " on the upper storey\n";
  }
}

// A node of the lower storey with a structural wall straight ahead along an axis direction, 1 to
// 3.5 m away, with level floor and nothing else in between.
struct WallApproach {
  Vector3d p_W;                  // the body's start, on the floor
  Vector3d dir_W;                // unit, horizontal, into the wall
  double wall_distance_m = 0.0;  // from p_W to the wall face
  int wall_object = -1;
};

bool findWallApproach(const LoadedWorld& w, const sim::BodySpec& body, WallApproach& out) {
  const NavGraph& g = *w.world.graph;
  const Vector3d up(0.0, 0.0, 1.0);
  for (int n = 0; n < g.size(); ++n) {
    const Vector3d node = g.floorPoint(n);
    if (std::abs(node.z() - w.floor_z.front()) > 0.01) continue;
    const sim::SupportResult s =
        w.collision.supportBelow(body, node.x(), node.y(), node.z() + 0.3, 1.0);
    if (!s.found) continue;
    const Vector3d p(node.x(), node.y(), s.z_m);
    for (const Vector3d& dir :
         {Vector3d(1, 0, 0), Vector3d(0, 1, 0), Vector3d(-1, 0, 0), Vector3d(0, -1, 0)}) {
      const sim::RayHit ray = w.collision.castRay(p + up, p + up + 4.0 * dir);
      if (!ray.hit || ray.distance_m < 1.0 || ray.distance_m > 3.5) continue;
      if (ray.n_W.dot(dir) > -0.999) continue;  // not a wall face square to the motion
      // The body's first contact on the way is that face.
      const Vector3d end = p + ray.distance_m * dir;
      const sim::SweepResult sweep =
          w.collision.sweep(body, sim::toIsometry({p.x(), p.y(), p.z(), 0.0}),
                            sim::toIsometry({end.x(), end.y(), end.z(), 0.0}));
      if (!sweep.hit || sweep.start_in_collision) continue;
      const double travel = sweep.time_of_contact * ray.distance_m;
      if (std::abs(travel - (ray.distance_m - body.radius_m)) > 1e-3) continue;
      if (sweep.object_id != ray.object_id || sweep.n_W.dot(dir) > -0.999) continue;
      // Level floor all the way.
      bool level = true;
      for (double t = 0.0; t <= ray.distance_m && level; t += 0.05) {
        const Vector3d q = p + t * dir;
        const sim::SupportResult f = w.collision.supportBelow(body, q.x(), q.y(), p.z() + 0.3, 1.0);
        level = f.found && std::abs(f.z_m - p.z()) < 1e-3;
      }
      if (!level) continue;
      out = {p, dir, ray.distance_m, ray.object_id};
      return true;
    }
  }
  return false;
}

TEST(WorldgenPhysics, StopsAtAWallAtMaxSpeed) {
  const LoadedWorld& w = house0002();
  const sim::BodySpec body = robot("vlnce");
  WallApproach a;
  ASSERT_TRUE(findWallApproach(w, body, a));
  sim::PhysicsWorld physics(w.physics, body);
  physics.reset({a.p_W.x(), a.p_W.y(), a.p_W.z(), headingOf(a.dir_W.x(), a.dir_W.y())});
  const double v = body.max_linear_velocity_mps;
  const double wall_plane = (a.p_W + a.wall_distance_m * a.dir_W).dot(a.dir_W);
  // Reach the wall, then push on long enough for the stuck detector.
  const double seconds = a.wall_distance_m / v + v / body.max_linear_acceleration_mps2 +
                         physics.config().stuck_time_s + 1.0;
  const int steps = static_cast<int>(std::lround(seconds / physics.config().dt_s));
  double max_speed = 0.0;
  double max_overlap = -1.0;  // of the body's front beyond the wall face
  double max_fcl_penetration = 0.0;
  double max_bullet_penetration = 0.0;
  bool stuck = false;
  for (int i = 0; i < steps; ++i) {
    const sim::StepStatus status = physics.step({10.0 * v, 0.0, 0.0});  // clamped to max speed
    const sim::BodyState& s = physics.state();
    stuck = stuck || status == sim::StepStatus::kStuck;
    max_speed = std::max(max_speed, s.v_W_mps.head<2>().norm());
    max_overlap = std::max(max_overlap, s.pose.p_WB().dot(a.dir_W) + body.radius_m - wall_plane);
    const sim::CollisionCheck c = w.collision.check(body, s.X_WB);
    if (c.colliding) max_fcl_penetration = std::max(max_fcl_penetration, c.penetration_m);
    const sim::BulletContactTest b = physics.contactTest(s.X_WB);
    if (b.colliding) max_bullet_penetration = std::max(max_bullet_penetration, b.penetration_m);
  }
  const sim::BodyState& s = physics.state();
  EXPECT_NEAR(max_speed, v, 1e-9);
  EXPECT_LT(max_overlap, 0.01);
  EXPECT_GT(max_overlap, -0.01) << "it did not reach the wall";
  EXPECT_LT(max_fcl_penetration, 0.01);
  EXPECT_LT(max_bullet_penetration, 0.01);
  // Stopped against the wall, still on its floor.
  EXPECT_LT(s.v_W_mps.norm(), 1e-3);
  EXPECT_TRUE(stuck);
  EXPECT_TRUE(s.stuck);
  EXPECT_TRUE(s.in_contact);
  EXPECT_NEAR(s.pose.z_m, a.p_W.z(), 1e-3);
  ASSERT_FALSE(physics.contactEvents().empty());
  const sim::ContactEvent& e = physics.contactEvents().front();
  EXPECT_EQ(e.object_id, a.wall_object);
  EXPECT_LT(e.n_W.dot(a.dir_W), -0.95) << e.n_W.transpose();
  EXPECT_NEAR(e.p_W.dot(a.dir_W), wall_plane, 0.02);
  EXPECT_GT(e.impulse_Ns, 0.1 * body.mass_kg * v);
  // Pushing on does not repeat the event.
  EXPECT_EQ(physics.contactEvents().size(), 1u);
  std::cout << "[ wall ] from " << a.p_W.transpose() << " along " << a.dir_W.transpose() << ", "
            << a.wall_distance_m << " m to the wall (object " << a.wall_object << "): max overlap "
            << max_overlap << " m, FCL penetration " << max_fcl_penetration
            << " m, Bullet penetration " << max_bullet_penetration << " m, contact at t "
            << e.time_s << " s, impulse " << e.impulse_Ns << " N s\n";
}

// A random but fixed command sequence (seeded) that wanders and bumps into things.
std::vector<sim::VelocityCommand> wanderCommands(int steps, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> v(-0.3, 1.0);
  std::uniform_real_distribution<double> rate(-1.5, 1.5);
  std::vector<sim::VelocityCommand> out;
  sim::VelocityCommand cmd;
  for (int i = 0; i < steps; ++i) {
    if (i % 90 == 0) cmd = {v(rng), 0.0, rate(rng)};
    out.push_back(cmd);
  }
  return out;
}

std::vector<double> replay(sim::PhysicsWorld& physics, const sim::PlanarPose& start,
                           const std::vector<sim::VelocityCommand>& commands) {
  std::vector<double> out;
  out.reserve(commands.size() * 7);
  physics.reset(start);
  for (const sim::VelocityCommand& cmd : commands) {
    (void)physics.step(cmd);
    const sim::BodyState& s = physics.state();
    out.insert(out.end(), {s.pose.x_m, s.pose.y_m, s.pose.z_m, s.pose.heading_rad, s.v_W_mps.x(),
                           s.v_W_mps.y(), s.v_W_mps.z()});
  }
  return out;
}

bool bitIdentical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(WorldgenPhysics, IdenticalCommandsGiveBitIdenticalPoses) {
  const LoadedWorld& w = house0002();
  const sim::BodySpec body = robot("vlnce");
  const NavGraph& g = *w.world.graph;
  // From the foot of the staircase, so that the wander also meets the steps.
  const StairChain stairs = findStairs(g);
  ASSERT_FALSE(stairs.nodes.empty());
  const sim::PlanarPose start = standAt(w.collision, body, g.floorPoint(stairs.nodes[0]), 0.3);
  const auto commands = wanderCommands(40 * 120, 77);
  sim::PhysicsWorld a(w.physics, body);
  sim::PhysicsWorld b(w.physics, body);
  const std::vector<double> first = replay(a, start, commands);
  const std::size_t events = a.contactEvents().size();
  EXPECT_GT(events, 2u) << "the sequence should hit things";
  const std::vector<double> second = replay(b, start, commands);
  const std::vector<double> again = replay(a, start, commands);  // the same world, reset
  EXPECT_TRUE(bitIdentical(first, second));
  EXPECT_TRUE(bitIdentical(first, again));
  EXPECT_EQ(b.contactEvents().size(), events);

  // The whole physics-mode stack (planner, controller, body) up the stairs, twice.
  const ChainDrive up1 = driveChain(w, body, stairs.nodes);
  const ChainDrive up2 = driveChain(w, body, stairs.nodes);
  EXPECT_TRUE(up1.completed);
  EXPECT_TRUE(bitIdentical(up1.trajectory, up2.trajectory));
}

}  // namespace
}  // namespace navbridge::bridge
