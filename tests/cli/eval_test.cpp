// End-to-end tests of `navbridge eval`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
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
const std::string kRobots = navbridge::testing::sourceDir() + "/configs/robots";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

class EvalCli : public navbridge::testing::TempDirTest {
 protected:
  std::string demoEval(const std::string& extra) const {
    return nb() + " eval --quiet --connectivity " + shellQuote(kDemo + "/connectivity") +
           " --episodes " + shellQuote(kDemo + "/episodes.json") + " " + extra;
  }
};

TEST_F(EvalCli, TeleportReplayOfShortestPathsReproducesScore) {
  // A submission that follows every reference path exactly.
  const Json episodes = parseJson(readFileText(kDemo + "/episodes.json"), "episodes.json");
  Json sub = Json::array();
  for (const auto& e : episodes) {
    for (std::size_t k = 0; k < e["instructions"].size(); ++k) {
      Json traj = Json::array();
      for (const auto& vp : e["path"]) traj.push_back({vp, 0.0, 0.0});
      sub.push_back(
          {{"instr_id", std::to_string(e["path_id"].get<int>()) + "_" + std::to_string(k)},
           {"trajectory", traj}});
    }
  }
  std::ofstream(path("shortest.json")) << sub.dump();
  auto r =
      runCommand(demoEval("--mode teleport --agent replay:" + shellQuote(path("shortest.json")) +
                          " --out " + shellQuote(path("run"))));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(nb() + " score --connectivity " + shellQuote(kDemo + "/connectivity") +
                 " --episodes " + shellQuote(kDemo + "/episodes.json") + " --predictions " +
                 shellQuote(path("shortest.json")) + " --per-episode " +
                 shellQuote(path("score.jsonl")));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto run = parseJsonLines(readFileText(path("run/episodes.jsonl")), "episodes.jsonl");
  const auto score = parseJsonLines(readFileText(path("score.jsonl")), "score.jsonl");
  ASSERT_EQ(run.size(), score.size());
  for (std::size_t i = 0; i < run.size(); ++i) {
    ASSERT_EQ(run[i]["instr_id"], score[i]["instr_id"]);
    for (const auto& [k, v] : score[i].items()) {
      if (k == "instr_id") continue;
      EXPECT_EQ(run[i]["discrete"][k], v) << run[i]["instr_id"] << " " << k;
    }
    EXPECT_EQ(run[i]["discrete"]["success"], 1.0);
  }
  const Json summary = parseJson(readFileText(path("run/summary.json")), "summary.json");
  EXPECT_EQ(summary["episodes"], run.size());
  EXPECT_EQ(summary["discrete"]["success"], 1.0);
  EXPECT_EQ(summary["continuous"]["success"], 1.0);
}

TEST_F(EvalCli, ResumedRunEqualsUninterruptedRun) {
  auto r = runCommand(
      demoEval("--mode teleport --agent random --seed 3 --out " + shellQuote(path("full"))));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(demoEval("--mode teleport --agent random --seed 3 --max-episodes 5 --out " +
                          shellQuote(path("part"))));
  ASSERT_EQ(r.status, 0) << r.output;
  // Simulate a kill in the middle of writing a line.
  {
    std::ofstream f(path("part/episodes.jsonl"), std::ios::app);
    f << "{\"instr_id\": \"cut";
  }
  r = runCommand(
      demoEval("--mode teleport --agent random --seed 3 --out " + shellQuote(path("part"))));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("exists already: use --resume"));
  r = runCommand(demoEval("--mode teleport --agent random --seed 3 --resume --out " +
                          shellQuote(path("part"))));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readFileText(path("part/episodes.jsonl")), readFileText(path("full/episodes.jsonl")));
  EXPECT_EQ(readFileText(path("part/summary.json")), readFileText(path("full/summary.json")));
}

TEST_F(EvalCli, BadInputStopsBeforeTheRun) {
  auto r = runCommand(demoEval("--mode teleport --agent wizard --out " + shellQuote(path("a"))));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--agent: expected oracle, random, noisy:P, replay:FILE, dagger, "
                                  "cmd:PROGRAM or marval:CHECKPOINT, got wizard"));
  r = runCommand(demoEval("--mode teleport --agent marval:" + shellQuote(path("none.pt")) +
                          " --out " + shellQuote(path("m"))));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("none.pt: MARVAL checkpoint not found"));
  r = runCommand(demoEval("--mode physics --out " + shellQuote(path("b"))));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--robot: required in physics mode"));
  r = runCommand(demoEval("--mode flying --out " + shellQuote(path("c"))));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("expected teleport, kinematic or physics, got flying"));
  r = runCommand(demoEval("--mode kinematic --robot " + shellQuote(kRobots + "/vlnce.yaml") +
                          " --out " + shellQuote(path("d"))));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("this mode needs scene meshes"));
  EXPECT_FALSE(fs::exists(path("a/episodes.jsonl")));
}

// The acceptance runs on bundled worlds: the oracle with the vlnce body succeeds in every mode,
// physics runs are reproducible, and a fetch-sized body succeeds less, with the failed edges
// and their causes in the records.
class BundledWorldEval : public EvalCli {
 protected:
  std::vector<Json> run(const std::string& world, const std::string& mode, const std::string& robot,
                        const std::string& out) {
    const std::string w = navbridge::testing::sourceDir() + "/worlds/" + world;
    const auto r =
        runCommand(nb() + " eval --quiet --world " + shellQuote(w) +
                   " --episode-set val_seen_r2r --agent oracle --mode " + mode + " --robot " +
                   shellQuote(kRobots + "/" + robot + ".yaml") + " --out " + shellQuote(path(out)));
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("discrete"));
    return parseJsonLines(readFileText(path(out + "/episodes.jsonl")), out);
  }
};

TEST_F(BundledWorldEval, OracleVlnceSucceedsInEveryModeAndPhysicsIsReproducible) {
  for (const char* world : {"house_0001", "house_0002"}) {
    for (const char* mode : {"teleport", "kinematic", "physics"}) {
      SCOPED_TRACE(std::string(world) + " " + mode);
      const auto eps = run(world, mode, "vlnce", std::string(world) + "_" + mode);
      ASSERT_EQ(eps.size(), 36u);
      double sr = 0.0;
      std::vector<double> ne;
      for (const auto& e : eps) {
        sr += e["continuous"]["success"].get<double>();
        ne.push_back(e["continuous"]["navigation_error"].get<double>());
        EXPECT_EQ(e["discrete"]["success"], 1.0);
        for (const auto& a : e["actions"]) EXPECT_TRUE(a.contains("outcome"));
        EXPECT_GE(e["trajectory"].size(), 2u);
      }
      std::sort(ne.begin(), ne.end());
      EXPECT_GE(sr / static_cast<double>(eps.size()), std::string(mode) == "teleport" ? 1.0 : 0.98);
      EXPECT_LE(ne[ne.size() / 2], 0.5);
    }
  }
  run("house_0002", "physics", "vlnce", "again");
  EXPECT_EQ(readFileText(path("again/episodes.jsonl")),
            readFileText(path("house_0002_physics/episodes.jsonl")));
}

TEST_F(BundledWorldEval, FetchBodySucceedsLessAndTheFailedEdgesAreNamed) {
  // house_0002 has two storeys: its stairs are too high a step for fetch (0.03 m).
  const auto vlnce = run("house_0002", "physics", "vlnce", "vlnce");
  const auto fetch = run("house_0002", "physics", "fetch", "fetch");
  double sr_vlnce = 0.0;
  double sr_fetch = 0.0;
  int named = 0;
  for (const auto& e : vlnce) sr_vlnce += e["continuous"]["success"].get<double>();
  for (const auto& e : fetch) {
    sr_fetch += e["continuous"]["success"].get<double>();
    for (const auto& a : e["actions"]) {
      if (a["outcome"] == "reached") continue;
      EXPECT_FALSE(a["target"].get<std::string>().empty());
      EXPECT_TRUE(a.contains("blocking_cause") || a.contains("reason")) << a.dump();
      named += a.contains("blocking_cause");
    }
  }
  EXPECT_LT(sr_fetch, sr_vlnce);
  EXPECT_GT(named, 0);
}

}  // namespace
}  // namespace navbridge
