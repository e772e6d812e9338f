// Physics mode in generated worlds (issue 4's performance figures on a bundled world).
//
// Worlds: the bundled two-storey procedural house worlds/house0002 (always), and the real AWS
// small house (../shared/data/scenes/aws_small_house/small_house.glb, y-up, 146 k triangles)
// when it is present.
//
// Workloads, all with the vlnce body (configs/robots/vlnce.yaml):
//  * BM_DrivePlan*: what physics mode does per action. A route of legs, each one planned by
//    bridge::Planner and driven by bridge::drivePath at the default time step (1/120 s), one leg
//    per iteration; at the end of the route the body is reset to its start (untimed). In
//    house0002 the route is the graph's shortest path between its two most distant nodes
//    (through the staircase) and back again, one leg per graph edge; in the small house, a
//    chain of planned legs between random free floor points 2-6 m apart (fixed seed).
//    Counters: steps_per_s, real_time_factor (= steps_per_s x dt: simulated seconds per
//    second), both per second of CPU time (one core; Google Benchmark's default, robust to other
//    work on the machine), the share of legs that ended "reached", and the mean steps per leg.
//  * BM_IsFreeHouse0002 / BM_Sweep2mHouse0002: CollisionWorld::isFree at random floor poses of
//    both storeys (supportBelow), and sweeps of 2 m horizontal motions in random directions from
//    the free ones; every call is timed, median_us and p90_us are reported.
//
//   build/bin/bench_worldgen_physics
//   build/bin/bench_worldgen_physics --benchmark_filter=BM_DrivePlan

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "bridge/motion/controller.h"
#include "bridge/motion/planner.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/physics.h"
#include "sim/pose.h"
#include "sim/scene.h"

namespace navbridge::bridge {
namespace {

using Eigen::Vector3d;

const std::filesystem::path kSourceDir =
    std::filesystem::path(__FILE__).parent_path().parent_path();

std::string smallHousePath() {
  return std::string(NAVBRIDGE_SHARED_DIR) + "/data/scenes/aws_small_house/small_house.glb";
}

sim::BodySpec vlnceBody() {
  return sim::loadBodySpec((kSourceDir / "configs/robots/vlnce.yaml").string());
}

// A scene with its collision and physics structures and a planned route for the vlnce body.
struct DriveScene {
  sim::Scene scene;
  sim::BodySpec body = vlnceBody();
  std::unique_ptr<sim::CollisionWorld> collision;
  std::unique_ptr<sim::PhysicsScene> physics;
  std::vector<std::vector<Vector3d>> legs;  // planned paths; each starts where the last ended
  double route_length_m = 0.0;
  std::string label;

  explicit DriveScene(sim::Scene s) : scene(std::move(s)) {
    collision = std::make_unique<sim::CollisionWorld>(scene);
    physics = std::make_unique<sim::PhysicsScene>(scene);
  }
  void addLeg(const PlanResult& plan) {
    legs.push_back(plan.path_W);
    route_length_m += plan.length_m;
  }
};

// house0002 with its graph.
struct House0002 {
  World world = loadWorld((kSourceDir / "worlds/house0002").string());
  DriveScene drive{*world.scene};
  std::vector<double> floor_z;
};

const House0002& house0002() {
  static const std::unique_ptr<House0002> h = [] {
    auto out = std::make_unique<House0002>();
    std::set<double> heights;
    for (const RoomInfo& room : out->world.rooms) heights.insert(room.floor_z);
    out->floor_z.assign(heights.begin(), heights.end());
    // The two most distant nodes, there and back.
    const NavGraph& g = *out->world.graph;
    int a = 0;
    int b = 0;
    for (int i = 0; i < g.size(); ++i) {
      for (int j = i + 1; j < g.size(); ++j) {
        if (g.distance(i, j) > g.distance(a, b)) {
          a = i;
          b = j;
        }
      }
    }
    std::vector<int> nodes = g.shortestPath(a, b);
    for (int k = static_cast<int>(nodes.size()) - 2; k >= 0; --k) nodes.push_back(nodes[k]);
    DriveScene& d = out->drive;
    const Planner planner(*d.collision, d.body);
    for (std::size_t k = 1; k < nodes.size(); ++k) {
      const PlanResult plan = planner.plan(g.floorPoint(nodes[k - 1]), g.floorPoint(nodes[k]), k);
      if (plan.status == PlanStatus::kPlanned) d.addLeg(plan);
    }
    d.label = std::to_string(d.legs.size()) + " graph edges, " +
              std::to_string(static_cast<int>(std::lround(d.route_length_m))) + " m, " +
              std::to_string(d.scene.triangleCount()) + " triangles";
    return out;
  }();
  return *h;
}

// The AWS small house with a chain of planned legs between random free floor points.
const DriveScene* smallHouse() {
  static const std::unique_ptr<DriveScene> house = []() -> std::unique_ptr<DriveScene> {
    if (!std::filesystem::exists(smallHousePath())) return nullptr;
    sim::SceneLoadOptions options;
    options.up_axis = sim::UpAxis::kY;
    auto d = std::make_unique<DriveScene>(sim::loadScene(smallHousePath(), options));
    const sim::CollisionWorld& c = *d->collision;
    const Eigen::AlignedBox3d& b = d->scene.bounds;
    // A free floor point: supported on the lowest storey, with nothing above it below 2.5 m (a
    // point inside a closed piece of furniture would otherwise look free) and 15 cm to spare.
    const double z_from = b.min().z() + 0.3;
    auto floorPoint = [&](double x, double y, Vector3d& out) {
      const sim::SupportResult s = c.supportBelow(d->body, x, y, z_from, 1.0);
      if (!s.found || c.castRay({x, y, s.z_m + 0.3}, {x, y, s.z_m + 2.5}).hit) return false;
      if (c.clearance(d->body, sim::toIsometry({x, y, s.z_m, 0.0})).distance_m < 0.15) return false;
      out = {x, y, s.z_m};
      return true;
    };
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> x(b.min().x(), b.max().x());
    std::uniform_real_distribution<double> y(b.min().y(), b.max().y());
    Vector3d from;
    bool have_start = false;
    for (int tries = 0; tries < 10000 && !have_start; ++tries) {
      have_start = floorPoint(x(rng), y(rng), from);
    }
    if (!have_start) return d;
    PlannerConfig config;
    config.max_iterations = 500;
    const Planner planner(c, d->body, config);
    for (int tries = 0; tries < 400 && d->legs.size() < 16; ++tries) {
      Vector3d to;
      if (!floorPoint(x(rng), y(rng), to)) continue;
      const double dist = (to - from).head<2>().norm();
      if (dist < 2.0 || dist > 6.0) continue;
      const PlanResult plan = planner.plan(from, to, static_cast<std::uint64_t>(tries));
      if (plan.status != PlanStatus::kPlanned) continue;
      d->addLeg(plan);
      from = plan.path_W.back();
    }
    d->label = std::to_string(d->legs.size()) + " planned legs, " +
               std::to_string(static_cast<int>(std::lround(d->route_length_m))) + " m, " +
               std::to_string(d->scene.triangleCount()) + " triangles";
    return d;
  }();
  return house.get();
}

void drivePlanBench(benchmark::State& state, const DriveScene& d) {
  if (d.legs.empty()) {
    state.SkipWithError("no route could be planned");
    return;
  }
  const ControllerConfig controller;
  sim::PhysicsWorld world(*d.physics, d.body, controller.physics);
  const Vector3d start = d.legs.front().front();
  const Vector3d toward = d.legs.front().back() - start;
  const sim::PlanarPose start_pose{start.x(), start.y(), start.z(),
                                   headingOf(toward.x(), toward.y())};
  world.reset(start_pose);
  std::size_t leg = 0;
  std::uint64_t steps = 0;
  std::uint64_t reached = 0;
  const auto count = [&](const sim::BodyState&) { ++steps; };
  for (auto _ : state) {
    if (leg == d.legs.size()) {
      state.PauseTiming();
      world.reset(start_pose);
      leg = 0;
      state.ResumeTiming();
    }
    const DriveResult r = drivePath(world, d.legs[leg++], controller, count);
    reached += r.outcome == ActionOutcome::kReached ? 1 : 0;
  }
  const double dt = world.config().dt_s;
  const auto n = static_cast<double>(steps);
  const auto legs = static_cast<double>(state.iterations());
  state.counters["steps_per_s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["real_time_factor"] = benchmark::Counter(n * dt, benchmark::Counter::kIsRate);
  state.counters["reached_share"] = static_cast<double>(reached) / legs;
  state.counters["steps_per_leg"] = n / legs;
  state.counters["bullet_allocs_in_step"] =
      static_cast<double>(world.diagnostics().bullet_allocations_in_step);
  state.SetLabel(d.label);
}

void BM_DrivePlanHouse0002(benchmark::State& state) { drivePlanBench(state, house0002().drive); }
BENCHMARK(BM_DrivePlanHouse0002)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_DrivePlanSmallHouse(benchmark::State& state) {
  const DriveScene* d = smallHouse();
  if (d == nullptr) {
    state.SkipWithError(("absent: " + smallHousePath()).c_str());
    return;
  }
  drivePlanBench(state, *d);
}
BENCHMARK(BM_DrivePlanSmallHouse)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// Random floor poses of both storeys of house0002 (fixed seed), free or not, and the free ones.
struct QueryPoses {
  std::vector<Eigen::Isometry3d> poses;
  std::vector<Eigen::Isometry3d> free_poses;
};

const QueryPoses& house0002Poses() {
  static const QueryPoses q = [] {
    const House0002& h = house0002();
    const sim::CollisionWorld& c = *h.drive.collision;
    const sim::BodySpec& body = h.drive.body;
    const Eigen::AlignedBox3d& b = h.drive.scene.bounds;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> x(b.min().x(), b.max().x());
    std::uniform_real_distribution<double> y(b.min().y(), b.max().y());
    std::uniform_int_distribution<std::size_t> storey(0, h.floor_z.size() - 1);
    QueryPoses out;
    for (int tries = 0; tries < 100000 && out.poses.size() < 4096; ++tries) {
      const double px = x(rng);
      const double py = y(rng);
      const sim::SupportResult s = c.supportBelow(body, px, py, h.floor_z[storey(rng)] + 0.5, 1.0);
      if (!s.found) continue;
      const Eigen::Isometry3d X_WB = sim::toIsometry({px, py, s.z_m, 0.0});
      out.poses.push_back(X_WB);
      if (c.isFree(body, X_WB)) out.free_poses.push_back(X_WB);
    }
    return out;
  }();
  return q;
}

// Times each call of `query(i)` and reports the median and 90th percentile in microseconds.
template <class Query>
void timedLoop(benchmark::State& state, std::size_t n, Query&& query) {
  std::vector<double> us;
  us.reserve(1 << 20);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    query(i % n);
    const auto t1 = std::chrono::steady_clock::now();
    if (us.size() < us.capacity()) {
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    ++i;
  }
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p90_us"] = us[us.size() * 9 / 10];
}

void BM_IsFreeHouse0002(benchmark::State& state) {
  const House0002& h = house0002();
  const QueryPoses& q = house0002Poses();
  std::size_t collisions = 0;
  timedLoop(state, q.poses.size(), [&](std::size_t i) {
    const bool free = h.drive.collision->isFree(h.drive.body, q.poses[i]);
    collisions += free ? 0 : 1;
    benchmark::DoNotOptimize(free);
  });
  state.counters["colliding_fraction"] =
      static_cast<double>(collisions) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_IsFreeHouse0002)->Unit(benchmark::kMicrosecond);

void BM_Sweep2mHouse0002(benchmark::State& state) {
  const House0002& h = house0002();
  const QueryPoses& q = house0002Poses();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> heading(0.0, kTwoPi);
  std::vector<Eigen::Isometry3d> ends;
  for (const Eigen::Isometry3d& X0 : q.free_poses) {
    Eigen::Isometry3d X1 = X0;
    X1.translation() += 2.0 * sim::headingDirection(heading(rng));
    ends.push_back(X1);
  }
  std::size_t hits = 0;
  timedLoop(state, ends.size(), [&](std::size_t i) {
    const sim::SweepResult r = h.drive.collision->sweep(h.drive.body, q.free_poses[i], ends[i]);
    hits += r.hit ? 1 : 0;
    benchmark::DoNotOptimize(r.time_of_contact);
  });
  state.counters["hit_fraction"] =
      static_cast<double>(hits) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Sweep2mHouse0002)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace navbridge::bridge

BENCHMARK_MAIN();
