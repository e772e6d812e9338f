// Top-down maps (bridge/report/map.h): storeys, projection, and contacts drawn where the records
// say.

#include "bridge/report/map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "agent/oracle_agent.h"
#include "bridge/graph/episodes.h"
#include "bridge/run/nav_graph_view.h"
#include "sim/collision.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/physics.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

const std::string kHouse2 = navbridge::testing::sourceDir() + "/worlds/house0002";

Eigen::Vector2i rounded(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))};
}

// The physics episodes of house0002's path 200024 with the fetch body: the body starts
// touching the bed beside its start node, so each has a recorded contact.
struct FetchRun {
  World world = loadWorld(kHouse2);
  sim::CollisionWorld collision{*world.scene};
  sim::PhysicsScene physics{*world.scene};
  std::vector<EpisodeRecord> records;

  FetchRun() {
    EmbodiedWorld w;
    w.name = world.name();
    w.graph = world.graph.get();
    w.collision = &collision;
    w.physics = &physics;
    w.body = sim::loadBodySpec(navbridge::testing::sourceDir() + "/configs/robots/fetch.yaml");
    BridgeConfig config;
    config.mode = BridgeMode::kPhysics;
    EpisodeRunner runner(w, config);
    NavGraphView view(*world.graph);
    for (const Episode& e : loadEpisodes(world.episodesPath("val_seen_r2r"))) {
      if (e.instr_id.rfind("200024_", 0) != 0) continue;
      agent::OracleAgent oracle(view, e.path);
      records.push_back(runner.run(e, oracle, episodeSeed(1, e.instr_id)));
    }
  }
};

const FetchRun& fetchRun() {
  static const FetchRun run;
  return run;
}

TEST(WorldLevels, StoreysComeFromTheRoomsOrTheNodeHeights) {
  World w = loadWorld(kHouse2, {false});
  const auto from_rooms = worldLevels(w);
  ASSERT_EQ(from_rooms.size(), 2u);
  EXPECT_EQ(from_rooms[0].index, 0);
  EXPECT_DOUBLE_EQ(from_rooms[0].floor_z, 0.0);
  EXPECT_EQ(from_rooms[1].index, 1);
  EXPECT_NEAR(from_rooms[1].floor_z, 2.84, 1e-9);
  // Without objects.json: clusters of node heights; the stair nodes (0.89 m, 1.95 m) are too few
  // to be storeys.
  w.rooms.clear();
  const auto from_nodes = worldLevels(w);
  ASSERT_EQ(from_nodes.size(), 2u);
  EXPECT_NEAR(from_nodes[0].floor_z, 0.0, 1e-6);
  EXPECT_NEAR(from_nodes[1].floor_z, 2.84, 1e-6);
}

TEST(TopDownMap, ProjectsAtTheScaleWithYUpAndOnePanelPerStorey) {
  const World w = loadWorld(kHouse2);
  MapOptions o;
  o.px_per_m = 40.0;
  TopDownMap map(w, o);
  ASSERT_EQ(map.levels().size(), 2u);
  const auto a = map.pixel({2.0, 3.0, 0.0});
  const auto b = map.pixel({3.0, 5.0, 0.1});
  const auto up = map.pixel({2.0, 3.0, 2.84});
  ASSERT_TRUE(a && b && up);
  EXPECT_NEAR(b->x() - a->x(), 40.0, 1e-9);
  EXPECT_NEAR(b->y() - a->y(), -80.0, 1e-9);  // +y is up the picture
  EXPECT_GT(up->x(), a->x() + 8.8 * 40.0);    // the upper storey's panel is to the right
  EXPECT_NEAR(up->y(), a->y(), 1e-9);
  EXPECT_EQ(map.levelOf(0.89), 0);  // stair nodes belong to the storey below
  EXPECT_EQ(map.levelOf(2.84), 1);

  MapOptions only_top = o;
  only_top.floors = {1};
  TopDownMap top(w, only_top);
  ASSERT_EQ(top.levels().size(), 1u);
  EXPECT_FALSE(top.pixel({2.0, 3.0, 0.0}).has_value());
  EXPECT_LT(top.width(), map.width());

  only_top.floors = {3};
  EXPECT_THROW({ TopDownMap bad(w, only_top); }, InputError);
}

TEST(TopDownMap, NodesAndSlicedFurnitureAreWhereTheWorldHasThem) {
  const World w = loadWorld(kHouse2);
  TopDownMap map(w, MapOptions{});
  // Objects are drawn in the object colour at their centres (inside their footprint), unless a
  // label is written over them; the fridge of the kitchen is large enough to sample beside its
  // label.
  const SceneObjectInfo* fridge = nullptr;
  for (const auto& obj : w.objects) {
    if (obj.label == "fridge") fridge = &obj;
  }
  ASSERT_NE(fridge, nullptr);
  const Eigen::Vector3d corner =
      fridge->center + Eigen::Vector3d(fridge->size.x() * 0.3, -fridge->size.y() * 0.3, 0.0);
  const Eigen::Vector2i p = rounded(*map.pixel(corner));
  EXPECT_EQ(map.at(p.x(), p.y()), map_colours::kObject);

  map.drawGraph(*w.graph);
  for (int i = 0; i < w.graph->size(); i += 7) {
    const Eigen::Vector2i q = rounded(*map.pixel(w.graph->floorPoint(i)));
    EXPECT_EQ(map.at(q.x(), q.y()), map_colours::kGraphNode) << w.graph->viewpointId(i);
  }
}

class CellsMap : public navbridge::testing::TempDirTest {};

TEST_F(CellsMap, CellsAreShadedWhereTheyAreAndNamedInTheLegend) {
  const World w = loadWorld(kHouse2);
  TopDownMap map(w, MapOptions{});
  const int before = map.height();
  // A 0.5 x 0.3 m block of 0.1 m cells in a room of the ground floor, unlabelled.
  std::vector<Eigen::Vector3d> cells;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 3; ++j) cells.emplace_back(2.05 + 0.1 * i, 3.05 + 0.1 * j, 0.0);
  }
  map.drawCells(cells, 0.1, map_colours::kDroppedFloor, "", "dropped");
  const Eigen::Vector2i inside = rounded(*map.pixel({2.3, 3.2, 0.0}));
  const Eigen::Vector2i corner = rounded(*map.pixel({2.02, 3.02, 0.0}));
  const Eigen::Vector2i beyond = rounded(*map.pixel({2.65, 3.2, 0.0}));
  const Eigen::Vector2i top = rounded(*map.pixel({2.0, 3.4, 0.0}));
  EXPECT_EQ(map.at(inside.x(), inside.y()), map_colours::kDroppedFloor);
  EXPECT_EQ(map.at(corner.x(), corner.y()), map_colours::kDroppedFloor);
  EXPECT_NE(map.at(beyond.x(), beyond.y()), map_colours::kDroppedFloor);
  EXPECT_EQ(map.height(), before);
  // The legend shows the swatch: pixels of the colour away from the cells.
  map.writePng(path("cells.png"));
  const cv::Mat img = cv::imread(path("cells.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  const Rgb& c = map_colours::kDroppedFloor;
  int elsewhere = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b& v = img.at<cv::Vec3b>(y, x);
      if (v[2] != c[0] || v[1] != c[1] || v[0] != c[2]) continue;
      const bool on_cells =
          x >= corner.x() - 2 && x <= beyond.x() && y >= top.y() && y <= corner.y() + 2;
      if (!on_cells) ++elsewhere;
    }
  }
  EXPECT_GT(elsewhere, 20);  // the legend's swatch
}

TEST(EpisodeRecord, ContactPointsAreRecordedAndWrittenToTheJsonLine) {
  const FetchRun& run = fetchRun();
  ASSERT_FALSE(run.records.empty());
  for (const EpisodeRecord& r : run.records) {
    ASSERT_GT(r.contacts, 0) << r.instr_id;
    ASSERT_EQ(r.contact_points.size(), static_cast<std::size_t>(r.contacts));
    int per_action = 0;
    for (const auto& a : r.actions) per_action += a.contacts;
    EXPECT_EQ(per_action, r.contacts);
    for (const auto& c : r.contact_points) {
      EXPECT_GE(c.t_s, 0.0);
      EXPECT_LE(c.t_s, r.sim_time_s);
      // The contacts are with the furniture next to the start (a bed of objects.json).
      ASSERT_NE(run.world.findObject(c.object_id), nullptr);
      EXPECT_EQ(run.world.findObject(c.object_id)->label, "bed");
    }
    EXPECT_EQ(r.reference_path.front(), r.discrete_path.front());
    const MapEpisode e = parseMapEpisode(recordToJson(r), "record");
    ASSERT_EQ(e.contacts.size(), r.contact_points.size());
    for (std::size_t i = 0; i < e.contacts.size(); ++i) {
      EXPECT_EQ(e.contacts[i].p_W, r.contact_points[i].p_W);
      EXPECT_EQ(e.contacts[i].object_id, r.contact_points[i].object_id);
      EXPECT_EQ(e.contacts[i].t_s, r.contact_points[i].t_s);
    }
    EXPECT_EQ(e.reference_path, r.reference_path);
    EXPECT_EQ(e.trajectory_W.size(), r.trajectory.size());
    std::size_t plans = 0;
    for (const auto& a : r.actions) plans += a.planned_path.empty() ? 0 : 1;
    EXPECT_EQ(e.planned_paths.size(), plans);
  }
}

TEST(MapEpisode, OffGraphActionEndsAreTheSamplesAtThoseEnds) {
  // Two actions of 1.0 s and 0.5 s; the second ends off the graph, at the sample of t = 1.5 s.
  EpisodeRecord r;
  r.instr_id = "1_0";
  r.scan = "s";
  r.end = EpisodeEnd::kStop;
  r.first_failure = "off-graph";
  r.discrete_path = {"a", "b", "c"};
  r.trajectory = {
      {0, {0, 0, 0}, 0}, {1.0, {1, 0, 0}, 0}, {1.25, {1.5, 0, 0}, 0}, {1.5, {2, 0.5, 0}, 0}};
  r.actions.resize(2);
  r.actions[0].sim_time_s = 1.0;
  r.actions[0].planned_path = {{0, 0, 0}, {1, 0, 0}};
  r.actions[1].sim_time_s = 0.5;
  r.actions[1].off_graph = true;
  r.continuous.success = 1.0;
  // A record of a run from before reference_path was written.
  Json j = Json::parse(recordToJson(r));
  j.erase("reference_path");
  const std::string line = j.dump();
  const MapEpisode e = parseMapEpisode(line, "record");
  ASSERT_EQ(e.off_graph_W.size(), 1u);
  EXPECT_EQ(e.off_graph_W[0], Eigen::Vector3d(2.0, 0.5, 0.0));
  ASSERT_EQ(e.planned_paths.size(), 1u);
  EXPECT_EQ(e.planned_paths[0].back(), Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_TRUE(e.reference_path.empty());  // records before reference_path was written
  EXPECT_TRUE(e.contacts.empty());
  EXPECT_EQ(e.summary.at(1), "first failure: off-graph");
  EXPECT_THROW(parseMapEpisode(R"({"instr_id":"1_0"})", "record"), InputError);
  // A straight-line NE says so, and an errored episode says it is a failure and why.
  r.continuous.navigation_error = 1.9;
  r.continuous.navigation_error_euclidean = true;
  r.end = EpisodeEnd::kError;
  r.error = "agent died\nstack";
  const MapEpisode flagged = parseMapEpisode(recordToJson(r), "record");
  const auto has = [&](const std::string& text) {
    return std::find(flagged.summary.begin(), flagged.summary.end(), text) != flagged.summary.end();
  };
  EXPECT_TRUE(has("    continuous 1.9 m (straight"));
  EXPECT_TRUE(has("    line: no path for the body)"));
  EXPECT_TRUE(has("errored, scored as a failure:"));
  EXPECT_TRUE(has("    agent died"));
}

TEST(MapEpisode, FailedMovesAreTheActionsThatMissedTheirTargetFromWhereTheyBegan) {
  // Three actions: reached (1 s), no-plan (no time), blocked (0.5 s). A failed move starts at
  // the sample of its action's start.
  EpisodeRecord r;
  r.instr_id = "2_0";
  r.scan = "s";
  r.discrete_path = {"a", "b", "b", "b"};
  r.trajectory = {{0, {0, 0, 0}, 0}, {1.0, {1, 0, 0}, 0}, {1.5, {1.2, 0.1, 0}, 0}};
  r.actions.resize(3);
  r.actions[0].target = "b";
  r.actions[0].sim_time_s = 1.0;
  r.actions[1].target = "c";
  r.actions[1].outcome = ActionOutcome::kNoPlan;
  r.actions[1].reason = "no path within the budget";
  r.actions[2].target = "d";
  r.actions[2].outcome = ActionOutcome::kBlocked;
  r.actions[2].sim_time_s = 0.5;
  const MapEpisode e = parseMapEpisode(recordToJson(r), "record");
  ASSERT_EQ(e.failed_moves.size(), 2u);
  EXPECT_EQ(e.failed_moves[0].target, "c");
  EXPECT_EQ(e.failed_moves[0].outcome, "no-plan");
  EXPECT_EQ(e.failed_moves[0].reason, "no path within the budget");
  EXPECT_EQ(e.failed_moves[0].from_W, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(e.failed_moves[1].target, "d");
  EXPECT_EQ(e.failed_moves[1].outcome, "blocked");
  EXPECT_EQ(e.failed_moves[1].from_W, Eigen::Vector3d(1, 0, 0));
}

TEST(AutoCrop, CropsWhenTheSceneIsMoreThanTwiceTheEpisodeInADirection) {
  const Eigen::AlignedBox2d episode(Eigen::Vector2d(0, 0), Eigen::Vector2d(7, 6));
  const Eigen::AlignedBox2d house(Eigen::Vector2d(-1, -1), Eigen::Vector2d(10, 9));
  const Eigen::AlignedBox2d campus(Eigen::Vector2d(-20, -1), Eigen::Vector2d(30, 8));
  EXPECT_FALSE(autoCrop(house, episode, 0.5));  // 12 x 11 m against 8 x 7 m
  EXPECT_TRUE(autoCrop(campus, episode, 0.5));  // 51 m wide against 8 m
  EXPECT_FALSE(autoCrop(campus, Eigen::AlignedBox2d(), 0.5));
}

// A synthetic episode on house0002's ground floor: the reference path from node `a` to `b`, a
// trajectory along it, and failed moves from `a`'s floor point.
struct HouseEpisode {
  World world = loadWorld(kHouse2);
  MapEpisode episode;
  int a = -1;
  int b = -1;

  // The included ground-floor node nearest (x, y).
  int nodeNear(double x, double y) const {
    const NavGraph& g = *world.graph;
    int best = -1;
    for (int i = 0; i < g.size(); ++i) {
      const Eigen::Vector3d p = g.floorPoint(i);
      if (!g.included(i) || std::abs(p.z()) > 0.3) continue;
      if (best < 0 || (p.head<2>() - Eigen::Vector2d(x, y)).norm() <
                          (g.floorPoint(best).head<2>() - Eigen::Vector2d(x, y)).norm())
        best = i;
    }
    return best;
  }
  Eigen::Vector3d at(int i) const { return world.graph->floorPoint(i); }
  const std::string& id(int i) const { return world.graph->viewpointId(i); }

  HouseEpisode(int from, int to) : a(from), b(to) {
    episode.instr_id = "test_0";
    episode.scan = world.name();
    episode.reference_path = {id(a), id(b)};
    episode.discrete_path = {id(a), id(b)};
    episode.trajectory_W = {at(a), at(b)};
  }
};

std::vector<Eigen::Vector2d> circlePixels(const TopDownMap& map, const Eigen::Vector3d& centre,
                                          double radius_m, int n) {
  std::vector<Eigen::Vector2d> out;
  for (int k = 0; k < n; ++k) {
    const double t = 2.0 * M_PI * k / n;
    out.push_back(*map.pixel(centre + radius_m * Eigen::Vector3d(std::cos(t), std::sin(t), 0)));
  }
  return out;
}

bool inside(const MapRect& r, const Eigen::Vector2d& p) {
  return p.x() >= r.x && p.y() >= r.y && p.x() < r.x + r.width && p.y() < r.y + r.height;
}

bool overlap(const MapRect& a, const MapRect& b) {
  return a.x < b.x + b.width && b.x < a.x + a.width && a.y < b.y + b.height && b.y < a.y + a.height;
}

// A pixel of `colour` within `radius` pixels of p.
bool colourNear(const TopDownMap& map, const Eigen::Vector2d& p, const Rgb& colour, int radius) {
  const Eigen::Vector2i c = rounded(p);
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const int x = c.x() + dx;
      const int y = c.y() + dy;
      if (x < 0 || y < 0 || x >= map.width() || y >= map.height()) continue;
      if (map.at(x, y) == colour) return true;
    }
  }
  return false;
}

TEST(EpisodeMapBounds, TheSuccessCircleIsWholeWhenTheGoalIsNearTheSceneEdge) {
  // The goal is the node nearest the scene's lower-left corner: its 3 m circle reaches past the
  // scene's bounds and the 0.5 m margin.
  World probe = loadWorld(kHouse2);
  const Eigen::Vector2d corner = probe.scene->bounds.min().head<2>();
  HouseEpisode h(0, 0);
  const int goal = h.nodeNear(corner.x(), corner.y());
  h = HouseEpisode(h.nodeNear(corner.x() + 3.0, corner.y() + 3.0), goal);
  const Eigen::Vector2d g = h.at(goal).head<2>();
  ASSERT_LT((g - corner).minCoeff(), 2.5) << "the fixture's goal must be near the edge";
  MapOptions o;
  o.labels = false;
  o.crop = MapOptions::Crop::kOff;
  const auto map = episodeMap(h.world, h.episode, o);
  const int panel = map->levelOf(0.0);
  ASSERT_GE(panel, 0);
  const MapRect area = map->panelArea(panel);
  for (const Eigen::Vector2d& p : circlePixels(*map, h.at(goal), 3.0, 24)) {
    EXPECT_TRUE(inside(area, p)) << p.transpose();
    EXPECT_TRUE(colourNear(*map, p, map_colours::kGoal, 1)) << p.transpose();
  }
}

TEST(EpisodeMapBounds, CropShowsTheWholeEpisodeOnASmallerPicture) {
  const FetchRun& run = fetchRun();
  const MapEpisode e = parseMapEpisode(recordToJson(run.records.front()), "record");
  MapOptions o = MapOptions::fromBody(
      sim::loadBodySpec(navbridge::testing::sourceDir() + "/configs/robots/fetch.yaml"));
  o.crop = MapOptions::Crop::kOff;
  const auto full = episodeMap(run.world, e, o);
  o.crop = MapOptions::Crop::kOn;
  const auto cropped = episodeMap(run.world, e, o);
  ASSERT_EQ(cropped->levels().size(), full->levels().size());
  EXPECT_LT(cropped->panelArea(0).width, full->panelArea(0).width);
  EXPECT_LT(cropped->panelArea(0).height, full->panelArea(0).height);

  const NavGraph& g = *run.world.graph;
  std::vector<Eigen::Vector3d> points = e.trajectory_W;
  for (const auto& plan : e.planned_paths) points.insert(points.end(), plan.begin(), plan.end());
  for (const auto& id : e.reference_path) points.push_back(g.floorPoint(*g.find(id)));
  for (const auto& c : e.contacts) points.push_back(c.p_W);
  for (const TopDownMap* map : {full.get(), cropped.get()}) {
    for (const Eigen::Vector3d& p : points) {
      const MapRect area = map->panelArea(map->levelOf(p.z()));
      EXPECT_TRUE(inside(area, *map->pixel(p))) << p.transpose();
    }
    const Eigen::Vector3d goal = g.floorPoint(*g.find(e.reference_path.back()));
    const MapRect area = map->panelArea(map->levelOf(goal.z()));
    const std::vector<MapLabel> labels = map->placedLabels();
    int seen = 0;
    for (const Eigen::Vector2d& p : circlePixels(*map, goal, 3.0, 24)) {
      EXPECT_TRUE(inside(area, p)) << p.transpose();
      // Labels are written over the circle (a room's name).
      if (std::any_of(labels.begin(), labels.end(),
                      [&](const MapLabel& l) { return inside(l.rect, p); }))
        continue;
      EXPECT_TRUE(colourNear(*map, p, map_colours::kGoal, 1)) << p.transpose();
      ++seen;
    }
    EXPECT_GE(seen, 18);
  }
  // The contact markers are where the records put them on the cropped map too.
  for (const auto& c : e.contacts) {
    const Eigen::Vector2i q = rounded(*cropped->pixel(c.p_W));
    EXPECT_EQ(cropped->at(q.x(), q.y()), map_colours::kContact);
  }
}

TEST(EpisodeMapBounds, AutoCropOnALargeSceneAndNotOnTheHouse) {
  HouseEpisode h(0, 0);
  h = HouseEpisode(h.nodeNear(3.0, 3.0), h.nodeNear(5.0, 4.0));
  MapOptions o;
  o.labels = false;
  const auto house = episodeMap(h.world, h.episode, o);
  o.crop = MapOptions::Crop::kOff;
  const auto house_full = episodeMap(h.world, h.episode, o);
  EXPECT_EQ(house->width(), house_full->width());  // a house is not large

  // The same graph in a 40 x 40 m scene (a grid of rooms): cropped by default.
  h.world.scene = navbridge::testing::largeScene(8, 8, 1.0);
  h.world.rooms.clear();  // the house's storeys: the scene has one
  h.world.objects.clear();
  o.crop = MapOptions::Crop::kAuto;
  const auto large = episodeMap(h.world, h.episode, o);
  o.crop = MapOptions::Crop::kOff;
  const auto large_full = episodeMap(h.world, h.episode, o);
  EXPECT_LT(large->panelArea(0).width * 2, large_full->panelArea(0).width);
  EXPECT_TRUE(inside(large->panelArea(0), *large->pixel(h.at(h.a))));
  EXPECT_TRUE(inside(large->panelArea(0), *large->pixel(h.at(h.b))));
}

TEST(EpisodeMapFailedMoves, AFailedMoveIsADashedLineToItsTargetLabelledWithTheOutcome) {
  HouseEpisode h(0, 0);
  h = HouseEpisode(h.nodeNear(2.0, 3.0), h.nodeNear(2.5, 5.0));
  const int target = h.nodeNear(6.0, 3.0);
  const Eigen::Vector3d from = h.at(h.a);
  const Eigen::Vector3d to = h.at(target);
  ASSERT_GT((to - from).head<2>().norm(), 2.5);
  h.episode.failed_moves.push_back({h.id(target), from, "no-plan", "no path"});
  MapOptions o;
  o.labels = false;
  o.crop = MapOptions::Crop::kOff;
  const auto map = episodeMap(h.world, h.episode, o);
  const std::vector<MapLabel> labels = map->placedLabels();
  ASSERT_EQ(labels.size(), 1u);
  EXPECT_EQ(labels[0].text, "no-plan");
  // The label is at the line's middle, or one of the offsets near it.
  const Eigen::Vector2d mid = *map->pixel(0.5 * (from + to));
  EXPECT_LT(std::abs(labels[0].rect.x + 0.5 * labels[0].rect.width - mid.x()),
            labels[0].rect.width);
  EXPECT_LT(std::abs(labels[0].rect.y + 0.5 * labels[0].rect.height - mid.y()),
            3 * labels[0].rect.height);

  // Along the line (away from the markers at its ends and the label): dashes and gaps.
  const Eigen::Vector2d pa = *map->pixel(from);
  const Eigen::Vector2d pb = *map->pixel(to);
  const int n = static_cast<int>((pb - pa).norm());
  int on = 0;
  int off = 0;
  for (int k = 14; k < n - 14; ++k) {
    const Eigen::Vector2d p = pa + (pb - pa) * (static_cast<double>(k) / n);
    const MapRect& r = labels[0].rect;
    if (inside({r.x - 2, r.y - 2, r.width + 4, r.height + 4}, p)) continue;
    const Eigen::Vector2i q = rounded(p);
    (map->at(q.x(), q.y()) == map_colours::kFailedMove ? on : off) += 1;
  }
  EXPECT_GT(on, 0.4 * (on + off)) << on << " on, " << off << " off";
  EXPECT_GT(off, 0.2 * (on + off)) << on << " on, " << off << " off";
  // And nowhere else on the map but in the legend's swatch.
  int in_panels = 0;
  const MapRect area = map->panelArea(0);
  for (int y = area.y; y < area.y + area.height; ++y) {
    for (int x = area.x; x < area.x + area.width; ++x) {
      if (map->at(x, y) != map_colours::kFailedMove) continue;
      // Distance from the segment pa-pb.
      const Eigen::Vector2d p(x, y);
      const double t = std::clamp((p - pa).dot(pb - pa) / (pb - pa).squaredNorm(), 0.0, 1.0);
      if ((p - (pa + t * (pb - pa))).norm() > 3.0) ++in_panels;
    }
  }
  EXPECT_EQ(in_panels, 0);
  const MapRect legend{area.x + area.width * static_cast<int>(map->levels().size()), 0, 300,
                       map->height()};
  bool swatch = false;
  for (int y = legend.y; y < legend.height && !swatch; ++y) {
    for (int x = legend.x; x < map->width() && !swatch; ++x)
      swatch = map->at(x, y) == map_colours::kFailedMove;
  }
  EXPECT_TRUE(swatch);
}

TEST(TopDownMap, LabelsAreInsideTheirPanelsAndNeverOverlap) {
  // The house's room and object labels, and six failed moves from one spot to targets around
  // it, whose labels all want the same few pixels.
  HouseEpisode h(0, 0);
  h = HouseEpisode(h.nodeNear(4.0, 4.0), h.nodeNear(4.5, 6.0));
  const char* outcomes[] = {"no-plan", "blocked", "stuck", "timeout", "goal-in-collision", "fell"};
  int k = 0;
  for (const auto& [x, y] :
       {std::pair{5.5, 4.0}, {2.5, 4.0}, {4.0, 5.5}, {4.0, 2.5}, {5.5, 5.5}, {2.5, 2.5}}) {
    const int t = h.nodeNear(x, y);
    h.episode.failed_moves.push_back({h.id(t), h.at(h.a), outcomes[k++], ""});
  }
  MapOptions o;
  o.crop = MapOptions::Crop::kOff;
  const auto map = episodeMap(h.world, h.episode, o);
  const std::vector<MapLabel> labels = map->placedLabels();
  std::size_t failed = 0;
  for (const MapLabel& l : labels) {
    failed += std::find(std::begin(outcomes), std::end(outcomes), l.text) != std::end(outcomes);
  }
  // Failed moves come first: each is placed (distinct outcomes, so none is merged).
  EXPECT_EQ(failed, h.episode.failed_moves.size());
  EXPECT_GT(labels.size(), 20u);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    bool in_a_panel = false;
    for (int p = 0; p < static_cast<int>(map->levels().size()); ++p) {
      const MapRect a = map->panelArea(p);
      const MapRect& r = labels[i].rect;
      in_a_panel |= r.x >= a.x && r.y >= a.y && r.x + r.width <= a.x + a.width &&
                    r.y + r.height <= a.y + a.height;
    }
    EXPECT_TRUE(in_a_panel) << labels[i].text;
    for (std::size_t j = i + 1; j < labels.size(); ++j) {
      EXPECT_FALSE(overlap(labels[i].rect, labels[j].rect))
          << labels[i].text << " and " << labels[j].text;
    }
  }
  // They did compete: at their spots by their lines' midpoints, some failed-move labels would
  // overlap, and some were moved.
  std::vector<MapRect> wanted;
  int moved = 0;
  for (const MapLabel& l : labels) {
    const auto f = std::find_if(h.episode.failed_moves.begin(), h.episode.failed_moves.end(),
                                [&](const auto& m) { return m.outcome == l.text; });
    if (f == h.episode.failed_moves.end()) continue;
    const Eigen::Vector2d mid =
        *map->pixel(0.5 * (f->from_W + h.at(*h.world.graph->find(f->target))));
    // Their spot: 11 pixels above the middle (docs/reports.md).
    const MapRect r{static_cast<int>(std::lround(mid.x() - 0.5 * l.rect.width)),
                    static_cast<int>(std::lround(mid.y() - 11.0 - 0.5 * l.rect.height)),
                    l.rect.width, l.rect.height};
    moved += std::abs(r.x - l.rect.x) + std::abs(r.y - l.rect.y) > 1 ? 1 : 0;
    wanted.push_back(r);
  }
  bool would_overlap = false;
  for (std::size_t i = 0; i < wanted.size(); ++i) {
    for (std::size_t j = i + 1; j < wanted.size(); ++j)
      would_overlap |= overlap(wanted[i], wanted[j]);
  }
  EXPECT_TRUE(would_overlap);
  EXPECT_GT(moved, 0);
}

class EpisodeMap : public navbridge::testing::TempDirTest {};

TEST_F(EpisodeMap, ContactsArePaintedAtTheirRecordedPositions) {
  const FetchRun& run = fetchRun();
  const EpisodeRecord& r = run.records.front();
  const MapEpisode e = parseMapEpisode(recordToJson(r), "record");
  ASSERT_FALSE(e.contacts.empty());

  MapOptions o = MapOptions::fromBody(
      sim::loadBodySpec(navbridge::testing::sourceDir() + "/configs/robots/fetch.yaml"));
  TopDownMap bare(run.world, o);  // the same map without the episode
  TopDownMap map(run.world, o);
  map.drawGraph(*run.world.graph);
  map.drawEpisode(e, *run.world.graph);
  const std::string png = path("episode.png");
  map.writePng(png);
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  ASSERT_EQ(img.cols, map.width());
  ASSERT_EQ(img.rows, map.height());

  for (const auto& c : e.contacts) {
    const auto p = map.pixel(c.p_W);
    ASSERT_TRUE(p.has_value());
    const Eigen::Vector2i q = rounded(*p);
    EXPECT_EQ(map.at(q.x(), q.y()), map_colours::kContact) << c.p_W.transpose();
    const cv::Vec3b v = img.at<cv::Vec3b>(q.y(), q.x());  // BGR
    EXPECT_EQ((Rgb{v[2], v[1], v[0]}), map_colours::kContact);
    // Independently of the marker: the sliced mesh has the touched object at that spot (the
    // contact point is on its surface, so within a pixel or two of its drawn outline).
    bool object_near = false;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        const Rgb b = bare.at(q.x() + dx, q.y() + dy);
        object_near |= b == map_colours::kObject || b == map_colours::kObjectEdge;
      }
    }
    EXPECT_TRUE(object_near) << c.p_W.transpose();
  }
  // The start and goal markers sit on the reference path's ends.
  const Eigen::Vector2i s = rounded(
      *map.pixel(run.world.graph->floorPoint(*run.world.graph->find(e.reference_path.front()))));
  const Eigen::Vector2i g = rounded(
      *map.pixel(run.world.graph->floorPoint(*run.world.graph->find(e.reference_path.back()))));
  auto near_colour = [&](const Eigen::Vector2i& at, const Rgb& colour) {
    for (int dy = -6; dy <= 6; ++dy) {
      for (int dx = -6; dx <= 6; ++dx) {
        if (map.at(at.x() + dx, at.y() + dy) == colour) return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(near_colour(s, map_colours::kStart));
  EXPECT_TRUE(near_colour(g, map_colours::kGoal));
}

TEST_F(EpisodeMap, LoadMapEpisodeFindsTheRecordOrNamesTheFile) {
  const FetchRun& run = fetchRun();
  {
    std::ofstream f(path("episodes.jsonl"));
    for (const auto& r : run.records) f << recordToJson(r) << "\n";
  }
  const MapEpisode e = loadMapEpisode(path("episodes.jsonl"), run.records.back().instr_id);
  EXPECT_EQ(e.instr_id, run.records.back().instr_id);
  EXPECT_FALSE(e.summary.empty());
  try {
    loadMapEpisode(path("episodes.jsonl"), "nope_0");
    FAIL() << "expected an InputError";
  } catch (const InputError& ex) {
    EXPECT_NE(std::string(ex.what()).find("episodes.jsonl"), std::string::npos);
    EXPECT_NE(std::string(ex.what()).find("nope_0"), std::string::npos);
  }
}

}  // namespace
}  // namespace navbridge::bridge
