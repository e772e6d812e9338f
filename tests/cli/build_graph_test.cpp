// End-to-end tests of `navbridge build-graph`, `navbridge worldgen --from-scene` and
// `navbridge graph-fit`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include <opencv2/imgcodecs.hpp>

#include "bridge/graph/nav_graph.h"
#include "bridge/report/map.h"
#include "bridge/world/world.h"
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
const std::string kVlnce = navbridge::testing::sourceDir() + "/configs/robots/vlnce.yaml";
const std::string kHouseMesh = kWorlds + "/house0001/house.glb";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

class BuildGraphCli : public navbridge::testing::TempDirTest {
 protected:
  std::string buildGraph(const std::string& scene, const std::string& out,
                         const std::string& extra = "") const {
    return nb() + " build-graph --scene " + shellQuote(scene) + " --robot " + shellQuote(kVlnce) +
           " --out " + shellQuote(out) + " " + extra;
  }
};

TEST_F(BuildGraphCli, WritesAConnectivityFileAndItsStatisticsDeterministically) {
  const auto r = runCommand(buildGraph(kHouseMesh, path("a.json"), "--seed 3"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, ::testing::ContainsRegex(
                            "[0-9]+ nodes, [0-9]+ edges, 1 component\\(s\\); edge length mean "
                            "[0-9.]+ m, median [0-9.]+ m; degree mean [0-9.]+"));
  const auto graph = bridge::loadConnectivityFile(path("a.json"));
  EXPECT_GT(graph->size(), 5);
  EXPECT_GT(graph->edgeCount(), graph->size() - 2);
  // Not a terminal: no progress bar.
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("[#")));

  ASSERT_EQ(runCommand(buildGraph(kHouseMesh, path("b.json"), "--seed 3 --threads 2")).status, 0);
  EXPECT_EQ(readFileText(path("a.json")), readFileText(path("b.json")));
  ASSERT_EQ(runCommand(buildGraph(kHouseMesh, path("c.json"), "--seed 4")).status, 0);
  EXPECT_NE(readFileText(path("a.json")), readFileText(path("c.json")));
}

TEST_F(BuildGraphCli, MapShowsTheDroppedRegionsNumberedWithTheirArea) {
  const auto r =
      runCommand(buildGraph(kHouseMesh, path("g.json"), "--map " + shellQuote(path("g.png"))));
  ASSERT_EQ(r.status, 0) << r.output;
  // house0001's furniture tops are floor-like regions the body cannot reach: dropped.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex("dropped region 1: ([0-9.]+) m2")))
      << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote " + path("g.png")));
  const cv::Mat img = cv::imread(path("g.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  const bridge::Rgb& c = bridge::map_colours::kDroppedFloor;
  int shaded = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b& v = img.at<cv::Vec3b>(y, x);
      shaded += v[2] == c[0] && v[1] == c[1] && v[0] == c[2] ? 1 : 0;
    }
  }
  // At 64 px/m a region of A m2 is about A * 64^2 px (less its label), plus the legend swatch.
  EXPECT_GT(shaded, 0.5 * std::stod(m[1]) * 64 * 64);
  // The map is refused where it cannot be written, and the graph is still written first.
  const auto bad = runCommand(
      buildGraph(kHouseMesh, path("h.json"), "--map " + shellQuote(path("no/such/dir/g.png"))));
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("no/such/dir/g.png"));
}

TEST_F(BuildGraphCli, OptionsHaveRanges) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--threads 100000", "build-graph: --threads: expected 0 (all cores) to 256, got 100000"},
      {"--spacing 0.01", "build-graph: --spacing: expected metres in [0.5, 50], got 0.01"},
      {"--cell 0.001", "build-graph: --cell: expected at least 0.02 m, got 0.001"},
      {"--seed -1", "--seed: expected an integer in [0, 18446744073709551615], got -1"},
  };
  for (const auto& [option, message] : cases) {
    const auto r = runCommand(buildGraph(kHouseMesh, path("a.json"), option));
    EXPECT_EQ(r.status, 2) << option << ": " << r.output;
    EXPECT_THAT(r.output, HasSubstr(message)) << option;
  }
  auto r = runCommand(nb() + " graph-fit --world " + shellQuote(kWorlds + "/house0001") +
                      " --robot " + shellQuote(kVlnce) + " --threads 1000");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("graph-fit: --threads: expected 0 (all cores) to 256, got 1000"));
  r = runCommand(nb() + " map --world " + shellQuote(kWorlds + "/house0001") + " --out " +
                 shellQuote(path("m.png")) + " --px-per-m -5");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output,
              HasSubstr("map: --px-per-m: expected pixels per metre in [1, 1000], got -5"));
  r = runCommand(nb() + " map --world " + shellQuote(kWorlds + "/house0001") + " --out " +
                 shellQuote(path("m.png")) + " --px-per-m nan");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--px-per-m"));
  // Invalid UTF-8 on the command line: an input error naming the argument, not a JSON error.
  r = runCommand(nb() + " build-graph --scene " + shellQuote(kHouseMesh) + " --robot " +
                 shellQuote(kVlnce) + " --out " + shellQuote(path("a\xff.json")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("command line: argument 6: invalid UTF-8 in"));
}

TEST_F(BuildGraphCli, InputErrorsNameTheFileOrOption) {
  auto r = runCommand(buildGraph(path("missing.glb"), path("a.json")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("missing.glb"));

  r = runCommand(buildGraph(kHouseMesh, path("a.json"), "--spacing -1"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--spacing: expected a positive number"));

  r = runCommand(buildGraph(kHouseMesh, path("a.json"), "--up x"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--up"));

  {
    std::ofstream bad(path("robot.yaml"));
    bad << "name: bad\nradius_m: -0.1\n";
  }
  r = runCommand(nb() + " build-graph --scene " + shellQuote(kHouseMesh) + " --robot " +
                 shellQuote(path("robot.yaml")) + " --out " + shellQuote(path("a.json")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("robot.yaml"));

  r = runCommand(nb() + " worldgen --from-scene " + shellQuote(kHouseMesh) + " --out " +
                 shellQuote(path("w")));
  EXPECT_EQ(r.status, 2);  // --from-scene needs --graph
  EXPECT_THAT(r.output, HasSubstr("--graph"));

  {
    std::ofstream bad(path("bad.json"));
    bad << "[{\"image_id\": 3}]";
  }
  r = runCommand(nb() + " worldgen --from-scene " + shellQuote(kHouseMesh) + " --graph " +
                 shellQuote(path("bad.json")) + " --out " + shellQuote(path("w")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("bad.json: [0]"));

  r = runCommand(nb() + " worldgen --out " + shellQuote(path("w")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--seed"));

  r = runCommand(nb() + " graph-fit --world " + shellQuote(kWorlds + "/house0001") + " --robot " +
                 shellQuote(kVlnce) + " --grid-lambda-d 2:1:0.1");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--grid-lambda-d: expected LO:HI:STEP"));
}

TEST_F(BuildGraphCli, WorldgenFromSceneWritesAWorldThatLoadsAndEvaluates) {
  ASSERT_EQ(runCommand(buildGraph(kHouseMesh, path("g.json"))).status, 0);
  const auto r = runCommand(nb() + " worldgen --from-scene " + shellQuote(kHouseMesh) +
                            " --graph " + shellQuote(path("g.json")) + " --name scene-a --r2r 8 " +
                            "--rxr 4 --out " + shellQuote(path("w")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("8 R2R paths, 4 RxR paths"));
  const bridge::World w = bridge::loadWorld(path("w"));
  EXPECT_EQ(w.name(), "scene-a");
  EXPECT_EQ(w.spec.mesh, "house.glb");
  EXPECT_TRUE(w.objects.empty());
  EXPECT_EQ(w.spec.provenance.at("instructions"), "generic (no objects)");
  EXPECT_EQ(readFileText(path("w/connectivity.json")), readFileText(path("g.json")));
  const auto r2r = parseJson(readFileText(w.episodesPath("val_unseen_r2r")), "r2r");
  ASSERT_EQ(r2r.size(), 8u);
  for (const auto& e : r2r) {
    ASSERT_EQ(e.at("instructions").size(), 3u);
    for (const auto& text : e.at("instructions")) {
      EXPECT_THAT(text.get<std::string>(), ::testing::MatchesRegex("[A-Z].*metres?.*\\."));
    }
  }
  const auto rxr = parseJson(readFileText(w.episodesPath("val_unseen_rxr")), "rxr");
  EXPECT_EQ(rxr.size(), 4u);

  const auto e = runCommand(nb() + " eval --quiet --world " + shellQuote(path("w")) +
                            " --episode-set val_unseen_r2r --agent oracle --mode physics --robot " +
                            shellQuote(kVlnce) + " --out " + shellQuote(path("run")));
  ASSERT_EQ(e.status, 0) << e.output;
  const auto summary = parseJson(readFileText(path("run/summary.json")), "summary.json");
  EXPECT_GE(summary.at("continuous").at("success").get<double>(), 0.95);
}

TEST_F(BuildGraphCli, WorldgenFromSceneCopiesTheFilesAnObjNames) {
  fs::create_directories(path("scene/mat"));
  {
    std::ofstream obj(path("scene/room.obj"));
    obj << "mtllib mat/room.mtl\n"
           "v 0 0 0\nv 8 0 0\nv 8 6 0\nv 0 6 0\nusemtl floor\nf 1 2 3\nf 1 3 4\n";
    std::ofstream mtl(path("scene/mat/room.mtl"));
    mtl << "newmtl floor\nKd 0.5 0.5 0.5\n";
  }
  ASSERT_EQ(runCommand(buildGraph(path("scene/room.obj"), path("g.json"))).status, 0);
  const auto r = runCommand(nb() + " worldgen --from-scene " + shellQuote(path("scene/room.obj")) +
                            " --graph " + shellQuote(path("g.json")) + " --r2r 0 --rxr 0 --out " +
                            shellQuote(path("w")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("1 files beside the mesh"));
  EXPECT_EQ(readFileText(path("w/mat/room.mtl")), readFileText(path("scene/mat/room.mtl")));
  const bridge::World w = bridge::loadWorld(path("w"));
  bool floor_material = false;  // read from the copied .mtl
  for (const auto& m : w.scene->materials) floor_material = floor_material || m.name == "floor";
  EXPECT_TRUE(floor_material);
  EXPECT_TRUE(w.spec.episodes.empty());
}

TEST_F(BuildGraphCli, GraphFitReportsPrecisionRecallAndF1) {
  const auto r =
      runCommand(nb() + " graph-fit --world " + shellQuote(kWorlds + "/house0001") + " --world " +
                 shellQuote(kWorlds + "/house0004") + " --robot " + shellQuote(kVlnce) +
                 " --grid-lambda-d 0.9:1.2:0.1 --grid-lambda-p 0:0.4:0.2 --out " +
                 shellQuote(path("fit.jsonl")));
  ASSERT_EQ(r.status, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      r.output, m,
      std::regex("12 grid points over 2 world\\(s\\); best lambda_d ([0-9.]+), lambda_p "
                 "([0-9.]+): precision ([0-9.]+), recall ([0-9.]+), F1 ([0-9.]+)")))
      << r.output;
  EXPECT_GE(std::stod(m[5]), 0.7);
  EXPECT_EQ(parseJsonLines(readFileText(path("fit.jsonl")), "fit.jsonl").size(), 12u);
}

// The real scenes: one connected graph with Matterport3D-like statistics whose every edge the
// vlnce body executes, and the oracle succeeds on the world built around it.
TEST_F(BuildGraphCli, RealSceneGraphIsConnectedExecutableAndEvaluates) {
  NAVBRIDGE_REQUIRE_SCENES();
  const std::string scene = navbridge::testing::scenesDir() + "/aws_small_house/small_house.glb";
  const auto r = runCommand(buildGraph(scene, path("g.json"), "--up y"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      r.output, m,
      std::regex("1 component\\(s\\); edge length mean ([0-9.]+) m.*degree mean ([0-9.]+)")))
      << r.output;
  EXPECT_GE(std::stod(m[1]), 1.8);
  EXPECT_LE(std::stod(m[1]), 2.6);
  EXPECT_GE(std::stod(m[2]), 3.5);
  EXPECT_LE(std::stod(m[2]), 5.0);

  ASSERT_EQ(
      runCommand(nb() + " worldgen --from-scene " + shellQuote(scene) + " --up y --graph " +
                 shellQuote(path("g.json")) + " --r2r 20 --rxr 10 --out " + shellQuote(path("w")))
          .status,
      0);
  const auto v = runCommand(nb() + " validate --world " + shellQuote(path("w")) + " --robot " +
                            shellQuote(kVlnce) + " --threads 2 --out " + shellQuote(path("v")));
  ASSERT_EQ(v.status, 0) << v.output;
  const auto vs = parseJson(readFileText(path("v/summary.json")), "summary.json");
  const auto& counts = vs.at("robots").at("vlnce").at("edges").at("counts");
  const int total = vs.at("robots").at("vlnce").at("edges").at("total").get<int>();
  EXPECT_EQ(counts.at("free").get<int>() + counts.at("detour").get<int>(), total);

  const auto e = runCommand(nb() + " eval --quiet --world " + shellQuote(path("w")) +
                            " --episode-set val_unseen_r2r --episode-set val_unseen_rxr --agent "
                            "oracle --mode physics --robot " +
                            shellQuote(kVlnce) + " --out " + shellQuote(path("run")));
  ASSERT_EQ(e.status, 0) << e.output;
  const auto summary = parseJson(readFileText(path("run/summary.json")), "summary.json");
  EXPECT_GE(summary.at("continuous").at("success").get<double>(), 0.95);
}

}  // namespace
}  // namespace navbridge
