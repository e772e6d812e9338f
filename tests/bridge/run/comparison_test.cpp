// The comparison of two runs (bridge/run/comparison.h) on run folders written here: the means
// are summary.json's, the difference is B − A, its interval resamples paths (not instructions)
// and is paired, errored episodes count as failures, and runs that differ in more than the mode
// are refused naming what differs.

#include "bridge/run/comparison.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "bridge/episode/record.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/run_folder.h"
#include "bridge/run/summary.h"
#include "sim/core/json_input.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
namespace fx = navbridge::testing;
using ::testing::HasSubstr;

// An episode of the runs written here: path `path` (its instructions share the reference path).
struct Ep {
  int path = 0;
  int instr = 0;
  double success = 0.0;
  int contacts = 0;
  bool errored = false;
};

class Comparison : public fx::TempDirTest {
 protected:
  // A finished run folder of `episodes` in `mode`, as runEvaluation leaves one: episodes.jsonl,
  // summary.json and run.json. `edit` changes the options before they are written.
  std::string run(const std::string& name, BridgeMode mode, const std::vector<Ep>& episodes,
                  const std::function<void(EvalOptions&)>& edit = {}) const {
    const std::string dir = path(name);
    fs::create_directories(dir);
    std::map<std::string, std::string> lines;
    for (const Ep& e : episodes) {
      EpisodeRecord r;
      r.instr_id = std::to_string(e.path) + "_" + std::to_string(e.instr);
      r.scan = "house";
      r.mode = mode;
      r.agent = "oracle";
      r.reference_path = {"n" + std::to_string(e.path), "goal"};
      r.discrete.success = r.continuous.success = e.success;
      r.continuous.spl = e.success;
      r.continuous.navigation_error = e.success > 0.5 ? 1.0 : 5.0;
      r.continuous.trajectory_length = 10.0;
      r.continuous.oracle_success = e.success;
      r.continuous.sdtw = e.success;
      r.contacts = r.continuous.collisions = e.contacts;
      if (e.errored) {
        r.end = EpisodeEnd::kError;
        r.error = "the agent failed";
        r.first_failure = "error";
        scoreAsFailure(r);
      }
      lines[r.instr_id] = recordToJson(r);
    }
    const std::string jsonl = dir + "/episodes.jsonl";
    writeSortedRecords(jsonl, lines);
    EvalOptions o;
    o.bridge.mode = mode;
    o.agent = "oracle";
    o.robot_name = "fetch";
    o.inputs["worlds"] = "/worlds/house";
    if (edit) edit(o);
    writeSummary(dir, summarizeRun(jsonl), o);
    writeRunSettings(dir, runSettings(o));
    return dir;
  }
};

// Two paths of `n` instructions each; in B every instruction of path 1 fails, in A none does.
std::vector<Ep> twoPaths(int n, bool path1_fails) {
  std::vector<Ep> out;
  for (int p = 0; p < 2; ++p) {
    for (int k = 0; k < n; ++k) out.push_back({p, k, p == 1 && path1_fails ? 0.0 : 1.0, 0});
  }
  return out;
}

TEST_F(Comparison, TheMeansAreTheSummariesAndTheDifferenceIsBMinusA) {
  std::vector<Ep> b = twoPaths(3, true);
  b[0].contacts = 2;  // one collision in B
  const std::string ra = run("a", BridgeMode::kTeleport, twoPaths(3, false));
  const std::string rb = run("b", BridgeMode::kPhysics, b);
  const RunComparison c = compareRuns(ra, rb, 200, 5);
  EXPECT_EQ(c.a.mode, "teleport");
  EXPECT_EQ(c.b.mode, "physics");
  EXPECT_EQ(comparedModeName(c.a.mode), "teleport (flash)");
  EXPECT_EQ(c.paths, 2);
  EXPECT_EQ(c.differing, std::vector<std::string>{"mode"});
  const Json sa = parseJson(readFileText(ra + "/summary.json"), "a");
  const Json sb = parseJson(readFileText(rb + "/summary.json"), "b");
  std::vector<std::string> names;
  for (const ComparisonRow& r : c.rows) {
    names.push_back(r.name);
    ASSERT_TRUE(r.recorded) << r.name;
    EXPECT_EQ(r.a, sa[r.family][r.key].get<double>()) << r.name;
    EXPECT_EQ(r.b, sb[r.family][r.key].get<double>()) << r.name;
    EXPECT_EQ(r.diff, r.b - r.a) << r.name;
    EXPECT_LE(r.lo, r.diff) << r.name;
    EXPECT_GE(r.hi, r.diff) << r.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"SR", "SPL", "NE (m)", "TL (m)", "nDTW", "SDTW", "OSR",
                                             "fall rate", "stuck rate", "collision rate",
                                             "collisions / episode"}));
  EXPECT_DOUBLE_EQ(c.rows[0].diff, -0.5);
  EXPECT_DOUBLE_EQ(c.rows[9].b, 1.0 / 6.0);  // collision rate: 1 of 6 episodes

  const Json j = parseJson(comparisonJson(c), "comparison.json");
  EXPECT_EQ(j["run_a"]["label"], "teleport (flash)");
  EXPECT_EQ(j["paths"], 2);
  EXPECT_EQ(j["metrics"][0]["summary_key"], "continuous.success");
  EXPECT_EQ(j["metrics"][0]["difference"].get<double>(), c.rows[0].diff);
}

TEST_F(Comparison, TheIntervalResamplesPathsWithAllTheirInstructions) {
  // Path 1's ten instructions all fail in B. Drawn by path, a draw holds path 1 twice, once or
  // not at all: SR differences of -1, -0.5 and 0, and the interval reaches both ends. Drawn by
  // instruction, 20 of them, the differences would stay near -0.5 (within about ±0.25).
  const RunComparison c = compareRuns(run("a", BridgeMode::kTeleport, twoPaths(10, false)),
                                      run("b", BridgeMode::kPhysics, twoPaths(10, true)));
  EXPECT_DOUBLE_EQ(c.rows[0].diff, -0.5);
  EXPECT_DOUBLE_EQ(c.rows[0].lo, -1.0);
  EXPECT_DOUBLE_EQ(c.rows[0].hi, 0.0);
}

TEST_F(Comparison, TheIntervalIsPaired) {
  // Path 1's instructions collide 4 times in A, path 0's none; B has one collision more in
  // every episode. Paired (one draw of paths for both runs), every draw's difference is 1;
  // drawn apart, it would range from -3 to 5.
  std::vector<Ep> a = twoPaths(4, false);
  for (Ep& e : a) e.contacts = e.path == 1 ? 4 : 0;
  std::vector<Ep> b = a;
  for (Ep& e : b) ++e.contacts;
  const RunComparison c =
      compareRuns(run("a", BridgeMode::kTeleport, a), run("b", BridgeMode::kPhysics, b));
  const ComparisonRow& collisions = c.rows.back();
  ASSERT_EQ(collisions.name, "collisions / episode");
  EXPECT_DOUBLE_EQ(collisions.diff, 1.0);
  EXPECT_DOUBLE_EQ(collisions.lo, 1.0);
  EXPECT_DOUBLE_EQ(collisions.hi, 1.0);
  // The same episodes in both: every draw's difference is 0, for every metric.
  const RunComparison same =
      compareRuns(run("c", BridgeMode::kTeleport, a), run("d", BridgeMode::kPhysics, a));
  for (const ComparisonRow& r : same.rows) {
    EXPECT_EQ(r.lo, 0.0) << r.name;
    EXPECT_EQ(r.hi, 0.0) << r.name;
  }
}

TEST_F(Comparison, AnErroredEpisodeIsAFailureInTheDenominator) {
  std::vector<Ep> b = twoPaths(2, false);
  b[3].errored = true;  // succeeded up to its error: still a failure
  const RunComparison c = compareRuns(run("a", BridgeMode::kTeleport, twoPaths(2, false)),
                                      run("b", BridgeMode::kPhysics, b));
  EXPECT_EQ(c.b.errored, 1);
  EXPECT_DOUBLE_EQ(c.rows[0].b, 0.75);
  EXPECT_EQ(c.rows[0].b_episodes, 4);
  EXPECT_EQ(c.rows[7].b_episodes, 4);  // fall rate: over every episode
}

TEST_F(Comparison, RunsThatDifferInMoreThanTheModeAreRefusedNamingTheDifference) {
  const std::string a = run("a", BridgeMode::kTeleport, twoPaths(2, false));
  // Other episodes: one missing.
  std::vector<Ep> fewer = twoPaths(2, false);
  fewer.pop_back();
  EXPECT_THAT(fx::inputErrorOf([&] { compareRuns(a, run("fewer", BridgeMode::kPhysics, fewer)); }),
              HasSubstr(path("fewer") + "/episodes.jsonl: instr_id 1_1: missing here, but in " + a +
                        "/episodes.jsonl (4 episodes there, 3 here)"));
  std::vector<Ep> more = twoPaths(2, false);
  more.push_back({2, 0, 1.0, 0});
  EXPECT_THAT(fx::inputErrorOf([&] { compareRuns(a, run("more", BridgeMode::kPhysics, more)); }),
              HasSubstr("instr_id 2_0: not in " + a + "/episodes.jsonl"));
  // Settings: the body, the seed, the worlds, the episode files.
  const auto refused = [&](const std::string& name, const std::function<void(EvalOptions&)>& f) {
    return fx::inputErrorOf(
        [&] { compareRuns(a, run(name, BridgeMode::kPhysics, twoPaths(2, false), f)); });
  };
  EXPECT_THAT(refused("robot", [](EvalOptions& o) { o.robot_name = "locobot"; }),
              HasSubstr("summary.json: robot: \"locobot\" here, \"fetch\" in " + a));
  EXPECT_THAT(refused("seed", [](EvalOptions& o) { o.seed = 2; }),
              HasSubstr("summary.json: seed: 2 here, 1 in"));
  EXPECT_THAT(refused("world", [](EvalOptions& o) { o.inputs["worlds"] = "/worlds/other"; }),
              HasSubstr("run.json: worlds: '/worlds/other' here, '/worlds/house' in " + a +
                        "/run.json: only the mode (and the controller file) may differ"));
  EXPECT_THAT(refused("files", [](EvalOptions& o) { o.inputs["episodes"] = "/e.json"; }),
              HasSubstr("run.json: episodes: '/e.json' here, (none) in"));
  // The mode and the controller file may differ.
  const RunComparison c =
      compareRuns(a, run("ctl", BridgeMode::kPhysics, twoPaths(2, false),
                         [](EvalOptions& o) { o.inputs["controller"] = "/c.yaml"; }));
  EXPECT_EQ(c.differing, (std::vector<std::string>{"mode", "controller"}));
}

TEST_F(Comparison, UnfinishedRunsAreRefused) {
  const std::string a = run("a", BridgeMode::kTeleport, twoPaths(2, false));
  const std::string b = run("b", BridgeMode::kPhysics, twoPaths(2, false));
  // A resume in progress: more records than the summary of the earlier pass.
  {
    std::ofstream out(b + "/episodes.jsonl", std::ios::app);
    EpisodeRecord r;
    r.instr_id = "9_0";
    r.scan = "house";
    out << recordToJson(r) << "\n";
  }
  EXPECT_THAT(fx::inputErrorOf([&] { compareRuns(a, b); }),
              HasSubstr(b + "/summary.json: episodes: 4, but " + b +
                        "/episodes.jsonl holds 5 records: the run is unfinished"));
  fs::remove(b + "/summary.json");
  EXPECT_THAT(fx::inputErrorOf([&] { compareRuns(a, b); }),
              HasSubstr(b + "/summary.json: missing: the run has not finished"));
  // A summary that is not of these records.
  const std::string c = run("c", BridgeMode::kPhysics, twoPaths(2, false));
  Json s = parseJson(readFileText(c + "/summary.json"), "summary.json");
  s["continuous"]["success"] = 0.5;
  std::ofstream(c + "/summary.json", std::ios::trunc) << s.dump(2);
  EXPECT_THAT(fx::inputErrorOf([&] { compareRuns(a, c); }),
              HasSubstr(c + "/summary.json: continuous.success: 0.5, but the records of"));
}

TEST_F(Comparison, RatesOfASummaryWithoutThemAreNotRecorded) {
  const std::string a = run("a", BridgeMode::kTeleport, twoPaths(2, false));
  const std::string b = run("b", BridgeMode::kPhysics, twoPaths(2, false));
  Json s = parseJson(readFileText(b + "/summary.json"), "summary.json");
  s.erase("episode_rates");  // a run from before they were recorded
  std::ofstream(b + "/summary.json", std::ios::trunc) << s.dump(2);
  const RunComparison c = compareRuns(a, b);
  for (const ComparisonRow& r : c.rows) {
    EXPECT_EQ(r.recorded, r.family != "episode_rates") << r.name;
    if (!r.recorded) {  // A's own rate stays; B's, the difference and the interval are none
      EXPECT_EQ(r.a, 0.0) << r.name;
      EXPECT_TRUE(std::isnan(r.b) && std::isnan(r.diff) && std::isnan(r.lo)) << r.name;
    }
  }
  const Json j = parseJson(comparisonJson(c), "comparison.json");
  EXPECT_EQ(j["metrics"][7]["a"], 0.0);
  EXPECT_TRUE(j["metrics"][7]["b"].is_null());
  EXPECT_TRUE(j["metrics"][7]["difference"].is_null());
  EXPECT_FALSE(j["metrics"][7]["recorded"].get<bool>());
}

}  // namespace
}  // namespace navbridge::bridge
