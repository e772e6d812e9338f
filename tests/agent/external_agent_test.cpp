// External agents over JSON lines (agent/external_agent.h): the example oracle reaches the
// built-in oracle's success rate; crashing, hanging and garbage-answering agents fail their
// episodes with the reason, are restarted, and the run goes on.

#include "agent/external_agent.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <thread>
#include <tuple>

#include "agent/directions.h"
#include "bridge/episode/observations.h"
#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"
#include "bridge/run/eval_setup.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/nav_graph_view.h"
#include "bridge/world/world.h"
#include "sim/core/base64.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/render/render.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::agent {
namespace {

using ::testing::HasSubstr;
namespace fx = navbridge::testing;

const std::string kWorld = fx::sourceDir() + "/worlds/house0001";
const std::string kOracleExample = fx::sourceDir() + "/docs/examples/oracle_agent.py";
const std::string kRandomExample = fx::sourceDir() + "/docs/examples/random_agent.py";
const std::string kMisbehaving = fx::sourceDir() + "/tests/agent/misbehaving_agent.py";
const std::string kSpaceAgent = fx::sourceDir() + "/tests/agent/space_agent.py";
const std::string kRobot = fx::sourceDir() + "/configs/robots/vlnce.yaml";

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

// The step messages of versions 1 to 3, byte for byte as those versions always sent them (and a
// version-4 graph agent gets the version-3 message).
TEST(StepMessage, Versions1To3AreByteForByteWhatTheyWereAndVersion4GraphIsVersion3) {
  Observation obs;
  obs.step = 1;
  obs.viewpoint_id = "here";
  obs.heading_rad = 0.5;
  obs.off_graph = true;
  obs.x_m = 1.5;
  Candidate c;
  c.viewpoint_id = "there";
  c.rel_heading_rad = -0.25;
  c.distance_m = 2.0;
  obs.candidates = {c};
  ActionFeedback last;
  last.target = "here";
  last.outcome = "reached";
  last.x_m = 1.5;
  obs.last = last;
  const std::string cand = R"({"distance":2.0,"elevation":0.0,"heading":-0.25,"viewpoint":"there")";
  const std::string head = R"("elevation":0.0,"episode":"ep_0","heading":0.5,"history":["start"],)";
  const std::string tail = R"("step":1,"type":"step","viewpoint":"here"})";
  const std::string last_json =
      R"("last":{"contacts":0,"off_graph":false,"outcome":"reached","pose":[1.5,0.0,0.0,0.0],)"
      R"("reason":"","target":"here"},)";
  const std::string v1 = "{\"candidates\":[" + cand + "}]," + head + tail;
  const std::string v2 = "{\"candidates\":[" + cand + "}]," + head + last_json + tail;
  const std::string v3 =
      "{\"candidates\":[" + cand + "}]," + head + last_json + "\"off_graph\":true," + tail;
  EXPECT_EQ(stepMessage(obs, "ep_0", {"start"}, 1, AgentRequests{}), v1);
  EXPECT_EQ(stepMessage(obs, "ep_0", {"start"}, 2, AgentRequests{}), v2);
  EXPECT_EQ(stepMessage(obs, "ep_0", {"start"}, 3, AgentRequests{}), v3);
  // What only later versions can ask for changes nothing before them.
  AgentRequests later;
  later.features = true;
  later.space = ActionSpace::kLowLevel;
  later.rgb = later.depth = true;
  EXPECT_EQ(stepMessage(obs, "ep_0", {"start"}, 1, later), v1);
  EXPECT_EQ(stepMessage(obs, "ep_0", {"start"}, 2, later), v2);
  EXPECT_EQ(stepMessage(obs, "ep_0", {"start"}, 4, AgentRequests{}), v3);
  // Version 3 with features: the candidates first, each with its feature, then "features".
  obs.views.resize(36);
  for (int v = 0; v < 36; ++v)
    obs.views[static_cast<std::size_t>(v)].feature = {0.5f * static_cast<float>(v)};
  obs.candidates[0].feature = {-1.0f};
  obs.features_source = "lookup";
  std::vector<float> rows;
  for (const View& v : obs.views) rows.push_back(v.feature[0]);
  const std::string v3f = "{\"candidates\":[" + cand + ",\"feature\":\"" +
                          float32Base64(obs.candidates[0].feature.data(), 1) +
                          "\"}],\"features\":{\"size\":1,\"source\":\"lookup\",\"views\":\"" +
                          float32Base64(rows.data(), rows.size()) + "\"}," + head + last_json +
                          "\"off_graph\":true," + tail;
  EXPECT_EQ(stepMessage(obs, "ep_0", {"start"}, 3, AgentRequests{true}), v3f);
  EXPECT_EQ(stepMessage(obs, "ep_0", {"start"}, 4, AgentRequests{true}), v3f);
}

TEST(StepMessage, Version4AgentsOffTheGraphGetTheirFloorPointNoCandidatesAndTheImagesAsArrays) {
  Observation obs = observationWithViews(2);
  obs.x_m = 1.25;
  obs.y_m = -2.5;
  obs.z_m = 0.125;
  obs.image.width = 3;
  obs.image.height = 2;
  for (int i = 0; i < 18; ++i) obs.image.rgb.push_back(static_cast<std::uint8_t>(10 * i));
  obs.image.depth_m = {0.5f, 1.0f, 1.5f, 2.0f, 0.0f, 4.25f};
  AgentRequests r;
  r.features = true;
  r.space = ActionSpace::kWaypoint;
  r.rgb = r.depth = true;
  const Json m = parseJson(stepMessage(obs, "ep_0", {"start"}, 4, r), "v4");
  EXPECT_FALSE(m.contains("candidates"));
  EXPECT_EQ(m.at("position"), Json::parse("[1.25,-2.5,0.125]"));
  EXPECT_EQ(m.at("heading"), 0.5);
  EXPECT_EQ(m.at("off_graph"), true);
  EXPECT_EQ(m.at("last").at("outcome"), "reached");
  EXPECT_EQ(float32FromBase64(m.at("features").at("views").get<std::string>())->size(), 72u);
  const Json& rgb = m.at("images").at("rgb");
  EXPECT_EQ(rgb.at("dtype"), "uint8");
  EXPECT_EQ(rgb.at("shape"), Json::parse("[2,3,3]"));
  EXPECT_EQ(*base64Decode(rgb.at("data").get<std::string>()), obs.image.rgb);
  const Json& depth = m.at("images").at("depth");
  EXPECT_EQ(depth.at("dtype"), "<f4");
  EXPECT_EQ(depth.at("shape"), Json::parse("[2,3]"));
  EXPECT_EQ(*float32FromBase64(depth.at("data").get<std::string>()), obs.image.depth_m);
  // Only what was asked for.
  r.features = false;
  r.depth = false;
  const Json rgb_only = parseJson(stepMessage(obs, "ep_0", {"start"}, 4, r), "rgb");
  EXPECT_FALSE(rgb_only.contains("features"));
  EXPECT_FALSE(rgb_only.at("images").contains("depth"));
  EXPECT_TRUE(rgb_only.at("images").contains("rgb"));
  r.rgb = false;
  EXPECT_FALSE(parseJson(stepMessage(obs, "ep_0", {"start"}, 4, r), "none").contains("images"));
}

TEST(SpaceAction, DecodesEachSpacesMovesAndNamesWhatIsWrong) {
  std::map<std::string, ReplyNumber> fields;
  const auto number = [&fields](const char* f) {
    const auto it = fields.find(f);
    return it == fields.end() ? ReplyNumber{} : it->second;
  };
  std::string error;
  EXPECT_EQ(spaceAction(ActionSpace::kLowLevel, "forward", number, error).move,
            LowLevelMove::kForward);
  EXPECT_EQ(spaceAction(ActionSpace::kLowLevel, "turn_left", number, error).move,
            LowLevelMove::kTurnLeft);
  EXPECT_EQ(spaceAction(ActionSpace::kLowLevel, "turn_right", number, error).move,
            LowLevelMove::kTurnRight);
  EXPECT_FALSE(spaceAction(ActionSpace::kLowLevel, "turn_right", number, error).stop);
  EXPECT_EQ(error, "");
  EXPECT_TRUE(spaceAction(ActionSpace::kCommand, "stop", number, error).stop);
  EXPECT_EQ(error, "");
  spaceAction(ActionSpace::kLowLevel, "waypoint", number, error);
  EXPECT_THAT(error, HasSubstr("\"waypoint\", not an action of the lowlevel space"));
  spaceAction(ActionSpace::kWaypoint, "waypoint", number, error);
  EXPECT_EQ(error, "a waypoint without \"heading_rad\"");
  fields["heading_rad"] = {true, 0.25};
  fields["distance_m"] = {true, std::nullopt};
  spaceAction(ActionSpace::kWaypoint, "waypoint", number, error);
  EXPECT_EQ(error, "a waypoint whose \"distance_m\" is not a number");
  fields["distance_m"] = {true, std::numeric_limits<double>::infinity()};
  spaceAction(ActionSpace::kWaypoint, "waypoint", number, error);
  EXPECT_EQ(error, "a waypoint whose \"distance_m\" is not finite");
  fields["distance_m"] = {true, -1.0};
  spaceAction(ActionSpace::kWaypoint, "waypoint", number, error);
  EXPECT_EQ(error, "a waypoint whose \"distance_m\" is negative");
  fields["distance_m"] = {true, 1.5};
  const Action w = spaceAction(ActionSpace::kWaypoint, "waypoint", number, error);
  EXPECT_EQ(error, "");
  EXPECT_FALSE(w.stop);
  EXPECT_EQ(w.heading_rad, 0.25);
  EXPECT_EQ(w.distance_m, 1.5);
  spaceAction(ActionSpace::kCommand, "command", number, error);
  EXPECT_EQ(error, "a command without \"turn_rad\"");
  fields["turn_rad"] = {true, std::nan("")};
  spaceAction(ActionSpace::kCommand, "command", number, error);
  EXPECT_EQ(error, "a command whose \"turn_rad\" is not finite");
  fields["turn_rad"] = {true, -0.5};
  const Action c = spaceAction(ActionSpace::kCommand, "command", number, error);
  EXPECT_EQ(error, "");
  EXPECT_EQ(c.heading_rad, -0.5);
  EXPECT_EQ(c.distance_m, 1.5);
  spaceAction(ActionSpace::kCommand, "forward", number, error);
  EXPECT_THAT(error, HasSubstr("not an action of the command space"));
}

// Runs tests/agent/space_agent.py as `navbridge eval` would (evalOptions: the hello decides the
// space, --max-moves applies), in teleport mode on house0001's scene.
class ExternalAgentSpaces : public fx::TempDirTest {
 protected:
  bridge::EvalSummary runSpace(
      const std::string& name, const std::string& hello, const std::string& reply, int steps = 3,
      int episodes = 2, std::shared_ptr<const bridge::ObservationRendering> rendering = nullptr) {
    bridge::EvalSettings settings;
    settings.worlds = {kWorld};
    settings.mode = "teleport";
    settings.robot = kRobot;
    settings.max_moves = 5;
    settings.agent = "cmd:python3 " + kSpaceAgent + " " + log(name) + " " + hello + " " + reply +
                     " " + std::to_string(steps);
    if (rendering) settings.observations = "rendered";
    sim::BodySpec body;
    bridge::EvalOptions o = bridge::evalOptions(settings, body);
    o.max_episodes = episodes;
    o.threads = 1;
    o.bridge.rendering = std::move(rendering);
    return bridge::runEvaluation(worlds_, episodes_, o, path(name));
  }
  std::string log(const std::string& name) { return path(name + ".jsonl"); }
  std::vector<Json> messages(const std::string& name) {
    return parseJsonLines(readFileText(log(name)), log(name));
  }
  void expectErrors(const std::string& name, const std::string& what) {
    for (const auto& [id, r] : records(path(name))) {
      EXPECT_EQ(r.at("end"), "error") << name;
      EXPECT_THAT(r.value("error", ""), HasSubstr(what)) << name;
    }
  }
  std::vector<bridge::Episode> episodes_ = episodes();
  sim::BodySpec body_ = sim::loadBodySpec(kRobot);
  bridge::EvalWorlds worlds_ = bridge::EvalWorlds::fromWorldDirs({kWorld}, body_, true, false);
};

TEST_F(ExternalAgentSpaces, TheHelloNamesTheSpaceAndTheRunActsInIt) {
  struct Case {
    const char* space;
    const char* reply;
    const char* move;
    double heading_rad, distance_m;
  };
  const double turn = body_.turn_angle_rad;
  for (const Case& c : std::vector<Case>{
           {"lowlevel", R"({"action":"turn_left"})", "turn-left", -turn, 0.0},
           {"lowlevel", R"({"action":"forward"})", "forward", 0.0, body_.forward_step_m},
           {"waypoint", R"({"action":"waypoint","heading_rad":0.5,"distance_m":0.25})", "waypoint",
            0.5, 0.25},
           {"command", R"({"action":"command","turn_rad":-0.5,"distance_m":0.0})", "command", -0.5,
            0.0}}) {
    const std::string name = std::string(c.space) + "_" + c.move;
    const auto s =
        runSpace(name, std::string(R"({"action_space":")") + c.space + "\"}", c.reply, 2, 2);
    EXPECT_EQ(s.episodes, 2) << name;
    EXPECT_EQ(s.outcomes.count("episode-error"), 0u) << name;
    for (const auto& [id, r] : records(path(name))) {
      EXPECT_EQ(r.at("action_space"), c.space) << name;
      ASSERT_EQ(r.at("actions").size(), 2u) << name << " " << r.dump();
      for (const Json& a : r.at("actions")) {
        EXPECT_EQ(a.at("move"), c.move) << name;
        if (std::string(c.move) != "forward") {
          EXPECT_NEAR(a.at("move_heading_rad").get<double>(), c.heading_rad, 1e-12) << name;
        }
        EXPECT_NEAR(a.value("move_distance_m", 0.0), c.distance_m, 1e-12) << name;
      }
    }
    // Steps off the graph: the believed floor point, never candidates to choose.
    for (const Json& m : messages(name)) {
      EXPECT_FALSE(m.contains("candidates")) << m.dump();
      EXPECT_EQ(m.at("position").size(), 3u) << m.dump();
      EXPECT_TRUE(m.contains("off_graph"));
    }
  }
  // A graph agent of version 4 is a graph agent (candidates in every step).
  const auto g = runSpace("graph", R"({"action_space":"graph"})", R"({"action":"stop"})", 0, 1);
  EXPECT_EQ(g.outcomes.count("episode-error"), 0u);
  for (const Json& m : messages("graph")) EXPECT_TRUE(m.contains("candidates"));
  EXPECT_EQ(records(path("graph")).begin()->second.value("action_space", "graph"), "graph");
}

TEST_F(ExternalAgentSpaces, MaxMovesStopsAgentsOffTheGraph) {
  const auto s =
      runSpace("max", R"({"action_space":"lowlevel"})", R"({"action":"turn_right"})", 1000, 1);
  EXPECT_EQ(s.outcomes.count("episode-error"), 0u);
  const Json r = records(path("max")).begin()->second;
  EXPECT_EQ(r.at("actions").size(), 5u);  // settings.max_moves
  EXPECT_EQ(r.at("end"), "max-actions");
}

TEST_F(ExternalAgentSpaces, BadHellosAndRepliesFailTheirEpisodesNamingTheField) {
  struct Case {
    const char* name;
    const char* hello;
    const char* reply;
    const char* error;
  };
  for (const Case& c : std::vector<Case>{
           {"unknown", R"({"action_space":"flying"})", R"({"action":"stop"})",
            R"(answered the hello with "action_space": "flying", expected "graph", "lowlevel", )"
            R"("waypoint" or "command")"},
           {"old", R"({"protocol":3,"action_space":"lowlevel"})", R"({"action":"stop"})",
            R"(answered the hello with "action_space" in protocol 3: an action space needs )"
            R"(protocol 4)"},
           {"images", R"({"images":["rgb","infrared"]})", R"({"action":"stop"})",
            R"(answered the hello with "images": ["rgb","infrared"], expected a list of "rgb" )"
            R"(and "depth")"},
           {"index", R"({"action_space":"lowlevel"})", R"({"action":2})",
            R"(answered step 0 with an "action" that is not a lowlevel action)"},
           {"other_space", R"({"action_space":"lowlevel"})",
            R"({"action":"waypoint","heading_rad":0,"distance_m":1})",
            R"(answered step 0 with "waypoint", not an action of the lowlevel space)"},
           {"missing", R"({"action_space":"waypoint"})", R"({"action":"waypoint","heading_rad":0})",
            R"(answered step 0 with a waypoint without "distance_m" (garbage))"},
           {"not_number", R"({"action_space":"command"})",
            R"({"action":"command","turn_rad":"left","distance_m":1})",
            R"(answered step 0 with a command whose "turn_rad" is not a number (garbage))"},
           {"graph_forward", R"({"action_space":"graph"})", R"({"action":"forward"})",
            R"(answered step 0 with an action that is neither "stop" nor a candidate index)"}}) {
    const auto s = runSpace(c.name, c.hello, c.reply, 3, 2);
    EXPECT_EQ(s.episodes, 2) << c.name;  // the run goes on
    EXPECT_EQ(s.outcomes.at("episode-error"), 2) << c.name;
    expectErrors(c.name, c.error);
  }
}

TEST_F(ExternalAgentSpaces, ImagesAreRefusedInARunThatDoesNotRender) {
  // At the hello, before the run (navbridge eval exits 2 naming the option).
  const std::string error = fx::inputErrorOf([&] {
    runSpace("noimages", R"({"action_space":"lowlevel","images":["rgb"]})", R"({"action":"stop"})");
  });
  EXPECT_THAT(error, HasSubstr("--observations: the external agent cmd:python3 "));
  EXPECT_THAT(error, HasSubstr("asked for \"images\" in its hello, but this run renders none: "
                               "run it with --observations rendered (or --render)"));
  EXPECT_FALSE(std::filesystem::exists(path("noimages")));
  // A run set up without that check (no evalOptions) fails the agent's episodes instead.
  bridge::EvalOptions o;
  o.bridge.mode = bridge::BridgeMode::kTeleport;
  o.agent = "cmd:python3 " + kSpaceAgent + " " + log("direct") +
            R"( {"images":["depth"]} {"action":"stop"})";
  o.max_episodes = 2;
  o.threads = 1;
  const auto s = bridge::runEvaluation(worlds_, episodes_, o, path("direct"));
  EXPECT_EQ(s.outcomes.at("episode-error"), 2);
  expectErrors("direct",
               "asked for \"images\" in its hello, but this run renders none: run it with "
               "--observations rendered (or --render)");
}

TEST_F(ExternalAgentSpaces, ImagesAreTheViewsRenderedAtTheTrueCamera) {
  bridge::ObservationConfig config;
  config.render.width = 40;
  config.render.height = 30;
  auto rendering = std::make_shared<bridge::ObservationRendering>(config);
  const bridge::World world = bridge::loadWorld(kWorld);
  rendering->addScene(world.name(), std::make_shared<const sim::Scene>(*world.scene));
  const auto s = runSpace("images", R"({"action_space":"lowlevel","images":["rgb","depth"]})",
                          R"({"action":"turn_left"})", 2, 1, rendering);
  EXPECT_EQ(s.outcomes.count("episode-error"), 0u);
  const Json r = records(path("images")).begin()->second;
  // What `navbridge render` gives at the body's camera (sim::bodyCamera of the true pose).
  sim::Renderer renderer(*world.scene, config.render);
  const auto msgs = messages("images");
  ASSERT_EQ(msgs.size(), 3u);
  for (const Json& m : msgs) {
    const Json pose = m.contains("last")
                          ? m["last"]["pose"]
                          : Json::array({r["trajectory"][0][1], r["trajectory"][0][2],
                                         r["trajectory"][0][3], r["trajectory"][0][4]});
    sim::ViewImage view;
    renderer.renderView(
        sim::bodyCamera({pose[0].get<double>(), pose[1].get<double>(), pose[2].get<double>()},
                        pose[3].get<double>(), 0.0, body_),
        sim::kRgb | sim::kDepth, view);
    const Json& rgb = m.at("images").at("rgb");
    EXPECT_EQ(rgb.at("shape"), Json::parse("[30,40,3]"));
    EXPECT_EQ(rgb.at("dtype"), "uint8");
    const auto bytes = base64Decode(rgb.at("data").get<std::string>());
    ASSERT_TRUE(bytes.has_value());
    EXPECT_EQ(*bytes, view.rgb) << "step " << m["step"];
    const Json& depth = m.at("images").at("depth");
    EXPECT_EQ(depth.at("shape"), Json::parse("[30,40]"));
    const auto depth_m = float32FromBase64(depth.at("data").get<std::string>());
    ASSERT_TRUE(depth_m.has_value());
    EXPECT_EQ(*depth_m, view.depth_m) << "step " << m["step"];
  }
  // The turns change the view.
  EXPECT_NE(msgs[0]["images"]["rgb"]["data"], msgs[2]["images"]["rgb"]["data"]);
}

}  // namespace
}  // namespace navbridge::agent
