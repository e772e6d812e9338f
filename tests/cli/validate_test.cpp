// End-to-end tests of `navbridge validate`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "sim/core/json_input.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge {
namespace {

namespace fs = std::filesystem;
using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;
using ::testing::HasSubstr;

const std::string kWorlds = navbridge::testing::sourceDir() + "/worlds";
const std::string kRobots = navbridge::testing::sourceDir() + "/configs/robots";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

class ValidateCli : public navbridge::testing::TempDirTest {
 protected:
  std::string validate(const std::string& extra) const {
    return nb() + " validate --world " + shellQuote(kWorlds + "/house0001") + " --world " +
           shellQuote(kWorlds + "/house0002") + " " + extra;
  }
};

TEST_F(ValidateCli, SeveralRobotsGiveOneTableAndOneRecordPerEdgeAndRobot) {
  const std::string episodes = kWorlds + "/house0002/episodes/val_seen_r2r.json";
  const auto r =
      runCommand(validate("--robot " + shellQuote(kRobots + "/vlnce.yaml") + " --robot " +
                          shellQuote(kRobots + "/fetch.yaml") + " --episodes " +
                          shellQuote(episodes) + " --out " + shellQuote(path("out"))));
  ASSERT_EQ(r.status, 0) << r.output;
  // One table: a header naming both robots, then one row per verdict with a share per robot.
  EXPECT_THAT(r.output, ::testing::ContainsRegex("edges \\(share\\) +vlnce +fetch\n"));
  EXPECT_THAT(r.output, ::testing::ContainsRegex("\n  free +1\\.0000 +0\\.[0-9]{4}\n"));
  EXPECT_THAT(r.output, ::testing::ContainsRegex("\n  val_seen_r2r\\.json +1\\.0000 +0\\."));

  for (const char* png : {"house0001_vlnce.png", "house0001_fetch.png", "house0002_vlnce.png",
                          "house0002_fetch.png"}) {
    EXPECT_EQ(readFileText(path("out/") + png).substr(0, 8), "\x89PNG\r\n\x1a\n") << png;
  }
  EXPECT_FALSE(fs::exists(path("out/trajectories.jsonl")));
  const std::string edges_text = readFileText(path("out/edges.jsonl"));
  EXPECT_THAT(edges_text.substr(0, edges_text.find('\n')),
              ::testing::MatchesRegex("\\{\"scan\":.*,\"from\":.*,\"to\":.*,\"robot\":.*,"
                                      "\"verdict\":.*,\"straight_free\":.*,\"min_clearance_m\":.*,"
                                      "\"plan_ratio\":.*,\"blocking_object\":.*,"
                                      "\"blocking_label\":.*\\}"));
  const auto edges = parseJsonLines(edges_text, "edges.jsonl");
  std::map<std::string, int> per_robot;
  std::map<std::string, int> fetch_verdicts;
  for (const auto& e : edges) {
    ++per_robot[e.at("robot").get<std::string>()];
    if (e.at("robot") == "fetch") ++fetch_verdicts[e.at("verdict").get<std::string>()];
    if (e.at("verdict") == "free") {
      // 1, or close to it where the planner moved a node touching furniture to free space.
      EXPECT_NEAR(e.at("plan_ratio").get<double>(), 1.0, 0.1);
    } else if (e.at("verdict") == "blocked") {
      EXPECT_TRUE(e.at("plan_ratio").is_null());
    }
  }
  EXPECT_EQ(per_robot["vlnce"], 48 + 110);  // every undirected edge of the two houses
  EXPECT_EQ(per_robot["fetch"], 48 + 110);
  EXPECT_GT(fetch_verdicts["step"], 0);  // fetch climbs 3 cm: not the stairs of house0002
  EXPECT_GT(fetch_verdicts["detour"], 0);

  const auto paths = parseJsonLines(readFileText(path("out/episodes.jsonl")), "episodes.jsonl");
  const auto reference = parseJson(readFileText(episodes), "val_seen_r2r.json");
  std::size_t instructions = 0;
  for (const auto& e : reference) instructions += e.at("instructions").size();
  ASSERT_EQ(paths.size(), 2 * instructions);
  for (const auto& p : paths) {
    EXPECT_EQ(p.at("group"), "val_seen_r2r.json");
    if (p.at("executable").get<bool>()) {
      EXPECT_TRUE(p.at("reason").is_null());
    } else {
      EXPECT_EQ(p.at("robot"), "fetch");
      EXPECT_THAT(p.at("first_failing_edge").get<std::string>(), HasSubstr("->"));
    }
  }

  const Json summary = parseJson(readFileText(path("out/summary.json")), "summary.json");
  for (const char* robot : {"vlnce", "fetch"}) {
    const Json& s = summary.at("robots").at(robot);
    EXPECT_EQ(s.at("edges").at("total"), 158);
    double share = 0.0;
    for (const auto& [k, v] : s.at("edges").at("shares").items()) share += v.get<double>();
    EXPECT_NEAR(share, 1.0, 1e-12);
    EXPECT_EQ(s.at("episodes").at("val_seen_r2r.json").at("episodes"), instructions);
  }
  EXPECT_EQ(summary["robots"]["vlnce"]["edges"]["executable_share"], 1.0);
  EXPECT_LT(summary["robots"]["fetch"]["episodes"]["val_seen_r2r.json"]["executable_share"], 1.0);
}

TEST_F(ValidateCli, PredictionsAreCheckedLikeReferencePaths) {
  const std::string episodes = kWorlds + "/house0002/episodes/val_seen_r2r.json";
  const Json reference = parseJson(readFileText(episodes), "val_seen_r2r.json");
  Json sub = Json::array();
  for (const auto& e : reference) {
    Json traj = Json::array();
    for (const auto& vp : e["path"]) {
      traj.push_back({vp, 0.0, 0.0});
      traj.push_back({vp, 1.0, 0.0});  // turning in place repeats the viewpoint
    }
    sub.push_back(
        {{"instr_id", std::to_string(e["path_id"].get<int>()) + "_0"}, {"trajectory", traj}});
  }
  std::ofstream(path("sub.json")) << sub.dump();
  const auto r = runCommand(validate(
      "--robot " + shellQuote(kRobots + "/fetch.yaml") + " --episodes " + shellQuote(episodes) +
      " --predictions " + shellQuote(path("sub.json")) + " --out " + shellQuote(path("out"))));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto paths = parseJsonLines(readFileText(path("out/episodes.jsonl")), "episodes.jsonl");
  std::map<std::string, Json> reference_results;
  for (const auto& p : paths) {
    if (p.at("group") == "val_seen_r2r.json")
      reference_results[p.at("instr_id").get<std::string>()] = p;
  }
  int predictions = 0;
  for (const auto& p : paths) {
    if (p.at("group") != "predictions") continue;
    ++predictions;
    const Json& ref = reference_results.at(p.at("instr_id").get<std::string>());
    EXPECT_EQ(p.at("executable"), ref.at("executable"));
    EXPECT_EQ(p.at("first_failing_edge"), ref.at("first_failing_edge"));
    EXPECT_EQ(p.at("reason"), ref.at("reason"));
  }
  EXPECT_EQ(predictions, static_cast<int>(reference.size()));
  EXPECT_THAT(r.output, HasSubstr("  predictions"));
}

TEST_F(ValidateCli, TrajectoriesOfAnEvalRunAreSwept) {
  // Two trajectories in the style of an eval run's episodes.jsonl: one between two nodes of
  // house0001 joined by a free edge (floor points from its connectivity), one far outside
  // through the house's outer wall.
  const Json graph =
      parseJson(readFileText(kWorlds + "/house0001/connectivity.json"), "connectivity.json");
  auto floor = [&](std::size_t i) {
    const Json& p = graph[i]["pose"];
    return Json::array({p[3], p[7], p[11].get<double>() - graph[i]["height"].get<double>()});
  };
  std::size_t j = 1;
  while (!graph[0]["unobstructed"][j].get<bool>()) ++j;
  const Json a = floor(0);
  const Json b = floor(j);
  Json inside = {{"instr_id", "1_0"}, {"scan", "house0001"}, {"mode", "physics"}};
  inside["trajectory"] = Json::array({{0.0, a[0], a[1], a[2], 0.0}, {2.0, b[0], b[1], b[2], 0.0}});
  Json through = {{"instr_id", "2_0"}, {"scan", "house0001"}};
  through["trajectory"] = Json::array(
      {{0.0, a[0], a[1], a[2], 0.0}, {10.0, a[0].get<double>() + 100.0, a[1], a[2], 0.0}});
  std::ofstream(path("run.jsonl")) << inside.dump() << "\n" << through.dump() << "\n";
  const auto r = runCommand(nb() + " validate --world " + shellQuote(kWorlds + "/house0001") +
                            " --robot " + shellQuote(kRobots + "/vlnce.yaml") + " --trajectories " +
                            shellQuote(path("run.jsonl")) + " --out " + shellQuote(path("out")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, ::testing::ContainsRegex("trajectories \\(collision-free\\) +0\\.5000\n"));
  const auto t = parseJsonLines(readFileText(path("out/trajectories.jsonl")), "t.jsonl");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0]["collision_free"], true);
  EXPECT_EQ(t[1]["collision_free"], false);
  EXPECT_EQ(t[1]["first_collision_segment"], 0);
  EXPECT_GT(t[1]["first_collision_t_s"].get<double>(), 0.0);
  const Json summary = parseJson(readFileText(path("out/summary.json")), "summary.json");
  EXPECT_EQ(summary["robots"]["vlnce"]["trajectories"]["collision_free_share"], 0.5);
}

TEST_F(ValidateCli, SameNamedEpisodeFilesOfTwoWorldsAreOneGroupButTwoScansOfTheirSplit) {
  const std::string a = kWorlds + "/house0001/episodes/val_seen_r2r.json";
  const std::string b = kWorlds + "/house0002/episodes/val_seen_r2r.json";
  const auto r = runCommand(validate("--quiet --robot " + shellQuote(kRobots + "/fetch.yaml") +
                                     " --episodes " + shellQuote(a) + " " + shellQuote(b) +
                                     " --out " + shellQuote(path("out"))));
  ASSERT_EQ(r.status, 0) << r.output;
  std::map<std::string, int> episodes;    // scan -> paths
  std::map<std::string, int> executable;  // scan -> executable paths
  for (const auto& p : parseJsonLines(readFileText(path("out/episodes.jsonl")), "episodes")) {
    EXPECT_EQ(p.at("group"), "val_seen_r2r.json");
    EXPECT_EQ(p.at("split"), "val_seen_r2r");
    ++episodes[p.at("scan").get<std::string>()];
    if (p.at("executable").get<bool>()) ++executable[p.at("scan").get<std::string>()];
  }
  ASSERT_EQ(episodes.size(), 2u);
  const Json summary = parseJson(readFileText(path("out/summary.json")), "summary.json");
  const Json& fetch = summary.at("robots").at("fetch");
  // The group merges the two files; by_split keeps their worlds apart.
  EXPECT_EQ(fetch.at("episodes").at("val_seen_r2r.json").at("episodes"),
            episodes["house0001"] + episodes["house0002"]);
  const Json& split = fetch.at("by_split").at("val_seen_r2r");
  ASSERT_EQ(split.size(), 2u);
  int edges = 0;
  for (const char* scan : {"house0001", "house0002"}) {
    EXPECT_EQ(split.at(scan).at("episodes"), episodes[scan]) << scan;
    EXPECT_EQ(split.at(scan).at("executable"), executable[scan]) << scan;
    const Json& s = fetch.at("by_scan").at(scan);
    EXPECT_EQ(s.at("episodes").at("episodes"), episodes[scan]) << scan;
    edges += s.at("edges").at("total").get<int>();
  }
  EXPECT_EQ(edges, fetch.at("edges").at("total"));
  EXPECT_EQ(fetch.at("by_scan").at("house0001").at("edges").at("total"), 48);
  EXPECT_LT(executable["house0002"], episodes["house0002"]);  // fetch fails some there
}

TEST_F(ValidateCli, MatterportLayoutGivesTheSameVerdictsAsTheWorldFolder) {
  // worlds/house0001 laid out as Matterport3D data: a connectivity folder and a scenes folder.
  fs::create_directories(path("conn"));
  fs::create_directories(path("scenes/house0001"));
  std::ofstream(path("conn/scans.txt")) << "house0001\n";
  fs::copy_file(kWorlds + "/house0001/connectivity.json", path("conn/house0001_connectivity.json"));
  fs::copy_file(kWorlds + "/house0001/house.glb", path("scenes/house0001/house0001.glb"));
  const std::string robot = " --robot " + shellQuote(kRobots + "/fetch.yaml");
  auto r = runCommand(nb() + " validate --connectivity " + shellQuote(path("conn")) + " --scenes " +
                      shellQuote(path("scenes")) + " --scene-up z" + robot + " --out " +
                      shellQuote(path("mp")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(nb() + " validate --world " + shellQuote(kWorlds + "/house0001") + robot +
                 " --out " + shellQuote(path("world")));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto mp = parseJsonLines(readFileText(path("mp/edges.jsonl")), "mp");
  const auto world = parseJsonLines(readFileText(path("world/edges.jsonl")), "world");
  ASSERT_EQ(mp.size(), world.size());
  for (std::size_t i = 0; i < mp.size(); ++i) {
    EXPECT_EQ(mp[i]["verdict"], world[i]["verdict"]) << i;
    // No objects.json in this layout: no object's label, only the kind of structure in the way.
    const Json& label = mp[i]["blocking_label"];
    if (!label.is_null()) {
      EXPECT_THAT(label.get<std::string>(),
                  ::testing::AnyOf("step (stairs or a ledge)", "no floor", "wall", "door frame"))
          << i;
      EXPECT_EQ(label, world[i]["blocking_label"]) << i;
    }
  }
}

TEST_F(ValidateCli, BadInputIsExitTwoWithTheFileOrOption) {
  const std::string robot = " --robot " + shellQuote(kRobots + "/vlnce.yaml");
  const std::string out = " --out " + shellQuote(path("out"));
  auto r = runCommand(validate("--robot " + shellQuote(path("missing.yaml")) + out));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("missing.yaml"));
  r = runCommand(nb() + " validate" + robot + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("give either --world DIR... or --connectivity DIR"));
  r = runCommand(nb() + " validate --connectivity " + shellQuote(path("c")) + robot + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--scenes: required with --connectivity"));
  r = runCommand(validate(robot + robot + out));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("robot name vlnce given twice"));
  r = runCommand(validate(robot + out) + " --world " + shellQuote(path("nowhere")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("nowhere"));
  std::ofstream(path("sub.json")) << R"([{"instr_id": "x_0", "trajectory": [["abc", 0, 0]]}])";
  r = runCommand(validate(robot + " --predictions " + shellQuote(path("sub.json")) + out));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("sub.json: [0]: instr_id x_0: viewpoint abc is in no loaded "
                                  "graph"));
  std::ofstream(path("traj.jsonl"))
      << R"({"instr_id": "1_0", "scan": "house0001", "trajectory": [[0, 1, 2]]})";
  r = runCommand(validate(robot + " --trajectories " + shellQuote(path("traj.jsonl")) + out));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output,
              HasSubstr("traj.jsonl: line 1.trajectory[0]: expected [t_s, x, y, z, heading_rad]"));
  std::ofstream(path("ep.json")) << "[1, 2]";
  r = runCommand(validate(robot + " --episodes " + shellQuote(path("ep.json")) + out));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("ep.json"));
}

}  // namespace
}  // namespace navbridge
