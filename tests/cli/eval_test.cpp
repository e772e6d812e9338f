// End-to-end tests of `navbridge eval`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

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
using ::testing::Not;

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
  EXPECT_THAT(r.output,
              HasSubstr("--agent: expected oracle, random, walker, noisy:P, replay:FILE, dagger, "
                        "cmd:PROGRAM, oracle-lowlevel[:R], oracle-waypoint[:R] or "
                        "marval:CHECKPOINT, got wizard"));
  // Agents off the graph: their options and their body.
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           // Teleport mode loads the scenes for them too (this demo has none).
           {"--agent oracle-lowlevel --mode teleport --robot " + kRobots + "/vlnce.yaml",
            "--scenes: this mode needs scene meshes"},
           {"--agent oracle-lowlevel --mode teleport",
            "--robot: required for agents of the lowlevel action space"},
           {"--agent oracle --mode teleport --max-moves 0", "--max-moves: must be 1 to 100000"},
           {"--agent oracle --mode teleport --waypoint-max -1", "--waypoint-max: must be"},
           {"--agent oracle --mode teleport --stuck-window 0", "--stuck-window: must be 1"}}) {
    r = runCommand(demoEval(args + " --out " + shellQuote(path("x"))));
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(message)) << args;
  }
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

TEST_F(EvalCli, ErroredEpisodesExitOneAfterWritingEverythingUnlessAllowed) {
  const std::string agent = "cmd:python3 " + navbridge::testing::sourceDir() +
                            "/tests/agent/misbehaving_agent.py crash 100_0 100_2";
  const std::string run = demoEval("--mode teleport --agent " + shellQuote(agent) + " --out ");
  auto r = runCommand(run + shellQuote(path("strict")));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 of 36 episodes errored (scored as failures); each:"));
  EXPECT_THAT(r.output, HasSubstr("  100_0: external agent python3"));
  EXPECT_THAT(r.output, HasSubstr("exited with status 3 at step 0"));
  EXPECT_THAT(r.output, HasSubstr("errored: 2 of 36 episodes"));
  EXPECT_THAT(r.output, HasSubstr("--allow-errors"));
  // Everything was written: the records, sorted, and the summary that counts the failures.
  const Json strict = parseJson(readFileText(path("strict/summary.json")), "summary.json");
  EXPECT_EQ(strict["episodes"], 36);
  EXPECT_EQ(strict["errored"]["count"], 2);
  EXPECT_EQ(strict["errored"]["first"][1]["instr_id"], "100_2");
  EXPECT_DOUBLE_EQ(strict["discrete"]["success"].get<double>(), 34.0 / 36);
  for (const Json& rec :
       parseJsonLines(readFileText(path("strict/episodes.jsonl")), "episodes.jsonl")) {
    if (rec["end"] != "error") continue;
    EXPECT_EQ(rec["discrete"]["success"], 0.0);
    EXPECT_GT(rec["discrete"]["navigation_error"].get<double>(), 0.0);  // from the start
    EXPECT_EQ(rec["continuous"]["navigation_error"], rec["discrete"]["navigation_error"]);
  }

  r = runCommand(run + shellQuote(path("allowed")) + " --allow-errors");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 of 36 episodes errored"));
  EXPECT_THAT(r.output, HasSubstr("--allow-errors: exit status 0"));
  const Json allowed = parseJson(readFileText(path("allowed/summary.json")), "summary.json");
  EXPECT_EQ(allowed["errored"]["count"], 2);
  EXPECT_EQ(allowed["discrete"], strict["discrete"]);

  // A run without errors says nothing of them and exits 0.
  r = runCommand(demoEval("--mode teleport --agent oracle --out " + shellQuote(path("clean"))));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, Not(HasSubstr("episodes errored")));
  EXPECT_THAT(r.output, Not(HasSubstr("errored:")));
  EXPECT_THAT(r.output, HasSubstr("rates and scores: mean over every episode"));
}

std::size_t countLines(const std::string& file) {
  if (!fs::exists(file)) return 0;
  const std::string text = readFileText(file);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST_F(EvalCli, ARunFolderHasOneOwnerAndASecondProcessIsRefusedAtOnce) {
  // A slow external agent: it stops in every episode, after half a second.
  const std::string agent = path("slow_agent.py");
  std::ofstream(agent) << "import json, sys, time\n"
                          "for line in sys.stdin:\n"
                          "    msg = json.loads(line)\n"
                          "    if msg['type'] == 'hello':\n"
                          "        out = {'type': 'hello', 'protocol': 1, 'name': 'slow'}\n"
                          "    elif msg['type'] == 'step':\n"
                          "        time.sleep(0.5)\n"
                          "        out = {'action': 'stop'}\n"
                          "    else:\n"
                          "        continue\n"
                          "    sys.stdout.write(json.dumps(out) + '\\n')\n"
                          "    sys.stdout.flush()\n";
  const std::string run =
      demoEval("--mode teleport --threads 1 --max-episodes 8 --resume --agent " +
               shellQuote("cmd:python3 " + agent) + " --out " + shellQuote(path("run")));
  std::atomic<bool> slow_done{false};
  navbridge::testing::CommandResult slow;
  std::thread t([&] {
    slow = runCommand(run);
    slow_done = true;
  });
  // Once the slow run owns the folder (run.json is written under the lock), the same command
  // is refused at once, without touching the records.
  for (int i = 0; i < 3000 && !fs::exists(path("run/run.json")) && !slow_done; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const auto second = runCommand(run);
  const bool refused_while_running = !slow_done;
  t.join();
  EXPECT_TRUE(refused_while_running) << "the slow run ended first: the test proves nothing";
  EXPECT_EQ(second.status, 2) << second.output;
  EXPECT_THAT(second.output,
              HasSubstr(path("run") + ": the run folder is in use by another navbridge process "
                                      "(pid "));
  ASSERT_EQ(slow.status, 0) << slow.output;
  EXPECT_EQ(countLines(path("run/episodes.jsonl")), 8u) << "records were lost";
  // Once it has ended, the folder is free again; a resume with other settings is refused.
  auto r = runCommand(demoEval("--mode teleport --agent oracle --max-episodes 8 --resume --out " +
                               shellQuote(path("run"))));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("run/run.json") +
                                  ": agent: the run was started with "
                                  "'cmd:python3 " +
                                  agent + "', this resume has 'oracle'"));
  EXPECT_EQ(countLines(path("run/episodes.jsonl")), 8u);
}

TEST_F(EvalCli, ShardsResumedIntoOneFolderAreRefusedAndSeparateFoldersMerge) {
  auto r = runCommand(
      demoEval("--mode teleport --agent random --shard 0/2 --out " + shellQuote(path("a"))));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string a = readFileText(path("a/episodes.jsonl"));
  r = runCommand(demoEval("--mode teleport --agent random --shard 1/2 --resume --out " +
                          shellQuote(path("a"))));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("shard: the run was started with '0/2', this resume has '1/2'"));
  EXPECT_EQ(readFileText(path("a/episodes.jsonl")), a);
  r = runCommand(
      demoEval("--mode teleport --agent random --shard 1/2 --out " + shellQuote(path("b"))));
  ASSERT_EQ(r.status, 0) << r.output;
  // merge --out never replaces what is there.
  fs::create_directories(path("taken"));
  std::ofstream(path("taken/notes.txt")) << "mine";
  const std::string merge =
      nb() + " merge " + shellQuote(path("a")) + " " + shellQuote(path("b")) + " --out ";
  r = runCommand(merge + shellQuote(path("taken")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--out: " + path("taken") + " exists and is not empty"));
  r = runCommand(merge + shellQuote(path("a")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(readFileText(path("a/episodes.jsonl")), a);
  fs::create_directories(path("real"));
  fs::create_symlink(path("real"), path("link"));
  r = runCommand(merge + shellQuote(path("link")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("link") + " is a symbolic link"));
  EXPECT_TRUE(fs::is_empty(path("real")));
  r = runCommand(merge + shellQuote(path("merged")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(countLines(path("merged/episodes.jsonl")),
            countLines(path("a/episodes.jsonl")) + countLines(path("b/episodes.jsonl")));
}

TEST_F(EvalCli, ABadRecordInTheMiddleOrASymlinkedFileStopsAResume) {
  auto r = runCommand(
      demoEval("--mode teleport --agent random --max-episodes 6 --out " + shellQuote(path("run"))));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string good = readFileText(path("run/episodes.jsonl"));
  std::string bad = good;
  bad.insert(bad.find('\n') + 1, "{\"instr_id\": \"broken\"}\n");
  std::ofstream(path("run/episodes.jsonl")) << bad;
  const std::string resume =
      demoEval("--mode teleport --agent random --resume --out " + shellQuote(path("run")));
  r = runCommand(resume);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("run/episodes.jsonl") +
                                  ": line 2: not an episode record of a navbridge run"));
  EXPECT_EQ(readFileText(path("run/episodes.jsonl")), bad);
  // A link in the run folder is never written through.
  fs::rename(path("run/episodes.jsonl"), path("target.jsonl"));
  std::ofstream(path("target.jsonl"), std::ios::trunc) << good;
  fs::create_symlink(path("target.jsonl"), path("run/episodes.jsonl"));
  r = runCommand(resume);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("run/episodes.jsonl") + ": is a symbolic link"));
  EXPECT_EQ(readFileText(path("target.jsonl")), good);
}

TEST_F(EvalCli, AnEpisodeIdInTwoFilesIsRefusedBeforeTheRun) {
  fs::copy_file(kDemo + "/episodes.json", path("sampled.json"));
  const auto r =
      runCommand(demoEval("--mode teleport --episodes " + shellQuote(path("sampled.json")) +
                          " --out " + shellQuote(path("run"))));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("sampled.json") + ": instr_id "));
  EXPECT_THAT(r.output, HasSubstr("is also in " + kDemo + "/episodes.json"));
  EXPECT_FALSE(fs::exists(path("run")));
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
  for (const char* world : {"house0001", "house0002"}) {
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
  run("house0002", "physics", "vlnce", "again");
  EXPECT_EQ(readFileText(path("again/episodes.jsonl")),
            readFileText(path("house0002_physics/episodes.jsonl")));
}

TEST_F(BundledWorldEval, FetchBodySucceedsLessAndTheFailedEdgesAreNamed) {
  // house0002 has two storeys: its stairs are too high a step for fetch (0.03 m).
  const auto vlnce = run("house0002", "physics", "vlnce", "vlnce");
  const auto fetch = run("house0002", "physics", "fetch", "fetch");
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
