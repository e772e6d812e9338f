// Runs of many episodes (bridge/run/evaluation.h), in teleport mode on a bundled world: the
// records and summary they write, independence from threads, shards and restarts, merging,
// and the input errors found before any episode runs.

#include "bridge/run/evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>

#include "bridge/run/run_folder.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
namespace fx = navbridge::testing;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kWorld = fx::sourceDir() + "/worlds/house0001";

std::vector<Episode> worldEpisodes() {
  WorldLoadOptions wo;
  wo.load_mesh = false;
  return loadEpisodes(loadWorld(kWorld, wo).episodesPath("val_seen_r2r"));
}

class Evaluation : public fx::TempDirTest {
 protected:
  EvalOptions teleport(const std::string& agent, std::uint64_t seed = 1) const {
    EvalOptions o;
    o.bridge.mode = BridgeMode::kTeleport;
    o.agent = agent;
    o.seed = seed;
    o.threads = 1;
    return o;
  }
  EvalSummary run(const EvalOptions& o, const std::string& name) const {
    return runEvaluation(worlds_, episodes_, o, path(name));
  }
  std::string records(const std::string& name) const {
    return readFileText(path(name) + "/episodes.jsonl");
  }

  std::vector<Episode> episodes_ = worldEpisodes();
  EvalWorlds worlds_ = EvalWorlds::fromWorldDirs({kWorld}, sim::BodySpec{}, false, false);
};

TEST_F(Evaluation, AnOracleRunWritesSortedRecordsAndItsSummary) {
  EvalOptions o = teleport("oracle", 5);
  o.robot_name = "none";
  const EvalSummary s = run(o, "run");
  ASSERT_EQ(s.episodes, static_cast<int>(episodes_.size()));
  EXPECT_DOUBLE_EQ(s.discrete.at("success"), 1.0);
  EXPECT_DOUBLE_EQ(s.continuous.at("success"), 1.0);
  EXPECT_EQ(s.success_disagreements, 0);
  EXPECT_GT(s.outcomes.at("reached"), s.episodes);
  const auto lines = parseJsonLines(records("run"), "episodes.jsonl");
  ASSERT_EQ(lines.size(), episodes_.size());
  for (std::size_t i = 1; i < lines.size(); ++i) {
    EXPECT_LT(lines[i - 1]["instr_id"].get<std::string>(), lines[i]["instr_id"].get<std::string>());
  }
  const Json summary = parseJson(readFileText(path("run/summary.json")), "summary.json");
  EXPECT_EQ(summary["episodes"], s.episodes);
  EXPECT_EQ(summary["mode"], "teleport");
  EXPECT_EQ(summary["agent"], "oracle");
  EXPECT_EQ(summary["robot"], "none");
  EXPECT_EQ(summary["seed"], 5);
  EXPECT_FALSE(summary.contains("noise"));
  EXPECT_EQ(summary["discrete"]["success"], 1.0);
  EXPECT_FALSE(fs::exists(path("run/summary.json.tmp")));
  // The summary read back from the records is the same.
  const EvalSummary again = summarizeRun(path("run/episodes.jsonl"));
  EXPECT_EQ(again.episodes, s.episodes);
  EXPECT_EQ(again.discrete, s.discrete);
  EXPECT_EQ(again.outcomes, s.outcomes);
  EXPECT_EQ(evalSummaryJson(again, o), readFileText(path("run/summary.json")));
}

TEST_F(Evaluation, ThreadsAndShardsDoNotChangeTheRecords) {
  const EvalSummary one = run(teleport("random", 3), "one");
  EvalOptions two = teleport("random", 3);
  two.threads = 2;
  run(two, "two");
  EXPECT_EQ(records("one"), records("two"));
  EvalOptions a = teleport("random", 3);
  a.shard = {0, 2};
  const EvalSummary sa = run(a, "a");
  EvalOptions b = teleport("random", 3);
  b.shard = {1, 2};
  const EvalSummary sb = run(b, "b");
  EXPECT_EQ(sa.episodes + sb.episodes, one.episodes);
  EXPECT_GT(sa.episodes, 0);
  EXPECT_GT(sb.episodes, 0);
  const EvalSummary merged = mergeRuns({path("a"), path("b")}, path("merged"));
  EXPECT_EQ(records("merged"), records("one"));
  EXPECT_EQ(merged.discrete, one.discrete);
  EXPECT_EQ(readFileText(path("merged/summary.json")), readFileText(path("one/summary.json")));
  // A run merged with itself (or an overlapping run of the same settings) is unchanged.
  mergeRuns({path("one"), path("a")}, path("overlap"));
  EXPECT_EQ(records("overlap"), records("one"));
}

TEST_F(Evaluation, AMergedSummaryKeepsTheRulesItsRatesWereCountedWith) {
  EvalOptions whole = teleport("random", 3);
  whole.bridge.stuck.window_actions = 4;
  whole.bridge.stuck.distance_m = 0.3;
  whole.bridge.controller.fall_drop_m = 0.25;
  run(whole, "one");
  EvalOptions a = whole;
  a.shard = {0, 2};
  run(a, "a");
  EvalOptions b = whole;
  b.shard = {1, 2};
  run(b, "b");
  mergeRuns({path("a"), path("b")}, path("merged"));
  const auto rates = [&](const std::string& name) {
    return parseJson(readFileText(path(name + "/summary.json")), name)["episode_rates"];
  };
  const Json merged = rates("merged");
  const Json one = rates("one");
  EXPECT_EQ(merged["fall_rule"], one["fall_rule"]);
  EXPECT_EQ(merged["fall_rule"]["drop_m"], 0.25);
  EXPECT_EQ(merged["stuck_rule"]["window_actions"], 4);
  EXPECT_EQ(merged["stuck_rule"]["distance_m"], 0.3);
  EXPECT_NEAR(merged["stuck_rule"]["angle_deg"].get<double>(), 15.0, 1e-9);
}

TEST_F(Evaluation, AResumedRunEqualsAnUninterruptedOne) {
  run(teleport("random", 8), "full");
  EvalOptions part = teleport("random", 8);
  part.max_episodes = 5;
  EXPECT_EQ(run(part, "resumed").episodes, 5);
  // A kill cut the last line short.
  {
    std::ofstream out(path("resumed/episodes.jsonl"), std::ios::app);
    out << R"({"instr_id": "99_0", "scan": "hou)";
  }
  EvalOptions rest = teleport("random", 8);
  rest.resume = true;
  EXPECT_EQ(run(rest, "resumed").episodes, static_cast<int>(episodes_.size()));
  EXPECT_EQ(records("resumed"), records("full"));
  // Without --resume an existing run is never overwritten.
  const std::string e = fx::inputErrorOf([&] { run(teleport("random", 8), "full"); });
  EXPECT_THAT(e, HasSubstr(path("full/episodes.jsonl") + ": exists already: use --resume"));
}

TEST_F(Evaluation, MergeRefusesDifferentSettingsAndUnfinishedRuns) {
  run(teleport("random", 1), "s1");
  run(teleport("random", 2), "s2");
  run(teleport("oracle", 1), "oracle");
  try {
    mergeRuns({path("s1"), path("s2")}, path("m"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path("s2") + "/summary.json");
    EXPECT_EQ(e.field(), "seed");
  }
  try {
    mergeRuns({path("s1"), path("oracle")}, path("m"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "agent");
  }
  fs::remove(path("s2") + "/summary.json");
  EXPECT_THAT(fx::inputErrorOf([&] {
                mergeRuns({path("s1"), path("s2")}, path("m"));
              }),
              HasSubstr("the run has not finished"));
  EXPECT_THAT(fx::inputErrorOf([&] {
                mergeRuns({path("s1"), path("none")}, path("m"));
              }),
              HasSubstr("not a finished run folder"));
  EXPECT_EQ(fx::inputErrorOf([&] { mergeRuns({}, path("m")); }), "merge: no run folders given");
  EXPECT_FALSE(fs::exists(path("m")));
}

TEST_F(Evaluation, ConflictingOrBrokenRecordsNameTheLine) {
  run(teleport("oracle", 1), "run");
  const std::string text = records("run");
  const std::string first = text.substr(0, text.find('\n'));
  Json changed = parseJson(first, "line 1");
  changed["agent"] = "someone else";
  std::ofstream(path("conflict.jsonl")) << text << changed.dump() << "\n";
  try {
    summarizeRun(path("conflict.jsonl"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path("conflict.jsonl"));
    EXPECT_EQ(e.field(), "line " + std::to_string(episodes_.size() + 1));
    EXPECT_THAT(e.message(), HasSubstr("already in the run with a different record"));
  }
  // The same line twice is one record.
  std::ofstream(path("twice.jsonl")) << text << first << "\n";
  EXPECT_EQ(summarizeRun(path("twice.jsonl")).episodes, static_cast<int>(episodes_.size()));
  std::ofstream(path("junk.jsonl")) << first << "\nnot json\n";
  try {
    summarizeRun(path("junk.jsonl"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "line 2");
  }
}

TEST_F(Evaluation, EpisodesWhoseAgentFailsAreFailuresMeasuredFromTheStart) {
  // The external agent crashes in the first episode and answers a candidate that does not exist
  // in the second; the third runs as the oracle.
  ASSERT_GE(episodes_.size(), 3u);
  const std::string crash = episodes_[0].instr_id;
  const std::string bad_index = episodes_[1].instr_id;
  const std::string agent = "cmd:python3 " + fx::sourceDir() + "/tests/agent/misbehaving_agent.py";
  EvalOptions o = teleport(agent + " crash " + crash);
  o.max_episodes = 3;
  const EvalSummary s = run(o, "crash");
  EXPECT_EQ(s.episodes, 3);
  EXPECT_EQ(s.errored, 1);
  ASSERT_EQ(s.errored_episodes.size(), 1u);
  EXPECT_EQ(s.errored_episodes[0].instr_id, crash);
  EXPECT_THAT(s.errored_episodes[0].message, HasSubstr("exited with status 3"));
  EXPECT_DOUBLE_EQ(s.discrete.at("success"), 2.0 / 3);
  EXPECT_DOUBLE_EQ(s.continuous.at("success"), 2.0 / 3);
  EXPECT_EQ(evalExitStatus(s, false), 1);

  o = teleport(agent + " badindex " + bad_index);
  o.max_episodes = 3;
  const EvalSummary b = run(o, "badindex");
  EXPECT_EQ(b.errored, 1);
  EXPECT_EQ(b.errored_episodes.at(0).instr_id, bad_index);

  const NavGraph& g = worlds_.graphs().scan(episodes_[0].scan);
  for (const auto& [dir, id] : {std::pair<std::string, std::string>{"crash", crash},
                                std::pair<std::string, std::string>{"badindex", bad_index}}) {
    const Episode& e = *std::find_if(episodes_.begin(), episodes_.end(),
                                     [&](const Episode& x) { return x.instr_id == id; });
    const double d_start_goal = g.distance(*g.find(e.path.front()), *g.find(e.path.back()));
    ASSERT_GT(d_start_goal, 0.0);
    bool found = false;
    for (const EpisodeRecord& r : readRecordFile(path(dir + "/episodes.jsonl"))) {
      if (r.instr_id != id) {
        EXPECT_EQ(r.end, EpisodeEnd::kStop) << r.instr_id;
        continue;
      }
      found = true;
      EXPECT_EQ(r.end, EpisodeEnd::kError) << dir;
      EXPECT_FALSE(r.error.empty());
      EXPECT_EQ(r.first_failure, "error");
      EXPECT_EQ(r.discrete_path, std::vector<std::string>{e.path.front()}) << dir;
      EXPECT_EQ(r.discrete.success, 0.0);
      EXPECT_EQ(r.discrete.spl, 0.0);
      EXPECT_EQ(r.discrete.ndtw, 0.0);
      EXPECT_EQ(r.discrete.cls, 0.0);
      EXPECT_DOUBLE_EQ(r.discrete.navigation_error, d_start_goal) << dir;  // not 0
      EXPECT_DOUBLE_EQ(r.discrete.oracle_error, d_start_goal);
      EXPECT_EQ(r.discrete.trajectory_length, 0.0);
      EXPECT_EQ(r.continuous.success, 0.0);
      EXPECT_EQ(r.continuous.ndtw, 0.0);
      EXPECT_DOUBLE_EQ(r.continuous.navigation_error, d_start_goal);
      EXPECT_EQ(r.continuous.trajectory_length, 0.0);
    }
    EXPECT_TRUE(found) << dir;
  }
  // The summary written is the one read back, errored episodes included.
  const Json j = parseJson(readFileText(path("crash/summary.json")), "summary.json");
  EXPECT_EQ(j["errored"]["count"], 1);
  EXPECT_EQ(j["errored"]["first"][0]["instr_id"], crash);
  EXPECT_EQ(evalSummaryJson(summarizeRun(path("crash/episodes.jsonl")),
                            teleport(agent + " crash " + crash)),
            readFileText(path("crash/summary.json")));
}

// Stops at the episode `stop_at` (RunInterrupted from act), else stops at once.
class StoppingAgent : public agent::Agent {
 public:
  StoppingAgent(std::string episode, std::string stop_at)
      : episode_(std::move(episode)), stop_at_(std::move(stop_at)) {}
  std::string name() const override { return "stopping"; }
  void reset(const agent::EpisodeStart&) override {}
  agent::Action act(const agent::Observation&) override {
    if (episode_ == stop_at_) throw RunInterrupted("stop here");
    return agent::Action::Stop();
  }

 private:
  std::string episode_, stop_at_;
};

TEST_F(Evaluation, AgentsMadeByTheCallerAreRecordedUnderTheRunsAgentName) {
  EvalOptions o = teleport("python:Mine");
  o.max_episodes = 3;
  o.make_agent = [](const Episode& e, const agent::GraphView&) {
    return std::make_unique<StoppingAgent>(e.instr_id, "");
  };
  const EvalSummary s = run(o, "made");
  EXPECT_EQ(s.episodes, 3);
  const std::string text = records("made");
  EXPECT_THAT(text, HasSubstr("\"agent\":\"stopping\""));
  EXPECT_THAT(readFileText(path("made") + "/run.json"), HasSubstr("python:Mine"));
}

TEST_F(Evaluation, AStoppedRunKeepsItsRecordsWritesNoSummaryAndResumes) {
  ASSERT_GE(episodes_.size(), 3u);
  EvalOptions o = teleport("python:Mine");
  o.max_episodes = 3;
  const std::string stop_at = episodes_[1].instr_id;
  o.make_agent = [&stop_at](const Episode& e, const agent::GraphView&) {
    return std::make_unique<StoppingAgent>(e.instr_id, stop_at);
  };
  EXPECT_THROW(run(o, "stopped"), RunInterrupted);
  EXPECT_FALSE(fs::exists(path("stopped") + "/summary.json"));
  EXPECT_THAT(records("stopped"), HasSubstr(episodes_[0].instr_id));
  EXPECT_THAT(records("stopped"), Not(HasSubstr(stop_at)));

  // The stop flag: no episode starts.
  const std::atomic<bool> stop{true};
  EvalOptions f = teleport("oracle");
  f.stop = &stop;
  EXPECT_THROW(run(f, "flagged"), RunInterrupted);
  EXPECT_EQ(records("flagged"), "");

  // A resume runs the rest.
  o.resume = true;
  const std::string none;
  o.make_agent = [&none](const Episode& e, const agent::GraphView&) {
    return std::make_unique<StoppingAgent>(e.instr_id, none);
  };
  EXPECT_EQ(run(o, "stopped").episodes, 3);
}

TEST_F(Evaluation, BadInputIsFoundBeforeAnyEpisodeRuns) {
  std::vector<Episode> elsewhere = episodes_;
  elsewhere[0].scan = "no_such_scan";
  EXPECT_THROW(runEvaluation(worlds_, elsewhere, teleport("oracle"), path("a")), InputError);
  EXPECT_FALSE(fs::exists(path("a")));
  EXPECT_THAT(fx::inputErrorOf([&] { run(teleport("smart"), "b"); }), HasSubstr("--agent"));
  EXPECT_FALSE(fs::exists(path("b/episodes.jsonl")));
  EXPECT_EQ(fx::inputErrorOf([&] { worlds_.world("no_such_scan"); }),
            "worlds: unknown scan no_such_scan");
  EXPECT_NO_THROW(worlds_.world("house0001"));
}

TEST_F(Evaluation, AResumeWithOtherSettingsIsRefusedAndTheRecordsKept) {
  EvalOptions first = teleport("oracle", 1);
  first.max_episodes = 4;
  run(first, "run");
  const std::string before = records("run");
  const Json settings = parseJson(readFileText(path("run/run.json")), "run.json");
  EXPECT_EQ(settings["mode"], "teleport");
  EXPECT_EQ(settings["agent"], "oracle");
  EXPECT_EQ(settings["seed"], "1");
  EXPECT_EQ(settings["max_actions"], "30");
  EvalOptions other = teleport("random", 7);
  other.resume = true;
  EXPECT_EQ(fx::inputErrorOf([&] { run(other, "run"); }),
            path("run/run.json") +
                ": agent: the run was started with 'oracle', this resume has 'random': resume "
                "with the run's settings, or use another --out");
  other = teleport("oracle", 1);
  other.resume = true;
  other.bridge.max_actions = 5;
  EXPECT_THAT(fx::inputErrorOf([&] { run(other, "run"); }),
              HasSubstr("max_actions: the run was started with '30', this resume has '5'"));
  other.bridge.max_actions = 30;
  other.shard = {1, 2};
  EXPECT_THAT(fx::inputErrorOf([&] { run(other, "run"); }),
              HasSubstr("shard: the run was started with (none), this resume has '1/2'"));
  EXPECT_EQ(records("run"), before);
  // A folder from before run.json is checked against its summary.json.
  fs::remove(path("run/run.json"));
  other = teleport("oracle", 7);
  other.resume = true;
  EXPECT_THAT(fx::inputErrorOf([&] { run(other, "run"); }),
              HasSubstr(path("run/summary.json") + ": seed: the run was started with '1'"));
  other.seed = 1;
  EXPECT_EQ(run(other, "run").episodes, static_cast<int>(episodes_.size()));
  EXPECT_TRUE(fs::exists(path("run/run.json")));
}

TEST_F(Evaluation, AResumeOfAFileThatIsNoRunFileNamesTheLine) {
  fs::create_directories(path("run"));
  std::ofstream(path("run/episodes.jsonl")) << "{\"scan\": \"house0001\"}\n";
  EvalOptions o = teleport("oracle", 1);
  o.resume = true;
  EXPECT_THAT(
      fx::inputErrorOf([&] { run(o, "run"); }),
      HasSubstr(path("run/episodes.jsonl") + ": line 1: not an episode record of a navbridge run"));
}

TEST_F(Evaluation, ARunIsRefusedWhileAnotherOwnsTheFolder) {
  const RunFolderLock other(path("run"));
  EXPECT_THAT(fx::inputErrorOf([&] { run(teleport("oracle", 1), "run"); }),
              HasSubstr(path("run") + ": the run folder is in use by another navbridge process"));
  EXPECT_FALSE(fs::exists(path("run/episodes.jsonl")));
  EXPECT_THAT(fx::inputErrorOf([&] { mergeRuns({path("none")}, path("run")); }),
              HasSubstr("not a finished run folder"));
}

TEST_F(Evaluation, MergeComparesRunSettingsButTheShard) {
  EvalOptions a = teleport("random", 3);
  a.shard = {0, 2};
  run(a, "a");
  EvalOptions b = teleport("random", 3);
  b.shard = {1, 2};
  b.bridge.max_actions = 4;
  run(b, "b");
  EXPECT_THAT(fx::inputErrorOf([&] {
                mergeRuns({path("a"), path("b")}, path("m"));
              }),
              HasSubstr(path("b/run.json") + ": max_actions: '4' differs from '30'"));
  EXPECT_FALSE(fs::exists(path("m")));
}

TEST_F(Evaluation, GraphsAddedBesideWorldsAreGraphOnlyAndNeverReplaceOne) {
  fs::copy_file(kWorld + "/connectivity.json", path("ZMojNkEp431_connectivity.json"));
  EvalWorlds w = EvalWorlds::fromWorldDirs({kWorld}, sim::BodySpec{}, true, false);
  w.addGraphs(path(""), {"ZMojNkEp431"}, sim::BodySpec{});
  EXPECT_EQ(w.graphs().scanIds(), (std::vector<std::string>{"house0001", "ZMojNkEp431"}));
  EXPECT_NE(w.world("house0001").collision, nullptr);
  EXPECT_EQ(w.world("ZMojNkEp431").collision, nullptr);
  EXPECT_EQ(w.world("ZMojNkEp431").graph, &w.graphs().scan("ZMojNkEp431"));
  EXPECT_EQ(w.graphs().scan("ZMojNkEp431").size(), w.graphs().scan("house0001").size());
  // A graph named like a loaded world is refused, naming its file.
  fs::copy_file(kWorld + "/connectivity.json", path("house0001_connectivity.json"));
  const std::string message =
      fx::inputErrorOf([&] { w.addGraphs(path(""), {"house0001"}, sim::BodySpec{}); });
  EXPECT_THAT(message, HasSubstr("house0001_connectivity.json"));
  EXPECT_THAT(message, HasSubstr("a graph named house0001 is already loaded"));
}

}  // namespace
}  // namespace navbridge::bridge
