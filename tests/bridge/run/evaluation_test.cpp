// Runs of many episodes (bridge/run/evaluation.h), in teleport mode on a bundled world: the
// records and summary they write, independence from threads, shards and restarts, merging,
// and the input errors found before any episode runs.

#include "bridge/run/evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

const std::string kWorld = fx::sourceDir() + "/worlds/house_0001";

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

TEST_F(Evaluation, BadInputIsFoundBeforeAnyEpisodeRuns) {
  std::vector<Episode> elsewhere = episodes_;
  elsewhere[0].scan = "no_such_scan";
  EXPECT_THROW(runEvaluation(worlds_, elsewhere, teleport("oracle"), path("a")), InputError);
  EXPECT_FALSE(fs::exists(path("a")));
  EXPECT_THAT(fx::inputErrorOf([&] { run(teleport("smart"), "b"); }), HasSubstr("--agent"));
  EXPECT_FALSE(fs::exists(path("b/episodes.jsonl")));
  EXPECT_EQ(fx::inputErrorOf([&] { worlds_.world("no_such_scan"); }),
            "worlds: unknown scan no_such_scan");
  EXPECT_NO_THROW(worlds_.world("house_0001"));
}

}  // namespace
}  // namespace navbridge::bridge
