// Top-down maps (bridge/report/map.h): storeys, projection, and contacts drawn where the records
// say.

#include "bridge/report/map.h"

#include <gtest/gtest.h>

#include <algorithm>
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
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

const std::string kHouse2 = navbridge::testing::sourceDir() + "/worlds/house_0002";

Eigen::Vector2i rounded(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))};
}

// The physics episodes of house_0002's path 200024 with the fetch body: the body starts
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
