// End-to-end tests of `navbridge score` and `navbridge graph-stats`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

const std::string kDemo = navbridge::testing::sourceDir() + "/worlds/demo_scoring";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

class ScoreCli : public navbridge::testing::TempDirTest {
 protected:
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
  }
  std::string score(const std::string& connectivity, const std::string& episodes,
                    const std::string& predictions, const std::string& extra = "") const {
    return nb() + " score --connectivity " + shellQuote(connectivity) + " --episodes " +
           shellQuote(episodes) + " --predictions " + shellQuote(predictions) + " " + extra;
  }
};

TEST_F(ScoreCli, ScoresTheDemoAndWritesPerEpisodeAndSummary) {
  const auto r = runCommand(score(kDemo + "/connectivity", kDemo + "/episodes.json",
                                  kDemo + "/predictions.json",
                                  "--per-episode " + shellQuote(path("per.jsonl")) + " --summary " +
                                      shellQuote(path("summary.json"))));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("success"));
  EXPECT_THAT(r.output, HasSubstr("spl_ref_length"));
  const auto lines = parseJsonLines(readFileText(path("per.jsonl")), "per.jsonl");
  const auto episodes = parseJson(readFileText(kDemo + "/episodes.json"), "episodes.json");
  EXPECT_EQ(lines.size(), 3 * episodes.size());
  double success = 0.0;
  for (const auto& l : lines) {
    // instr_id plus exactly the eleven metric names.
    EXPECT_EQ(l.size(), 12u) << l.dump();
    for (const char* k :
         {"instr_id", "trajectory_length", "navigation_error", "oracle_error", "success",
          "oracle_success", "spl", "spl_ref_length", "ndtw", "sdtw", "cls", "steps"}) {
      EXPECT_TRUE(l.contains(k)) << k;
    }
    success += l["success"].get<double>();
  }
  const Json summary = parseJson(readFileText(path("summary.json")), "summary.json");
  EXPECT_EQ(summary["overall"]["episodes"], lines.size());
  EXPECT_NEAR(summary["overall"]["mean"]["success"].get<double>(),
              success / static_cast<double>(lines.size()), 1e-12);
}

TEST_F(ScoreCli, BadInputExitsWithStatusTwoNamingFileAndField) {
  // A connectivity file with one boolean too few.
  fs::create_directories(path("conn"));
  Json graph = parseJson(readFileText(kDemo + "/connectivity/demo_house_connectivity.json"), "g");
  const auto n = graph.size();
  graph[12]["unobstructed"].erase(graph[12]["unobstructed"].size() - 1);
  write("conn/demo_house_connectivity.json", graph.dump());
  write("conn/scans.txt", "demo_house\n");
  auto r = runCommand(score(path("conn"), kDemo + "/episodes.json", kDemo + "/predictions.json"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("demo_house_connectivity.json: [12].unobstructed: expected " +
                                  std::to_string(n) + " booleans, got " + std::to_string(n - 1)));

  write("empty.json", "");
  r = runCommand(score(kDemo + "/connectivity", kDemo + "/episodes.json", path("empty.json")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("empty.json: empty file"));

  Json preds = parseJson(readFileText(kDemo + "/predictions.json"), "p");
  preds[2]["trajectory"][1][1] = "north";
  write("typed.json", preds.dump());
  r = runCommand(score(kDemo + "/connectivity", kDemo + "/episodes.json", path("typed.json")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output,
              HasSubstr("typed.json: [2].trajectory[1][1]: expected a number, got a string"));

  preds = parseJson(readFileText(kDemo + "/predictions.json"), "p");
  preds[0]["trajectory"][1][0] = "ffffffffffffffffffffffffffffffff";
  write("unknown.json", preds.dump());
  r = runCommand(score(kDemo + "/connectivity", kDemo + "/episodes.json", path("unknown.json")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("unknown.json: [0].trajectory[1][0]: unknown viewpoint ffff"));

  Json eps = parseJson(readFileText(kDemo + "/episodes.json"), "e");
  eps[1]["scan"] = "nowhere";
  write("eps.json", eps.dump());
  r = runCommand(score(kDemo + "/connectivity", path("eps.json"), kDemo + "/predictions.json"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("eps.json: [1].scan: unknown scan nowhere"));

  r = runCommand(score(kDemo + "/connectivity", kDemo + "/episodes.json", path("absent.json")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("absent.json: cannot open file"));

  r = runCommand(nb() + " score --episodes x.json");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--connectivity is required"));
}

TEST_F(ScoreCli, MissingEpisodesListedUnlessAllowed) {
  Json preds = parseJson(readFileText(kDemo + "/predictions.json"), "p");
  const std::string first = preds[0]["instr_id"];
  preds.erase(0);
  write("partial.json", preds.dump());
  auto r =
      runCommand(score(kDemo + "/connectivity", kDemo + "/episodes.json", path("partial.json")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("partial.json: no trajectory for 1 of"));
  EXPECT_THAT(r.output, HasSubstr("(first: " + first + ")"));
  r = runCommand(score(kDemo + "/connectivity", kDemo + "/episodes.json", path("partial.json"),
                       "--allow-missing --summary " + shellQuote(path("s.json"))));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("missing predictions scored as failures: 1"));
  EXPECT_EQ(parseJson(readFileText(path("s.json")), "s")["overall"]["missing"], 1);
}

TEST_F(ScoreCli, CollapseRepeatsChangesStepsNotDistances) {
  auto run = [&](const std::string& extra, const std::string& out) {
    const auto r = runCommand(score(kDemo + "/connectivity", kDemo + "/episodes.json",
                                    kDemo + "/predictions.json",
                                    extra + " --per-episode " + shellQuote(path(out))));
    EXPECT_EQ(r.status, 0) << r.output;
    return parseJsonLines(readFileText(path(out)), out);
  };
  const auto kept = run("", "kept.jsonl");
  const auto collapsed = run("--collapse-repeats", "collapsed.jsonl");
  ASSERT_EQ(kept.size(), collapsed.size());
  for (std::size_t i = 0; i < kept.size(); ++i) {
    EXPECT_EQ(kept[i]["navigation_error"], collapsed[i]["navigation_error"]);
    EXPECT_EQ(kept[i]["trajectory_length"], collapsed[i]["trajectory_length"]);
    // The demo submission records the start twice, like a real one that turns first.
    EXPECT_EQ(kept[i]["steps"].get<int>(), collapsed[i]["steps"].get<int>() + 1);
  }
}

TEST(GraphStatsCli, RealGraphsTotals) {
  NAVBRIDGE_REQUIRE_MP3D();
  const auto r = runCommand(nb() + " graph-stats --total-only --connectivity " +
                            shellQuote(navbridge::testing::mp3dConnectivityDir()));
  ASSERT_EQ(r.status, 0) << r.output;
  // all: 10800 viewpoints, 10567 included, 21468 edges, mean edge 2.269 m.
  EXPECT_THAT(r.output, ::testing::ContainsRegex("all +10800 +10567 +21468 +2\\.269 "));
}

TEST(GraphStatsCli, DemoGraphAndHelp) {
  auto r = runCommand(nb() + " graph-stats --connectivity " + shellQuote(kDemo + "/connectivity"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("demo_house"));
  r = runCommand(nb() + " --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.output, HasSubstr("score"));
  EXPECT_THAT(r.output, HasSubstr("graph-stats"));
  r = runCommand(nb() + " graph-stats --connectivity /nonexistent");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent: connectivity directory not found"));
}

}  // namespace
}  // namespace navbridge
