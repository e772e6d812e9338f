// External agents over JSON lines (agent/external_agent.h): the example oracle reaches the
// built-in oracle's success rate; crashing, hanging and garbage-answering agents fail their
// episodes with the reason, are restarted, and the run goes on.

#include "agent/external_agent.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <thread>
#include <tuple>

#include "agent/directions.h"
#include "bridge/episode/observations.h"
#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/nav_graph_view.h"
#include "bridge/world/world.h"
#include "sim/core/base64.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::agent {
namespace {

using ::testing::HasSubstr;
namespace fx = navbridge::testing;

const std::string kWorld = fx::sourceDir() + "/worlds/house0001";
const std::string kOracleExample = fx::sourceDir() + "/docs/examples/oracle_agent.py";
const std::string kRandomExample = fx::sourceDir() + "/docs/examples/random_agent.py";
const std::string kMisbehaving = fx::sourceDir() + "/tests/agent/misbehaving_agent.py";

std::vector<bridge::Episode> episodes() {
  bridge::WorldLoadOptions wo;
  wo.load_mesh = false;
  return bridge::loadEpisodes(bridge::loadWorld(kWorld, wo).episodesPath("val_seen_r2r"));
}

std::map<std::string, Json> records(const std::string& run_dir) {
  std::map<std::string, Json> out;
  for (const auto& j : parseJsonLines(readFileText(run_dir + "/episodes.jsonl"), "episodes.jsonl"))
    out[j.at("instr_id").get<std::string>()] = j;
  return out;
}

class ExternalAgentTest : public fx::TempDirTest {
 protected:
  bridge::EvalSummary run(const std::string& agent, const std::string& name, int max = -1) {
    bridge::EvalOptions o;
    o.bridge.mode = bridge::BridgeMode::kTeleport;
    o.agent = agent;
    o.max_episodes = max;
    return bridge::runEvaluation(worlds_, episodes_, o, path(name));
  }
  std::vector<bridge::Episode> episodes_ = episodes();
  bridge::EvalWorlds worlds_ =
      bridge::EvalWorlds::fromWorldDirs({kWorld}, sim::BodySpec{}, false, false);
};

TEST(SplitCommandLine, SplitsOnRunsOfSpacesWithoutQuoting) {
  EXPECT_EQ(splitCommandLine("  python3  a.py --x 1 "),
            (std::vector<std::string>{"python3", "a.py", "--x", "1"}));
  EXPECT_EQ(splitCommandLine("'a b'"), (std::vector<std::string>{"'a", "b'"}));
  EXPECT_TRUE(splitCommandLine("   ").empty());
}

TEST_F(ExternalAgentTest, TheExampleOracleReachesTheOraclesSuccessRate) {
  const auto oracle = run("oracle", "oracle");
  const auto external = run("cmd:python3 " + kOracleExample, "external");
  ASSERT_EQ(external.episodes, static_cast<int>(episodes_.size()));
  EXPECT_EQ(external.discrete.at("success"), oracle.discrete.at("success"));
  EXPECT_EQ(external.discrete.at("success"), 1.0);
  EXPECT_EQ(external.discrete.at("ndtw"), oracle.discrete.at("ndtw"));
  EXPECT_EQ(external.outcomes.count("episode-error"), 0u);
  // The same paths, episode by episode.
  auto a = records(path("oracle"));
  auto b = records(path("external"));
  for (const auto& [id, r] : a) {
    EXPECT_EQ(b.at(id).at("discrete_path"), r.at("discrete_path")) << id;
    EXPECT_EQ(b.at(id).at("agent"), "cmd:python3");
  }
}

TEST_F(ExternalAgentTest, TheRandomExampleIsReproducible) {
  run("cmd:python3 " + kRandomExample, "r1", 8);
  run("cmd:python3 " + kRandomExample, "r2", 8);
  EXPECT_EQ(readFileText(path("r1/episodes.jsonl")), readFileText(path("r2/episodes.jsonl")));
  for (const auto& [id, r] : records(path("r1"))) EXPECT_EQ(r.at("end"), "stop") << id;
}

TEST_F(ExternalAgentTest, OneProcessServesEveryEpisode) {
  auto pool = std::make_shared<AgentProcessPool>(
      ExternalAgentOptions{{"python3", kOracleExample}, 30.0, 30.0});
  bridge::EmbodiedWorld w = worlds_.world(episodes_.front().scan);
  bridge::BridgeConfig cfg;
  cfg.mode = bridge::BridgeMode::kTeleport;
  bridge::EpisodeRunner runner(w, cfg);
  for (std::size_t i = 0; i < 6; ++i) {
    ExternalAgent a(pool, episodes_[i].path);
    EXPECT_EQ(runner.run(episodes_[i], a, 1).discrete.success, 1.0);
  }
  EXPECT_EQ(pool->started(), 1);
}

TEST_F(ExternalAgentTest, WorkerThreadsShareThePoolWithOneProcessEach) {
  auto pool = std::make_shared<AgentProcessPool>(
      ExternalAgentOptions{{"python3", kOracleExample}, 30.0, 30.0});
  const bridge::EmbodiedWorld& w = worlds_.world(episodes_.front().scan);
  bridge::BridgeConfig cfg;
  cfg.mode = bridge::BridgeMode::kTeleport;
  std::vector<double> success(episodes_.size(), -1.0);
  auto worker = [&](std::size_t first) {
    bridge::EpisodeRunner runner(w, cfg);
    for (std::size_t i = first; i < episodes_.size(); i += 2) {
      ExternalAgent a(pool, episodes_[i].path);
      success[i] = runner.run(episodes_[i], a, 1).discrete.success;
    }
  };
  std::thread t0(worker, 0);
  std::thread t1(worker, 1);
  t0.join();
  t1.join();
  for (double s : success) EXPECT_EQ(s, 1.0);
  EXPECT_GE(pool->started(), 1);
  EXPECT_LE(pool->started(), 2);
}

struct Misbehaviour {
  const char* mode;
  const char* reason;           // part of the recorded error
  const char* step = "step 0";  // the step the error names
};

class Misbehaving : public ExternalAgentTest, public ::testing::WithParamInterface<Misbehaviour> {};

TEST_P(Misbehaving, FailsItsEpisodesWithTheReasonAndTheRunGoesOn) {
  // Episodes 2 and 5 go wrong; the others are played like the oracle, by restarted processes.
  const std::string bad1 = episodes_[2].instr_id;
  const std::string bad2 = episodes_[5].instr_id;
  const auto s = run(std::string("cmd@1:python3 ") + kMisbehaving + " " + GetParam().mode + " " +
                         bad1 + " " + bad2,
                     "run", 8);
  EXPECT_EQ(s.episodes, 8);
  const auto recs = records(path("run"));
  ASSERT_EQ(recs.size(), 8u);
  for (const auto& [id, r] : recs) {
    if (id == bad1 || id == bad2) {
      EXPECT_EQ(r.at("end"), "error") << id;
      EXPECT_THAT(r.at("error").get<std::string>(), HasSubstr(GetParam().reason)) << id;
      EXPECT_THAT(r.at("error").get<std::string>(), HasSubstr(GetParam().step)) << id;
    } else {
      EXPECT_EQ(r.at("end"), "stop") << id << ": " << r.at("error");
      EXPECT_EQ(r.at("discrete").at("success"), 1.0) << id;
    }
  }
  EXPECT_EQ(s.outcomes.at("episode-error"), 2);
}

INSTANTIATE_TEST_SUITE_P(
    Modes, Misbehaving,
    ::testing::Values(Misbehaviour{"crash", "exited with status 3"},
                      Misbehaviour{"hang", "did not answer within 1 s (timeout)"},
                      Misbehaviour{"garbage", "garbage (not JSON): this is not json"},
                      Misbehaviour{"badindex", "candidate 999 of"},
                      // The reason goes into a JSON record: invalid bytes are escaped, and a
                      // long reply is cut between characters.
                      Misbehaviour{"badutf8", "garbage (not JSON): \\xFF\\xFE not utf-8"},
                      Misbehaviour{"longutf8", "garbage (not JSON): x\u00e9\u00e9"},
                      Misbehaviour{"extra",
                                   "wrote output nobody asked for before step 1 "
                                   "(protocol out of sync): {\"action\"",
                                   "step 1"},
                      Misbehaviour{"wrongstep", "a reply for step 7 (protocol out of sync)"}),
    [](const auto& param_info) { return std::string(param_info.param.mode); });

TEST_F(ExternalAgentTest, InvalidUtf8RepliesFailTheirEpisodesWithTwoThreads) {
  // Two workers: an exception escaping a worker thread would abort the process.
  bridge::EvalOptions o;
  o.bridge.mode = bridge::BridgeMode::kTeleport;
  o.agent = "cmd@5:python3 " + kMisbehaving + " badutf8 " + episodes_[1].instr_id + " " +
            episodes_[2].instr_id;
  o.max_episodes = 6;
  o.threads = 2;
  const auto s = bridge::runEvaluation(worlds_, episodes_, o, path("run"));
  EXPECT_EQ(s.episodes, 6);
  EXPECT_EQ(s.outcomes.at("episode-error"), 2);
  const Json rec = records(path("run")).at(episodes_[1].instr_id);
  EXPECT_THAT(rec.at("error").get<std::string>(), HasSubstr("\\xFF\\xFE"));
}

bool processGone(int pid) {
  if (::kill(pid, 0) != 0) return true;
  // A killed helper that no one has reaped yet is a zombie: gone too.
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto paren = text.rfind(')');
  return paren != std::string::npos && paren + 2 < text.size() && text[paren + 2] == 'Z';
}

TEST_F(ExternalAgentTest, WhatTheAgentForksEndsWithTheRun) {
  const std::string pids = path("helpers.txt");
  run("cmd:python3 " + kMisbehaving + " fork " + pids, "run", 3);
  std::ifstream in(pids);
  int pid = 0;
  int helpers = 0;
  while (in >> pid) {
    ++helpers;
    // The kill is sent before the run returns; give the kernel a moment to deliver it.
    for (int i = 0; i < 200 && !processGone(pid); ++i) ::usleep(10000);
    EXPECT_TRUE(processGone(pid)) << "helper " << pid << " outlived the run";
  }
  EXPECT_GE(helpers, 1);
}

TEST_F(ExternalAgentTest, Protocol2StepsSayWhatBecameOfTheLastActionAndVersion1StaysAsItWas) {
  const bridge::EvalWorlds kinematic =
      bridge::EvalWorlds::fromWorldDirs({kWorld}, sim::BodySpec{}, true, false);
  bridge::EvalOptions o;
  o.bridge.mode = bridge::BridgeMode::kKinematic;
  o.max_episodes = 3;
  o.threads = 1;
  const std::string v2 = path("v2.jsonl");
  o.agent = "cmd:python3 " + kMisbehaving + " log " + v2;
  bridge::runEvaluation(kinematic, episodes_, o, path("run2"));
  const auto messages = parseJsonLines(readFileText(v2), v2);
  ASSERT_GT(messages.size(), 3u);
  int with_last = 0;
  for (std::size_t i = 0; i < messages.size(); ++i) {
    const Json& m = messages[i];
    if (m["step"] == 0) {
      EXPECT_FALSE(m.contains("last")) << m.dump();
      continue;
    }
    ASSERT_TRUE(m.contains("last")) << m.dump();
    ++with_last;
    const Json& last = m["last"];
    // The oracle's moves all arrive: where it went is where it stands now.
    EXPECT_EQ(last["outcome"], "reached");
    EXPECT_EQ(last["reason"], "");
    EXPECT_EQ(last["target"], m["viewpoint"]);
    EXPECT_EQ(last["off_graph"], false);
    ASSERT_EQ(last["pose"].size(), 4u);
    EXPECT_NEAR(last["pose"][3].get<double>(), m["heading"].get<double>(), 1e-9);
  }
  EXPECT_GT(with_last, 0);
  // Without a profile that lets the agent see it, no believed pose.
  for (const Json& m : messages) {
    if (m.contains("last")) {
      EXPECT_FALSE(m["last"].contains("believed")) << m.dump();
    }
  }
  // An agent that answers the hello with protocol 1 gets the messages of protocol 1.
  const std::string v1 = path("v1.jsonl");
  o.agent = "cmd:python3 " + kMisbehaving + " log " + v1 + " 1";
  const auto s = bridge::runEvaluation(kinematic, episodes_, o, path("run1"));
  EXPECT_EQ(s.episodes, 3);
  for (const Json& m : parseJsonLines(readFileText(v1), v1)) EXPECT_FALSE(m.contains("last"));
}

TEST_F(ExternalAgentTest, AProgramThatCannotStartFailsEveryEpisode) {
  const auto s = run("cmd:/nonexistent/agent --flag", "missing", 3);
  EXPECT_EQ(s.episodes, 3);
  for (const auto& [id, r] : records(path("missing"))) {
    EXPECT_EQ(r.at("end"), "error");
    EXPECT_THAT(r.at("error").get<std::string>(),
                HasSubstr("cannot start /nonexistent/agent: No such file or directory"));
  }
}

Observation observationWithViews(int size) {
  Observation obs;
  obs.step = 1;
  obs.viewpoint_id = "here";
  obs.heading_rad = 0.5;
  obs.features_source = "rendered";
  obs.off_graph = true;
  obs.views.resize(36);
  for (int v = 0; v < 36; ++v) {
    obs.views[static_cast<std::size_t>(v)].view_index = v;
    for (int d = 0; d < size; ++d)
      obs.views[static_cast<std::size_t>(v)].feature.push_back(static_cast<float>(v) +
                                                               0.25f * static_cast<float>(d));
  }
  Candidate c;
  c.viewpoint_id = "there";
  c.rel_heading_rad = -0.25;
  c.distance_m = 2.0;
  c.feature.assign(static_cast<std::size_t>(size), -1.5f);
  obs.candidates = {c};
  ActionFeedback last;
  last.target = "here";
  last.outcome = "reached";
  obs.last = last;
  return obs;
}

TEST(StepMessage, Version3CarriesTheViewsAndCandidateFeaturesAsLittleEndianFloat32) {
  const Observation obs = observationWithViews(5);
  const Json m = parseJson(stepMessage(obs, "ep_0", {"start"}, 3, AgentRequests{true}), "step");
  EXPECT_EQ(m.at("off_graph"), true);
  const Json& f = m.at("features");
  EXPECT_EQ(f.at("source"), "rendered");
  EXPECT_EQ(f.at("size"), 5);
  const auto views = float32FromBase64(f.at("views").get<std::string>());
  ASSERT_TRUE(views.has_value());
  ASSERT_EQ(views->size(), 36u * 5u);
  // Row v is view v: row-major (36, size).
  for (std::size_t v = 0; v < 36; ++v)
    for (std::size_t d = 0; d < 5; ++d)
      EXPECT_EQ((*views)[v * 5 + d], obs.views[v].feature[d]) << v << "," << d;
  const auto cand = float32FromBase64(m.at("candidates")[0].at("feature").get<std::string>());
  ASSERT_TRUE(cand.has_value());
  EXPECT_EQ(*cand, obs.candidates[0].feature);
}

TEST(StepMessage, OlderVersionsAndAgentsThatDidNotAskGetNoFeatures) {
  const Observation obs = observationWithViews(3);
  const Json v3 = parseJson(stepMessage(obs, "ep_0", {}, 3, AgentRequests{false}), "v3");
  EXPECT_FALSE(v3.contains("features"));
  EXPECT_FALSE(v3.at("candidates")[0].contains("feature"));
  EXPECT_EQ(v3.at("off_graph"), true);
  for (int version : {1, 2}) {
    // Even when asked (only a version-3 hello can ask): exactly the old message.
    const Json m = parseJson(stepMessage(obs, "ep_0", {}, version, AgentRequests{true}), "old");
    EXPECT_FALSE(m.contains("features")) << version;
    EXPECT_FALSE(m.contains("off_graph")) << version;
    EXPECT_FALSE(m.at("candidates")[0].contains("feature")) << version;
    EXPECT_EQ(m.contains("last"), version >= 2);
    std::set<std::string> keys;
    for (const auto& [k, v] : m.items()) keys.insert(k);
    std::set<std::string> expected = {"type",    "episode",   "step",       "viewpoint",
                                      "heading", "elevation", "candidates", "history"};
    if (version >= 2) expected.insert("last");
    EXPECT_EQ(keys, expected) << version;
  }
}

TEST_F(ExternalAgentTest, TheBelievedPoseIsSentOnlyWhenTheNoiseProfileSaysSoAndNotBeforeVersion3) {
  const bridge::EvalWorlds kinematic =
      bridge::EvalWorlds::fromWorldDirs({kWorld}, sim::BodySpec{}, true, false);
  bridge::EvalOptions o;
  o.bridge.mode = bridge::BridgeMode::kKinematic;
  o.bridge.noise.name = "localisation";
  o.bridge.noise.localisation = 1.0;
  o.bridge.noise.localisation_position_sigma_m = 0.2;
  o.bridge.noise.localisation_yaw_sigma_rad = 0.1;
  o.max_episodes = 2;
  o.threads = 1;
  // Each run: (protocol, the profile's agent_sees_belief) -> whether `believed` is sent.
  int n = 0;
  for (const auto& [version, sees, sent] : std::vector<std::tuple<int, bool, bool>>{
           {3, true, true}, {3, false, false}, {2, true, false}}) {
    const std::string log = path("believed" + std::to_string(n) + ".jsonl");
    o.bridge.noise.localisation_agent_sees_belief = sees;
    o.agent = "cmd:python3 " + kMisbehaving + " log " + log + " " + std::to_string(version);
    bridge::runEvaluation(kinematic, episodes_, o, path("run_believed" + std::to_string(n++)));
    int with_belief = 0, steps = 0;
    for (const Json& m : parseJsonLines(readFileText(log), log)) {
      if (!m.contains("last")) continue;
      ++steps;
      const Json& last = m["last"];
      EXPECT_EQ(last.contains("believed"), sent) << version << " " << sees << " " << m.dump();
      if (!last.contains("believed")) continue;
      ++with_belief;
      ASSERT_EQ(last["believed"].size(), 4u);
      // A localisation error of sigma 0.2 m per axis: near the true pose, never equal to it.
      const double dx = last["believed"][0].get<double>() - last["pose"][0].get<double>();
      const double dy = last["believed"][1].get<double>() - last["pose"][1].get<double>();
      EXPECT_GT(std::hypot(dx, dy), 0.0);
      EXPECT_LE(std::hypot(dx, dy), 3.0 * 0.2 * std::sqrt(2.0) + 1e-9);
    }
    EXPECT_GT(steps, 0);
    EXPECT_EQ(with_belief > 0, sent);
  }
}

class ExternalAgentFeatures : public ExternalAgentTest {
 protected:
  // Node i's view v, float d: i * 1000 + v + d / 8 (exact in float32).
  std::shared_ptr<bridge::FeatureLookup> syntheticLookup(int size) {
    auto lookup = std::make_shared<bridge::FeatureLookup>("synthetic.tsv", size);
    const bridge::NavGraph& g = worlds_.graphs().scan("house0001");
    for (int i = 0; i < g.size(); ++i) {
      std::vector<float> values;
      for (int v = 0; v < 36; ++v)
        for (int d = 0; d < size; ++d)
          values.push_back(static_cast<float>(i * 1000 + v) + static_cast<float>(d) / 8.0f);
      lookup->add("house0001", g.viewpointId(i), std::move(values));
    }
    return lookup;
  }
  bridge::EvalSummary runWith(const std::string& agent, const std::string& name,
                              std::shared_ptr<const bridge::FeatureLookup> lookup) {
    bridge::EvalOptions o;
    o.bridge.mode = bridge::BridgeMode::kTeleport;
    o.bridge.lookup = std::move(lookup);
    o.agent = agent;
    o.max_episodes = 3;
    o.threads = 1;
    return bridge::runEvaluation(worlds_, episodes_, o, path(name));
  }
};

TEST_F(ExternalAgentFeatures, AVersion3AgentGetsTheLocalisedNodesRowsFromTheFeatureFile) {
  const int size = 6;
  const auto lookup = syntheticLookup(size);
  const std::string log = path("v3.jsonl");
  const auto s =
      runWith("cmd:python3 " + kMisbehaving + " log " + log + " 3 features", "run", lookup);
  EXPECT_EQ(s.episodes, 3);
  EXPECT_EQ(s.outcomes.count("episode-error"), 0u);
  const auto messages = parseJsonLines(readFileText(log), log);
  ASSERT_GT(messages.size(), 3u);
  for (const Json& m : messages) {
    const Json& f = m.at("features");
    EXPECT_EQ(f.at("source"), "lookup");
    EXPECT_EQ(f.at("size"), size);
    EXPECT_EQ(m.at("off_graph"), false);
    const float* rows = lookup->find("house0001", m.at("viewpoint").get<std::string>());
    ASSERT_NE(rows, nullptr);
    const auto views = float32FromBase64(f.at("views").get<std::string>());
    ASSERT_TRUE(views.has_value());
    EXPECT_EQ(*views, std::vector<float>(rows, rows + 36 * size)) << m.dump();
    // A candidate's feature is the row of the view closest to its direction.
    const double heading = m.at("heading").get<double>();
    for (const Json& c : m.at("candidates")) {
      const int bin =
          directionBin(heading + c.at("heading").get<double>(), c.at("elevation").get<double>());
      const auto feature = float32FromBase64(c.at("feature").get<std::string>());
      ASSERT_TRUE(feature.has_value());
      EXPECT_EQ(*feature, std::vector<float>(rows + bin * size, rows + (bin + 1) * size));
    }
  }
}

TEST_F(ExternalAgentFeatures, AVersion2AgentGetsExactlyWhatItGotWithoutFeatures) {
  const std::string with = path("with.jsonl");
  const std::string without = path("without.jsonl");
  runWith("cmd:python3 " + kMisbehaving + " log " + with + " 2", "with", syntheticLookup(4));
  runWith("cmd:python3 " + kMisbehaving + " log " + without + " 2", "without", nullptr);
  EXPECT_EQ(readFileText(with), readFileText(without));
  EXPECT_THAT(readFileText(with), ::testing::Not(HasSubstr("features")));
}

TEST_F(ExternalAgentFeatures, AnAgentAskingForFeaturesInARunWithoutThemFailsItsEpisodes) {
  const auto s = runWith("cmd:python3 " + kMisbehaving + " log " + path("x.jsonl") + " 3 features",
                         "run", nullptr);
  EXPECT_EQ(s.episodes, 3);
  EXPECT_EQ(s.outcomes.at("episode-error"), 3);
  for (const auto& [id, r] : records(path("run"))) {
    EXPECT_THAT(r.at("error").get<std::string>(),
                HasSubstr("asked for features in its hello, but this run has none "
                          "(--observations none)"));
  }
}

}  // namespace
}  // namespace navbridge::agent
