// Tests of bridge/run/validate_run: a whole validation run gives what validateGraph and
// validatePath give directly, writes the run folder, and names the option for bad input.

#include "bridge/run/validate_run.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/core/json_input.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
using navbridge::testing::inputErrorOf;
using ::testing::HasSubstr;

const std::string kHouse = navbridge::testing::sourceDir() + "/worlds/house0001";
const std::string kEpisodes = kHouse + "/episodes/val_seen_r2r.json";
const std::string kVlnce = navbridge::testing::sourceDir() + "/configs/robots/vlnce.yaml";

class ValidateRun : public navbridge::testing::TempDirTest {
 protected:
  ValidateRequest houseRequest() const {
    ValidateRequest r;
    r.worlds = {kHouse};
    r.robots = {kVlnce};
    r.quiet = true;
    return r;
  }
};

TEST_F(ValidateRun, OneRobotOnAWorldIsWhatValidateGraphAndValidatePathGive) {
  // One prediction whose instr_id is no episode's: its scan is the graph holding its start.
  const std::vector<Episode> episodes = loadEpisodes(kEpisodes);
  Json traj = Json::array();
  for (const auto& vp : episodes[0].path) traj.push_back({vp, 0.0, 0.0});
  Json prediction = Json::object();
  prediction["instr_id"] = "p_0";
  prediction["trajectory"] = traj;
  std::ofstream(path("sub.json")) << Json::array({prediction}).dump();

  ValidateRequest request = houseRequest();
  request.episodes = {kEpisodes};
  request.predictions = path("sub.json");
  request.threads = 2;
  request.out = path("out");
  const std::vector<RobotValidation> results = runValidation(request);

  const sim::BodySpec body = sim::loadBodySpec(kVlnce);
  const EvalWorlds worlds = EvalWorlds::fromWorldDirs({kHouse}, body, true, false);
  WorldLoadOptions no_mesh;
  no_mesh.load_mesh = false;
  const World world = loadWorld(kHouse, no_mesh);
  const EmbodiedWorld& w = worlds.world("house0001");
  ValidationConfig config;
  config.threads = 1;
  const GraphValidation direct = validateGraph(*w.collision, *w.graph, body, config, world.objects);

  ASSERT_EQ(results.size(), 1u);
  const RobotValidation& r = results[0];
  EXPECT_EQ(r.robot, "vlnce");
  ASSERT_EQ(r.graphs.size(), 1u);
  const GraphValidation& g = r.graphs[0];
  EXPECT_EQ(g.scan, "house0001");
  EXPECT_EQ(g.robot, "vlnce");
  EXPECT_FALSE(g.directed);
  ASSERT_EQ(g.edges.size(), 48u);  // the house's undirected edges
  ASSERT_EQ(g.edges.size(), direct.edges.size());
  for (std::size_t i = 0; i < g.edges.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(g.edges[i].from, direct.edges[i].from);
    EXPECT_EQ(g.edges[i].to, direct.edges[i].to);
    EXPECT_EQ(g.edges[i].verdict, direct.edges[i].verdict);
    EXPECT_EQ(g.edges[i].straight_free, direct.edges[i].straight_free);
    EXPECT_EQ(g.edges[i].min_clearance_m, direct.edges[i].min_clearance_m);
    EXPECT_EQ(g.edges[i].plan_ratio, direct.edges[i].plan_ratio);
    EXPECT_EQ(g.edges[i].blocking_object, direct.edges[i].blocking_object);
    EXPECT_EQ(g.edges[i].blocking_label, direct.edges[i].blocking_label);
  }
  EXPECT_EQ(g.lookup, direct.lookup);

  // Episodes first, in file order, then the prediction.
  ASSERT_EQ(r.paths.size(), episodes.size() + 1);
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    SCOPED_TRACE(episodes[i].instr_id);
    const PathValidation p = validatePath(direct, *w.graph, episodes[i].path);
    EXPECT_EQ(r.paths[i].instr_id, episodes[i].instr_id);
    EXPECT_EQ(r.paths[i].group, "val_seen_r2r.json");
    EXPECT_EQ(r.paths[i].scan, "house0001");
    EXPECT_EQ(r.paths[i].executable, p.executable);
    EXPECT_EQ(r.paths[i].reason, p.reason);
  }
  EXPECT_EQ(r.paths.back().instr_id, "p_0");
  EXPECT_EQ(r.paths.back().group, "predictions");
  EXPECT_EQ(r.paths.back().scan, "house0001");
  EXPECT_TRUE(r.trajectories.empty());

  // The run folder, with what `navbridge report` needs in summary.json.
  EXPECT_EQ(parseJsonLines(readFileText(path("out/edges.jsonl")), "edges").size(), 48u);
  EXPECT_EQ(parseJsonLines(readFileText(path("out/episodes.jsonl")), "episodes").size(),
            episodes.size() + 1);
  EXPECT_TRUE(fs::exists(path("out/house0001_vlnce.png")));
  EXPECT_FALSE(fs::exists(path("out/trajectories.jsonl")));
  const Json summary = parseJson(readFileText(path("out/summary.json")), "summary.json");
  EXPECT_EQ(summary["robots"]["vlnce"]["edges"]["total"], 48);
  EXPECT_EQ(summary["worlds"], Json::array({fs::absolute(kHouse).lexically_normal().string()}));
  EXPECT_EQ(summary["robot_files"]["vlnce"], fs::absolute(kVlnce).lexically_normal().string());
}

TEST_F(ValidateRun, TrajectoriesAreSweptAndNothingIsWrittenWithoutOut) {
  // A trajectory from node 0 far out through the house's outer wall.
  const World world = loadWorld(kHouse);
  const Eigen::Vector3d a = world.graph->floorPoint(0);
  Json through = {{"instr_id", "1_0"}, {"scan", "house0001"}};
  through["trajectory"] =
      Json::array({{0.0, a.x(), a.y(), a.z(), 0.0}, {10.0, a.x() + 100.0, a.y(), a.z(), 0.0}});
  std::ofstream(path("run.jsonl")) << through.dump() << "\n";
  ValidateRequest request = houseRequest();
  request.trajectories = path("run.jsonl");
  const std::vector<RobotValidation> results = runValidation(request);
  ASSERT_EQ(results.size(), 1u);
  ASSERT_EQ(results[0].trajectories.size(), 1u);
  EXPECT_FALSE(results[0].trajectories[0].collision_free);
  EXPECT_EQ(results[0].trajectories[0].first_collision_segment, 0);
  // With world folders every world's graph is validated, trajectories or not.
  ASSERT_EQ(results[0].graphs.size(), 1u);
  EXPECT_EQ(results[0].graphs[0].edges.size(), 48u);
  // Nothing but the input in the test's folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(ValidateRun, AnEpisodeSetIsItsWorldsFile) {
  ValidateRequest by_file = houseRequest();
  by_file.episodes = {kEpisodes};
  ValidateRequest by_set = houseRequest();
  by_set.episode_sets = {"val_seen_r2r"};
  const std::vector<RobotValidation> a = runValidation(by_file);
  const std::vector<RobotValidation> b = runValidation(by_set);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  ASSERT_GT(a[0].paths.size(), 5u);
  ASSERT_EQ(a[0].paths.size(), b[0].paths.size());
  for (std::size_t i = 0; i < a[0].paths.size(); ++i)
    EXPECT_EQ(pathValidationJson(a[0].paths[i]), pathValidationJson(b[0].paths[i])) << i;
  ValidateRequest unknown = houseRequest();
  unknown.episode_sets = {"nope"};
  EXPECT_THAT(inputErrorOf([&] { runValidation(unknown); }),
              HasSubstr("--episode-set: no world given has a set named nope"));
}

TEST_F(ValidateRun, BadInputNamesTheOptionOrFile) {
  ValidateRequest none = houseRequest();
  none.worlds.clear();
  EXPECT_THAT(inputErrorOf([&] { runValidation(none); }),
              HasSubstr("give either --world DIR... or --connectivity DIR"));
  none.connectivity = path("conn");
  EXPECT_THAT(inputErrorOf([&] { runValidation(none); }),
              HasSubstr("--scenes: required with --connectivity"));

  ValidateRequest twice = houseRequest();
  twice.robots = {kVlnce, kVlnce};
  EXPECT_THAT(inputErrorOf([&] { runValidation(twice); }),
              HasSubstr("robot name vlnce given twice"));
  ValidateRequest no_robot = houseRequest();
  no_robot.robots.clear();
  EXPECT_THAT(inputErrorOf([&] { runValidation(no_robot); }), HasSubstr("--robot"));

  std::ofstream(path("sub.json")) << R"([{"instr_id": "x_0", "trajectory": [["abc", 0, 0]]}])";
  ValidateRequest sub = houseRequest();
  sub.predictions = path("sub.json");
  EXPECT_THAT(inputErrorOf([&] { runValidation(sub); }),
              HasSubstr("sub.json: [0]: instr_id x_0: viewpoint abc is in no loaded graph"));

  std::ofstream(path("traj.jsonl"))
      << R"({"instr_id": "1_0", "scan": "elsewhere", "trajectory": [[0, 1, 2, 0, 0]]})";
  ValidateRequest traj = houseRequest();
  traj.trajectories = path("traj.jsonl");
  EXPECT_THAT(inputErrorOf([&] { runValidation(traj); }),
              HasSubstr("instr_id 1_0: scan elsewhere is not loaded"));
  EXPECT_FALSE(fs::exists(path("out")));
}

}  // namespace
}  // namespace navbridge::bridge
