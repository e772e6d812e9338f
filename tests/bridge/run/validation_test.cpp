#include "bridge/run/validation.h"

#include "bridge/run/nav_graph_view.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include <array>
#include <filesystem>

#include <cmath>
#include <cstdio>
#include <set>

#include "agent/oracle_agent.h"
#include "bridge/episode/runner.h"
#include "bridge/motion/controller.h"
#include "bridge/world/world.h"
#include "sim/collision.h"
#include "sim/core/json_input.h"
#include "sim/physics.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fx = navbridge::testing;

constexpr int kInteriorWallId = 2;

// Four 4 x 4 m rooms in a row along x (floor only inside), joined by 0.9 m doorways at
// y in [1.55, 2.45] in the walls at x = 4, 8, 12. Room i holds nodes 2i at (4i + 1, 2) and
// 2i + 1 at (4i + 3, 2); edges join them (in-room edges) and node 2i + 1 to 2i + 2 (through a
// doorway).
struct RoomsWorld {
  static void rooms(fx::SceneBuilder& b) {
    const double h = 2.5;
    b.floorRect(0, 0, 16, 4, 0.0);
    b.wallAlongX(0, 16, 0, 0.15, 0, h, 1);
    b.wallAlongX(0, 16, 4, 0.15, 0, h, 1);
    b.wallAlongY(0, 4, 0, 0.15, 0, h, 1);
    b.wallAlongY(0, 4, 16, 0.15, 0, h, 1);
    for (double x : {4.0, 8.0, 12.0}) {
      b.wallAlongY(0, 1.55, x, 0.1, 0, h, kInteriorWallId);
      b.wallAlongY(2.45, 4, x, 0.1, 0, h, kInteriorWallId);
    }
  }
  static std::unique_ptr<NavGraph> graph() {
    std::vector<Eigen::Vector3d> p;
    std::vector<std::pair<int, int>> e;
    for (int i = 0; i < 4; ++i) {
      p.emplace_back(4 * i + 1, 2, 1.5);
      p.emplace_back(4 * i + 3, 2, 1.5);
      e.emplace_back(2 * i, 2 * i + 1);
      if (i < 3) e.emplace_back(2 * i + 1, 2 * i + 2);
    }
    return fx::makeGraph("rooms", p, e);
  }
};

sim::BodySpec body(double radius, double height = 1.5) {
  sim::BodySpec b;
  b.name = "test";
  b.radius_m = radius;
  b.height_m = height;
  b.camera_height_m = std::min(1.25, height);
  return b;
}

std::set<std::pair<int, int>> edgesWith(const GraphValidation& g, EdgeVerdict v) {
  std::set<std::pair<int, int>> out;
  for (const auto& e : g.edges) {
    if (e.verdict == v) out.insert({e.from, e.to});
  }
  return out;
}

TEST(Validation, ObstaclesOnKnownEdgesBlockExactlyThoseEdges) {
  fx::SceneBuilder b;
  RoomsWorld::rooms(b);
  b.box({3.8, 1.5, 0}, {4.2, 2.5, 1.0}, 30);    // in doorway 1-2
  b.box({11.8, 1.5, 0}, {12.2, 2.5, 1.0}, 31);  // in doorway 5-6
  b.box({9.8, 0.0, 0}, {10.2, 4.0, 1.0}, 32);   // a counter across room 2: edge 4-5
  const sim::Scene scene = b.build("rooms");
  const sim::CollisionWorld world(scene);
  const auto graph = RoomsWorld::graph();
  std::vector<SceneObjectInfo> objects(3);
  for (int i = 0; i < 3; ++i) {
    objects[static_cast<std::size_t>(i)].id = 30 + i;
    objects[static_cast<std::size_t>(i)].label = i < 2 ? "crate" : "counter";
  }
  const GraphValidation g = validateGraph(world, *graph, body(0.2), {}, objects);
  ASSERT_EQ(g.edges.size(), 7u);
  const std::set<std::pair<int, int>> expected = {{1, 2}, {4, 5}, {5, 6}};
  EXPECT_EQ(edgesWith(g, EdgeVerdict::kBlocked), expected);
  EXPECT_EQ(edgesWith(g, EdgeVerdict::kFree).size(), 4u);
  EXPECT_EQ(g.find(2, 1)->blocking_object, 30);
  EXPECT_EQ(g.find(1, 2)->blocking_label, "crate");
  EXPECT_EQ(g.find(4, 5)->blocking_object, 32);
  EXPECT_EQ(g.find(4, 5)->blocking_label, "counter");
  EXPECT_EQ(g.find(5, 6)->blocking_object, 31);
  EXPECT_FALSE(g.find(1, 2)->straight_free);
  EXPECT_FALSE(g.find(1, 2)->planned);
  for (const auto& e : g.edges) {
    if (e.verdict != EdgeVerdict::kFree) continue;
    EXPECT_TRUE(e.straight_free);
    EXPECT_DOUBLE_EQ(e.plan_ratio, 1.0);
  }
  // Lateral clearance: node 1 stands 0.8 m from the crate in the doorway (body radius 0.2 m);
  // the free doorway between nodes 3 and 4 is 0.9 m wide.
  EXPECT_NEAR(g.find(0, 1)->min_clearance_m, 0.6, 0.02);
  EXPECT_NEAR(g.find(3, 4)->min_clearance_m, 0.25, 0.02);
  EXPECT_EQ(g.find(1, 2)->min_clearance_m, 0.0);
  // Paths: the first failing edge and its verdict.
  const PathValidation ok = validatePath(g, *graph, {fx::vpId(2), fx::vpId(3), fx::vpId(3)});
  EXPECT_TRUE(ok.executable);
  const PathValidation bad =
      validatePath(g, *graph, {fx::vpId(2), fx::vpId(3), fx::vpId(4), fx::vpId(5), fx::vpId(6)});
  EXPECT_FALSE(bad.executable);
  EXPECT_EQ(bad.reason, "blocked");
  EXPECT_EQ(bad.first_failing_edge, fx::vpId(4) + "->" + fx::vpId(5));
  const PathValidation jump = validatePath(g, *graph, {fx::vpId(0), fx::vpId(2)});
  EXPECT_EQ(jump.reason, "not-adjacent");
  const PathValidation unknown = validatePath(g, *graph, {fx::vpId(0), "nowhere"});
  EXPECT_EQ(unknown.reason, "unknown-viewpoint");
}

// Reads a PNG written by writeGraphPng (OpenCV): width, height, RGB pixels.
struct Image {
  int width = 0;
  int height = 0;
  cv::Mat bgr;
  std::array<std::uint8_t, 3> at(int x, int y) const {
    const cv::Vec3b v = bgr.at<cv::Vec3b>(y, x);
    return {v[2], v[1], v[0]};
  }
};

Image readPng(const std::string& file) {
  Image img;
  EXPECT_EQ(readFileText(file).substr(0, 8), std::string("\x89PNG\r\n\x1a\n"));
  img.bgr = cv::imread(file, cv::IMREAD_COLOR);
  img.width = img.bgr.cols;
  img.height = img.bgr.rows;
  return img;
}

TEST(Validation, GraphPngColoursEdgesByVerdict) {
  fx::SceneBuilder b;
  RoomsWorld::rooms(b);
  b.box({3.8, 1.5, 0}, {4.2, 2.5, 1.0}, 30);  // blocks edge 1-2
  const sim::Scene scene = b.build("rooms");
  const auto graph = RoomsWorld::graph();
  const GraphValidation g = validateGraph(sim::CollisionWorld(scene), *graph, body(0.2), {});
  const std::string file =
      (std::filesystem::temp_directory_path() / "navbridge_validation_rooms.png").string();
  writeGraphPng(g, *graph, file);
  const Image img = readPng(file);
  std::filesystem::remove(file);
  // Nodes span x 1..15, y = 2; with the 1 m margin at 50 px/m: 800 x 100 pixels, y = 2 at
  // row 50, x at column (x - 0) * 50.
  ASSERT_EQ(img.width, 800);
  ASSERT_EQ(img.height, 100);
  EXPECT_EQ(img.at(200, 50), verdictColour(EdgeVerdict::kBlocked));   // x = 4: edge 1-2
  EXPECT_EQ(img.at(100, 50), verdictColour(EdgeVerdict::kFree));      // x = 2: edge 0-1
  EXPECT_EQ(img.at(50, 50), (std::array<std::uint8_t, 3>{0, 0, 0}));  // node 0
  EXPECT_EQ(img.at(100, 10), (std::array<std::uint8_t, 3>{255, 255, 255}));
}

TEST(Validation, BodyWiderThanTheDoorwaysIsBlockedExactlyThroughThem) {
  fx::SceneBuilder b;
  RoomsWorld::rooms(b);
  const sim::Scene scene = b.build("rooms");
  const sim::CollisionWorld world(scene);
  const auto graph = RoomsWorld::graph();
  const GraphValidation narrow = validateGraph(world, *graph, body(0.4), {});  // 0.8 m < 0.9 m
  EXPECT_EQ(edgesWith(narrow, EdgeVerdict::kFree).size(), 7u);
  const GraphValidation wide = validateGraph(world, *graph, body(0.5), {});  // 1.0 m > 0.9 m
  const std::set<std::pair<int, int>> doorways = {{1, 2}, {3, 4}, {5, 6}};
  EXPECT_EQ(edgesWith(wide, EdgeVerdict::kBlocked), doorways);
  EXPECT_EQ(edgesWith(wide, EdgeVerdict::kFree).size(), 4u);
  for (const auto& [from, to] : doorways)
    EXPECT_EQ(wide.find(from, to)->blocking_object, kInteriorWallId);
}

// Structure (no object id) in the way is named by kind: a door frame when the line passes an
// opening narrower than the body, a wall when the line itself runs into it.
TEST(Validation, StructureInTheWayIsAWallOrADoorFrame) {
  fx::SceneBuilder b;
  b.floorRect(0, 0, 8, 4, 0.0);
  b.wallAlongY(0, 1.55, 4, 0.1, 0, 2.5);  // a 0.9 m doorway at y in [1.55, 2.45]
  b.wallAlongY(2.45, 4, 4, 0.1, 0, 2.5);
  const sim::Scene scene = b.build("doorway");
  const sim::CollisionWorld world(scene);
  const auto graph = fx::makeGraph(
      "doorway", {{3, 2, 1.5}, {5, 2, 1.5}, {3, 0.8, 1.5}, {5, 0.8, 1.5}}, {{0, 1}, {2, 3}});
  const GraphValidation wide = validateGraph(world, *graph, body(0.5), {});  // 1.0 m > 0.9 m
  ASSERT_EQ(wide.find(0, 1)->verdict, EdgeVerdict::kBlocked);
  EXPECT_EQ(wide.find(0, 1)->blocking_object, -1);
  EXPECT_EQ(wide.find(0, 1)->blocking_label, "door frame");
  ASSERT_EQ(wide.find(2, 3)->verdict, EdgeVerdict::kBlocked);
  EXPECT_EQ(wide.find(2, 3)->blocking_label, "wall");
  const GraphValidation narrow = validateGraph(world, *graph, body(0.3), {});
  EXPECT_EQ(narrow.find(0, 1)->verdict, EdgeVerdict::kFree);
  EXPECT_EQ(narrow.find(0, 1)->blocking_label, "");
  EXPECT_EQ(narrow.find(2, 3)->blocking_label, "wall");
}

TEST(Validation, DetourAroundAnObstacleGivesThePlanRatio) {
  fx::SceneBuilder b;
  RoomsWorld::rooms(b);
  b.box({1.7, 1.5, 0}, {2.3, 2.5, 0.8}, 40);  // a table between nodes 0 and 1
  const sim::Scene scene = b.build("rooms");
  const sim::CollisionWorld world(scene);
  const auto graph = RoomsWorld::graph();
  const EdgeValidation e = validateEdge(world, *graph, body(0.2), 0, 1, {});
  EXPECT_EQ(e.verdict, EdgeVerdict::kDetour);
  EXPECT_TRUE(e.planned);
  EXPECT_GT(e.plan_ratio, 1.0);
  EXPECT_LT(e.plan_ratio, 2.0);
  EXPECT_EQ(e.blocking_object, 40);
  // Plans are seeded by the edge: validating again gives the same plan.
  EXPECT_EQ(validateEdge(world, *graph, body(0.2), 0, 1, {}).plan_ratio, e.plan_ratio);
}

TEST(Validation, HangingObstacleAtHeadHeightIsHeadroom) {
  fx::SceneBuilder b;
  RoomsWorld::rooms(b);
  b.box({1.8, 0.0, 1.2}, {2.2, 4.0, 1.6}, 41);  // a beam across room 0 at 1.2-1.6 m
  const sim::Scene scene = b.build("rooms");
  const sim::CollisionWorld world(scene);
  const auto graph = RoomsWorld::graph();
  const EdgeValidation tall = validateEdge(world, *graph, body(0.2, 1.5), 0, 1, {});
  EXPECT_EQ(tall.verdict, EdgeVerdict::kHeadroom);
  EXPECT_EQ(tall.blocking_object, 41);
  EXPECT_EQ(validateEdge(world, *graph, body(0.2, 1.1), 0, 1, {}).verdict, EdgeVerdict::kFree);
}

TEST(Validation, RampSteeperThanTheBodyClimbsIsSlope) {
  const double angle = 40.0 * M_PI / 180.0;
  const sim::Scene scene = fx::rampScene(angle, 0.6);
  const sim::CollisionWorld world(scene);
  const double y_top = 1.0 + 0.6 / std::tan(angle);
  const auto graph = fx::makeGraph("ramp", {{0, -1, 1.5}, {0, y_top + 1.5, 2.1}}, {{0, 1}});
  sim::BodySpec steep = body(0.2);
  steep.max_slope_rad = 30.0 * M_PI / 180.0;
  EXPECT_EQ(validateEdge(world, *graph, steep, 0, 1, {}).verdict, EdgeVerdict::kSlope);
  EXPECT_EQ(validateEdge(world, *graph, body(0.2), 0, 1, {}).verdict, EdgeVerdict::kFree);
}

TEST(Validation, LowStepBodyGetsStepOnEveryStairsEdgeOfATwoFloorWorld) {
  const World w = loadWorld(fx::sourceDir() + "/worlds/house0002");
  const sim::CollisionWorld world(*w.scene);
  const NavGraph& graph = *w.graph;
  sim::BodySpec low = body(0.1);
  low.max_step_height_m = 0.05;
  int stairs = 0;
  for (int i = 0; i < graph.size(); ++i) {
    for (int j : graph.neighbours(i)) {
      if (j < i || std::abs(graph.floorPoint(i).z() - graph.floorPoint(j).z()) <= 0.5) continue;
      ++stairs;
      EXPECT_EQ(validateEdge(world, graph, low, i, j, {}).verdict, EdgeVerdict::kStep)
          << graph.viewpointId(i) << " -> " << graph.viewpointId(j);
      EXPECT_TRUE(edgeExecutable(validateEdge(world, graph, body(0.1), i, j, {}).verdict));
    }
  }
  EXPECT_GT(stairs, 0);
}

TEST(Validation, ThreadsDoNotChangeTheVerdicts) {
  const World w = loadWorld(fx::sourceDir() + "/worlds/house0001");
  const sim::CollisionWorld world(*w.scene);
  ValidationConfig one;
  one.threads = 1;
  // Only the iteration budget may end a query here: the wall-clock guard (5 s by default) is hit
  // by the hardest edges in a sanitizer build on a loaded machine, and then the verdict depends
  // on the load, not on the threads.
  one.planner.max_time_s = 600.0;
  ValidationConfig two = one;
  two.threads = 2;
  const sim::BodySpec wide = body(0.3);
  const GraphValidation a = validateGraph(world, *w.graph, wide, one, w.objects);
  const GraphValidation b = validateGraph(world, *w.graph, wide, two, w.objects);
  ASSERT_EQ(a.edges.size(), b.edges.size());
  ASSERT_GT(a.edges.size(), 0u);
  for (std::size_t k = 0; k < a.edges.size(); ++k) {
    EXPECT_EQ(a.edges[k].from, b.edges[k].from);
    EXPECT_EQ(a.edges[k].to, b.edges[k].to);
    EXPECT_EQ(a.edges[k].verdict, b.edges[k].verdict);
    EXPECT_EQ(a.edges[k].min_clearance_m, b.edges[k].min_clearance_m);
    EXPECT_EQ(a.edges[k].plan_ratio, b.edges[k].plan_ratio);
  }
  EXPECT_EQ(a.lookup, b.lookup);
}

TEST(Validation, TrajectoryThroughAWallCollidesAtTheWall) {
  const sim::Scene scene = fx::wallScene(3.0);  // wall faces at y = 2.9 and 3.1
  const sim::CollisionWorld world(scene);
  Trajectory t;
  t.instr_id = "7_0";
  t.scan = "wall";
  for (int i = 0; i <= 8; ++i) {
    t.t_s.push_back(0.5 * i);
    t.points_W.emplace_back(0.0, 0.5 * i, 0.0);  // y from 0 to 4 through the wall
  }
  std::vector<SceneObjectInfo> objects(1);
  objects[0].id = fx::kWallObjectId;
  objects[0].label = "wall";
  const TrajectoryValidation v = validateTrajectory(world, body(0.2), t, objects);
  EXPECT_FALSE(v.collision_free);
  EXPECT_EQ(v.points, 9);
  EXPECT_EQ(v.first_collision_segment, 5);  // y 2.5 -> 3.0: the body's edge reaches 2.9
  EXPECT_NEAR(v.first_collision_t_s, 2.5 + 0.5 * (0.2 / 0.5), 0.01);
  EXPECT_NEAR(v.first_contact_W.y(), 2.9, 0.01);
  EXPECT_EQ(v.blocking_object, fx::kWallObjectId);
  EXPECT_EQ(v.blocking_label, "wall");
  EXPECT_GE(v.colliding_segments, 2);
  EXPECT_GT(v.max_penetration_m, 0.05);  // the point at y = 3 is inside the wall
  // Stopping short of the wall is free.
  t.t_s.resize(5);
  t.points_W.resize(5);
  const TrajectoryValidation ok = validateTrajectory(world, body(0.2), t, objects);
  EXPECT_TRUE(ok.collision_free);
  EXPECT_EQ(ok.colliding_segments, 0);
  EXPECT_EQ(ok.max_penetration_m, 0.0);
}

// Agreement of verdicts with execution, per verdict (edges, agreeing edges).
struct Agreement {
  std::map<EdgeVerdict, std::pair<int, int>> by_verdict;
  std::vector<std::string> wrong;  // "scan from_to: verdict, what execution did"
  void add(const Agreement& o) {
    for (const auto& [v, n] : o.by_verdict) {
      by_verdict[v].first += n.first;
      by_verdict[v].second += n.second;
    }
    wrong.insert(wrong.end(), o.wrong.begin(), o.wrong.end());
  }
  // Edges and agreeing edges over the verdicts that are (or are not) executable.
  std::pair<int, int> of(bool executable) const {
    std::pair<int, int> out{0, 0};
    for (const auto& [v, n] : by_verdict) {
      if (edgeExecutable(v) != executable) continue;
      out.first += n.first;
      out.second += n.second;
    }
    return out;
  }
};

// Drives the body over every edge of `g` (from the lower node) in physics mode and counts, per
// verdict, the edges where execution agrees with it. Each edge is one single-edge episode of the
// embodied bridge (which plans, then drives the plan). A non-executable edge is also driven
// along its straight segment, without the planner, and must not reach the far node either: so
// its verdict is checked against contacts, steps and falls in Bullet, not only against the
// planner that the bridge shares with validation.
Agreement physicsAgreements(const sim::Scene& scene, const NavGraph& graph, const sim::BodySpec& b,
                            const GraphValidation& g) {
  const sim::CollisionWorld collision(scene);
  const sim::PhysicsScene physics(scene);
  EmbodiedWorld w;
  w.name = graph.scanId();
  w.graph = &graph;
  w.collision = &collision;
  w.physics = &physics;
  w.body = b;
  BridgeConfig cfg;
  cfg.mode = BridgeMode::kPhysics;
  cfg.max_actions = 1;
  EpisodeRunner runner(w, cfg);
  const Planner planner(collision, b, cfg.planner);
  sim::PhysicsWorld straight(physics, b, cfg.controller.physics);
  const NavGraphView view(graph);
  Agreement agree;
  for (const auto& e : g.edges) {
    auto& count = agree.by_verdict[e.verdict];
    ++count.first;
    Episode ep;
    ep.instr_id = fmt::format("{}_{}", e.from, e.to);
    ep.scan = graph.scanId();
    ep.path = {graph.viewpointId(e.from), graph.viewpointId(e.to)};
    ep.heading_rad = graph.headingBetween(e.from, e.to);
    agent::OracleAgent oracle(view, ep.path);
    const EpisodeRecord r = runner.run(ep, oracle, 7);
    bool reached = !r.actions.empty() && r.actions[0].outcome == ActionOutcome::kReached &&
                   r.actions[0].localised == ep.path[1];
    std::string how =
        r.actions.empty() ? "no action" : std::string(actionOutcomeName(r.actions[0].outcome));
    if (!edgeExecutable(e.verdict) && !reached) {
      const Eigen::Vector3d a = graph.floorPoint(e.from);
      const Eigen::Vector3d z = graph.floorPoint(e.to);
      const auto start = planner.surfacePoint(a.x(), a.y(), planner.surfaceTop(a.z(), z.z()));
      if (start) {
        straight.reset(sim::PlanarPose{start->x(), start->y(), start->z(), 0.0});
        const DriveResult d =
            drivePath(straight, {*start, z}, cfg.controller, [](const sim::BodyState&) {});
        reached = d.outcome == ActionOutcome::kReached;
        how = "straight drive " + std::string(actionOutcomeName(d.outcome));
      }
    }
    if (reached == edgeExecutable(e.verdict)) {
      ++count.second;
    } else {
      agree.wrong.push_back(graph.scanId() + " " + ep.instr_id + ": " + edgeVerdictName(e.verdict) +
                            ", " + how);
    }
  }
  return agree;
}

TEST(Validation, VerdictsAgreeWithDrivingTheBodyInPhysics) {
  Agreement agree;
  {  // The rooms with obstacles and a detour: free, detour and blocked edges.
    fx::SceneBuilder b;
    RoomsWorld::rooms(b);
    b.box({3.8, 1.5, 0}, {4.2, 2.5, 1.0}, 30);
    b.box({9.8, 0.0, 0}, {10.2, 4.0, 1.0}, 32);
    b.box({13.7, 1.5, 0}, {14.3, 2.5, 0.8}, 40);
    const sim::Scene scene = b.build("rooms");
    const auto graph = RoomsWorld::graph();
    const GraphValidation g = validateGraph(sim::CollisionWorld(scene), *graph, body(0.2), {});
    agree.add(physicsAgreements(scene, *graph, body(0.2), g));
  }
  // Bundled houses with the wide, low-step fetch body: free, detour, blocked and (on the stairs
  // of the two-storey house0002) step edges.
  const sim::BodySpec fetch = sim::loadBodySpec(fx::sourceDir() + "/configs/robots/fetch.yaml");
  for (const char* house : {"house0001", "house0002"}) {
    const World w = loadWorld(fx::sourceDir() + "/worlds/" + house);
    const GraphValidation g = validateGraph(sim::CollisionWorld(*w.scene), *w.graph, fetch, {});
    agree.add(physicsAgreements(*w.scene, *w.graph, fetch, g));
  }
  for (const auto& [verdict, n] : agree.by_verdict) {
    std::printf("physics agreement, %s: %d of %d edges\n", edgeVerdictName(verdict), n.second,
                n.first);
  }
  // Per class, so that the few non-executable edges cannot hide behind the many free ones: each
  // class has edges of more than one verdict, and every non-executable verdict is confirmed.
  const auto [executable, executable_agree] = agree.of(true);
  const auto [blocked, blocked_agree] = agree.of(false);
  RecordProperty("executable_agreement", fmt::format("{}/{}", executable_agree, executable));
  RecordProperty("non_executable_agreement", fmt::format("{}/{}", blocked_agree, blocked));
  EXPECT_GE(agree.by_verdict[EdgeVerdict::kFree].first, 100);
  EXPECT_GE(agree.by_verdict[EdgeVerdict::kDetour].first, 1);
  EXPECT_GE(blocked, 6);
  EXPECT_GE(agree.by_verdict.size(), 4u);  // free, detour and at least two kinds of blocked
  EXPECT_GE(executable_agree, executable * 95 / 100);
  // Every non-executable verdict is confirmed by driving, but for one known wrong verdict:
  // validate calls the doorway edge 1-19 of house0002 blocked for fetch, and Bullet's body
  // drives it straight (an open bug, listed so that any other wrong verdict, or its fix,
  // fails this test).
  std::vector<std::string> wrong_blocked;
  for (const auto& w : agree.wrong) {
    if (w.find(": free,") == std::string::npos && w.find(": detour,") == std::string::npos) {
      wrong_blocked.push_back(w);
    }
  }
  EXPECT_EQ(wrong_blocked,
            (std::vector<std::string>{"house0002 1_19: blocked, straight drive reached"}));
  EXPECT_EQ(blocked_agree, blocked - 1);
}

}  // namespace
}  // namespace navbridge::bridge
