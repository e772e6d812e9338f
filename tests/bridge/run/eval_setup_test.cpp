// A run from its settings (bridge/run/eval_setup.h): the options the command line checks, the
// episodes from files or the worlds' sets, the worlds, and which runs render views. Messages
// name the options as the command line spells them.

#include "bridge/run/eval_setup.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bridge/episode/runner.h"
#include "bridge/features/feature_file.h"
#include "bridge/graph/vlnce_episodes.h"
#include "bridge/world/world.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
namespace fx = navbridge::testing;
using ::testing::HasSubstr;

const std::string kWorld = fx::sourceDir() + "/worlds/house0001";
const std::string kConfigs = fx::sourceDir() + "/configs";

EvalSettings teleportOnTheWorld() {
  EvalSettings s;
  s.worlds = {kWorld};
  s.episode_sets = {"val_seen_r2r"};
  s.mode = "teleport";
  s.quiet = true;
  return s;
}

std::string optionsError(const EvalSettings& s) {
  sim::BodySpec body;
  return fx::inputErrorOf([&] { evalOptions(s, body); });
}

TEST(EvalOptions, TheSettingsBecomeTheRunsOptions) {
  EvalSettings s = teleportOnTheWorld();
  s.mode = "physics";
  s.robot = kConfigs + "/robots/../robots/vlnce.yaml";
  s.agent = "random";
  s.seed = 42;
  s.max_episodes = 7;
  s.max_actions = 12;
  s.threads = 2;
  s.shard = "1/3";
  s.planner = kConfigs + "/planner/rrtconnect.yaml";
  s.controller = kConfigs + "/controller/default.yaml";
  s.noise = kConfigs + "/noise/locobot.yaml";
  s.worlds = {fx::sourceDir() + "/worlds/./house0001"};
  sim::BodySpec body;
  const EvalOptions o = evalOptions(s, body);
  EXPECT_EQ(o.bridge.mode, BridgeMode::kPhysics);
  EXPECT_EQ(o.bridge.max_actions, 12);
  EXPECT_EQ(o.agent, "random");
  EXPECT_EQ(o.seed, 42u);
  EXPECT_EQ(o.max_episodes, 7);
  EXPECT_EQ(o.threads, 2);
  EXPECT_EQ(o.shard.index, 1);
  EXPECT_EQ(o.shard.count, 3);
  EXPECT_FALSE(o.progress);  // quiet
  EXPECT_EQ(o.bridge.noise.name, "locobot");
  EXPECT_EQ(body.name, "vlnce");
  EXPECT_EQ(o.robot_name, "vlnce");
  // Absolute, normalised paths for `navbridge report`.
  EXPECT_EQ(o.robot_file, fs::path(kConfigs + "/robots/vlnce.yaml").lexically_normal().string());
  ASSERT_EQ(o.worlds.size(), 1u);
  EXPECT_EQ(o.worlds[0], fs::path(kWorld).lexically_normal().string());
}

TEST(EvalOptions, TeleportNeedsNoRobotAndTakesNoNoise) {
  sim::BodySpec body;
  body.name = "kept";
  const EvalOptions o = evalOptions(teleportOnTheWorld(), body);
  EXPECT_EQ(o.bridge.mode, BridgeMode::kTeleport);
  EXPECT_EQ(o.robot_name, "kept");
  EXPECT_EQ(o.robot_file, "");
  EvalSettings noisy = teleportOnTheWorld();
  noisy.noise = kConfigs + "/noise/locobot.yaml";
  EXPECT_THAT(optionsError(noisy), HasSubstr("--noise: teleport mode has no body to be noisy"));
}

TEST(EvalOptions, BadOptionsNameTheOption) {
  EvalSettings s = teleportOnTheWorld();
  s.mode = "physics";
  EXPECT_EQ(optionsError(s), "--robot: required in physics mode");
  s.mode = "kinematic";
  EXPECT_EQ(optionsError(s), "--robot: required in kinematic mode");
  s = teleportOnTheWorld();
  s.mode = "flying";
  EXPECT_THAT(optionsError(s), HasSubstr("--mode"));
  s = teleportOnTheWorld();
  s.threads = -1;
  EXPECT_EQ(optionsError(s), "--threads: must be 0 (all cores) or more");
  s.threads = 100000;
  EXPECT_EQ(optionsError(s), "--threads: must be at most 256, got 100000");
  s = teleportOnTheWorld();
  s.max_actions = 0;
  EXPECT_EQ(optionsError(s), "--max-actions: must be 1 to 10000 actions per episode, got 0");
  s.max_actions = -1;
  EXPECT_EQ(optionsError(s), "--max-actions: must be 1 to 10000 actions per episode, got -1");
  s = teleportOnTheWorld();
  s.shard = "2/2";
  EXPECT_THAT(optionsError(s), HasSubstr("--shard: expected i/K"));
  s.shard = "0/2";
  s.mpi = true;
  EXPECT_EQ(optionsError(s), "--shard: --mpi chooses the shards itself");
  s = teleportOnTheWorld();
  s.mode = "physics";
  s.robot = "/nonexistent/robot.yaml";
  EXPECT_THAT(optionsError(s), HasSubstr("/nonexistent/robot.yaml"));
  s = teleportOnTheWorld();
  s.controller = "/nonexistent/controller.yaml";
  EXPECT_THAT(optionsError(s), HasSubstr("/nonexistent/controller.yaml"));
}

TEST(EvalSetup, EpisodesComeFromTheWorldsSetsAndFiles) {
  const EvalSetup setup = loadEvalSetup(teleportOnTheWorld());
  ASSERT_EQ(setup.episodes.size(), 36u);  // 12 paths x 3 instructions
  EXPECT_EQ(setup.episodes[0].scan, "house0001");
  EXPECT_NO_THROW(setup.worlds.world("house0001"));
  EXPECT_TRUE(setup.worlds.graphs().find("house0001") != nullptr);
  // A file and a set add up.
  EvalSettings both = teleportOnTheWorld();
  both.episodes = {kWorld + "/episodes/val_seen_rxr.json"};
  const EvalSetup more = loadEvalSetup(both);
  EXPECT_GT(more.episodes.size(), setup.episodes.size());
  EXPECT_THAT(more.episodes.front().source, HasSubstr("val_seen_rxr.json"));
  EXPECT_THAT(more.episodes.back().source, HasSubstr("val_seen_r2r.json"));
}

TEST(EvalSetup, MissingOrConflictingSourcesNameTheOption) {
  const auto error = [](const EvalSettings& s) {
    return fx::inputErrorOf([&] { loadEvalSetup(s); });
  };
  EvalSettings s = teleportOnTheWorld();
  s.connectivity = fx::sourceDir() + "/worlds/demo_scoring/connectivity";
  EXPECT_THAT(error(s), HasSubstr("--world/--connectivity"));
  s.worlds.clear();
  EXPECT_EQ(error(s), "--episode-set: needs --world");
  s = teleportOnTheWorld();
  s.worlds.clear();
  EXPECT_THAT(error(s), HasSubstr("--world/--connectivity"));
  s = teleportOnTheWorld();
  s.episode_sets = {"val_unseen_r2r"};
  EXPECT_EQ(error(s), "--episode-set: no world given has a set named val_unseen_r2r");
  s.episode_sets.clear();
  EXPECT_EQ(error(s), "--episodes: no episodes given (or none in the sets)");
  s.episodes = {"/nonexistent/episodes.json"};
  EXPECT_THAT(error(s), HasSubstr("/nonexistent/episodes.json"));
}

TEST(EvalSetup, OnlyRenderingRunsAndViewAgentsGetRendering) {
  EvalSettings s = teleportOnTheWorld();
  const EvalSetup setup = loadEvalSetup(s);
  EXPECT_EQ(observationRendering(s, setup.episodes, setup.body), nullptr);
  s.render_config = kConfigs + "/render/default.yaml";
  EXPECT_EQ(fx::inputErrorOf([&] { observationRendering(s, setup.episodes, setup.body); }),
            "--render-config: needs --render (or --observations rendered)");
  s.render = true;
  const auto r = observationRendering(s, setup.episodes, setup.body);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->config().features, "builtin");
  EXPECT_EQ(r->config().render.width,
            sim::loadRenderConfig(kConfigs + "/render/default.yaml").width);
  EXPECT_THROW(r->makeObserver("no_such_scan"), InputError);
  // Matterport3D-style data needs the meshes.
  EvalSettings mp3d;
  mp3d.connectivity = fx::sourceDir() + "/worlds/demo_scoring/connectivity";
  EXPECT_EQ(fx::inputErrorOf([&] { makeRendering(mp3d, setup.episodes, {}); }),
            "--scenes: --render needs scene meshes");
  mp3d.scenes = "/nonexistent/scenes";
  EXPECT_THAT(fx::inputErrorOf([&] { makeRendering(mp3d, setup.episodes, {}); }),
              HasSubstr("/nonexistent/scenes: no mesh house0001/house0001.glb"));
}

TEST(EvalSetup, AMarvalCheckpointAlwaysSeesTheViewsItWasTrainedOn) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
#endif
  EvalSettings s = teleportOnTheWorld();
  s.agent = "marval:" + fx::sourceDir() + "/agent/models/marval_tiny.pt";
  const EvalSetup setup = loadEvalSetup(s);
  // Its candidates are measured as in its training (from the body's camera); other agents get
  // the default, the graph camera's height.
  EXPECT_EQ(setup.options.bridge.candidates, CandidateOrigin::kBodyCamera);
  EXPECT_EQ(loadEvalSetup(teleportOnTheWorld()).options.bridge.candidates,
            CandidateOrigin::kGraphCamera);
  const auto trained = observationRendering(s, setup.episodes, setup.body);
  ASSERT_NE(trained, nullptr);
  EXPECT_EQ(trained->config().features, "semantic");
  EXPECT_EQ(trained->config().render.width, 112);
  // --render changes nothing for it.
  s.render = true;
  const auto rendered = observationRendering(s, setup.episodes, setup.body);
  EXPECT_EQ(rendered->config().features, "semantic");
  EXPECT_EQ(rendered->config().render.width, 112);
  // Settings that differ are refused, naming the checkpoint; those that agree are accepted.
  s.features = "builtin";
  EXPECT_THAT(fx::inputErrorOf([&] { observationRendering(s, setup.episodes, setup.body); }),
              HasSubstr("--features: " + s.agent + " was trained on 'semantic' features"));
  s.features = "semantic";
  EXPECT_NE(observationRendering(s, setup.episodes, setup.body), nullptr);
  s.render_config = kConfigs + "/render/default.yaml";
  EXPECT_THAT(fx::inputErrorOf([&] { observationRendering(s, setup.episodes, setup.body); }),
              HasSubstr(s.render_config + ": " + s.agent + " was trained on 112x112 views"));
}

TEST(EvalSetup, FeaturesWithoutRenderAreRefusedForOtherAgents) {
  EvalSettings s = teleportOnTheWorld();
  const EvalSetup setup = loadEvalSetup(s);
  s.features = "builtin";
  EXPECT_EQ(fx::inputErrorOf([&] { observationRendering(s, setup.episodes, setup.body); }),
            "--features: needs --render (or --observations rendered)");
}

class EvalSetupFiles : public fx::TempDirTest {};

TEST_F(EvalSetupFiles, AnIdInTwoEpisodeFilesIsFoundBeforeTheRunNamingBoth) {
  // worldgen --from-scene and sample both number paths from 0: the same ids in two files.
  const std::string set_file = kWorld + "/episodes/val_seen_r2r.json";
  fs::copy_file(set_file, path("sampled.json"));
  EvalSettings s = teleportOnTheWorld();
  s.episodes = {path("sampled.json")};
  const std::string e = fx::inputErrorOf([&] { loadEvalSetup(s); });
  EXPECT_THAT(e, HasSubstr(set_file + ": instr_id "));
  EXPECT_THAT(e, HasSubstr(": is also in " + path("sampled.json") +
                           ": episode ids must be unique across the episode files of a run"));
  s = teleportOnTheWorld();
  s.episode_sets = {};
  s.episodes = {path("sampled.json"), path("sampled.json")};
  EXPECT_THAT(fx::inputErrorOf([&] { loadEvalSetup(s); }),
              HasSubstr("appears twice (the file holds it twice, or is given twice)"));
}

TEST_F(EvalSetupFiles, TheRunsInputsNameItsFilesAndWhatTheyHeld) {
  std::ofstream(path("planner.yaml")) << "max_iterations: 500\n";
  EvalSettings s = teleportOnTheWorld();
  s.planner = path("planner.yaml");
  sim::BodySpec body;
  const EvalOptions a = evalOptions(s, body);
  EXPECT_EQ(a.inputs.at("episode_sets"), "val_seen_r2r");
  EXPECT_EQ(a.inputs.at("worlds"), fs::absolute(kWorld).lexically_normal().string());
  EXPECT_THAT(a.inputs.at("planner"), HasSubstr(path("planner.yaml") + " (fnv1a "));
  std::ofstream(path("planner.yaml")) << "max_iterations: 600\n";
  const EvalOptions b = evalOptions(s, body);
  EXPECT_NE(a.inputs.at("planner"), b.inputs.at("planner")) << "an edited file looks the same";
}

TEST(EvalSetup, TheObservationSourceFromItsOptionsWithEveryConflictNamed) {
  EvalSettings s = teleportOnTheWorld();
  EXPECT_EQ(observationSource(s), ObservationSource::kNone);
  s.render = true;
  EXPECT_EQ(observationSource(s), ObservationSource::kRendered);
  s.observations = "rendered";
  EXPECT_EQ(observationSource(s), ObservationSource::kRendered);
  s.observations = "none";
  EXPECT_EQ(fx::inputErrorOf([&] { observationSource(s); }),
            "--render: is --observations rendered; it contradicts --observations none");
  s.render = false;
  EXPECT_EQ(observationSource(s), ObservationSource::kNone);
  s.observations = "pixels";
  EXPECT_EQ(fx::inputErrorOf([&] { observationSource(s); }),
            "--observations: expected none, rendered or lookup, got 'pixels'");
  s.observations = "lookup";
  EXPECT_EQ(fx::inputErrorOf([&] { observationSource(s); }),
            "--observations: lookup needs --feature-file PATH");
  s.feature_file = "/some/features.tsv";
  EXPECT_EQ(observationSource(s), ObservationSource::kLookup);
  s.features = "builtin";
  EXPECT_EQ(fx::inputErrorOf([&] { observationSource(s); }),
            "--features: lookup features come from --feature-file");
  s.features.clear();
  s.observations = "rendered";
  EXPECT_EQ(fx::inputErrorOf([&] { observationSource(s); }),
            "--feature-file: needs --observations lookup");
}

class EvalSetupLookup : public fx::TempDirTest {
 protected:
  // A TSV feature file of house0001's nodes with `size` floats a view, every node but `skip`.
  std::string writeFile(const std::string& name, int size, const std::string& skip = "") {
    const EvalSetup setup = loadEvalSetup(teleportOnTheWorld());
    const NavGraph& g = setup.worlds.graphs().scan("house0001");
    FeatureFileInfo info;
    info.image_w = info.image_h = 64;
    info.vfov_deg = 60.0;
    info.size = size;
    const std::string file = path(name);
    auto w = makeFeatureWriter(FeatureFormat::kTsv, file, info);
    for (int i = 0; i < g.size(); ++i) {
      if (g.viewpointId(i) == skip) continue;
      NodeFeatures n{
          "house0001", g.viewpointId(i),
          std::vector<float>(static_cast<std::size_t>(36 * size), static_cast<float>(i))};
      w->add(n);
    }
    w->close();
    return file;
  }
};

TEST_F(EvalSetupLookup, AFileOfEveryNodeIsLoadedAndOneMissingANodeIsRefusedNamingIt) {
  EvalSettings s = teleportOnTheWorld();
  const EvalSetup setup = loadEvalSetup(s);
  EXPECT_EQ(observationLookup(s, setup.episodes, setup.worlds.graphs()), nullptr);
  s.observations = "lookup";
  s.feature_file = writeFile("all.tsv", 8);
  const auto lookup = observationLookup(s, setup.episodes, setup.worlds.graphs());
  ASSERT_NE(lookup, nullptr);
  EXPECT_EQ(lookup->featureSize(), 8);
  const NavGraph& g = setup.worlds.graphs().scan("house0001");
  EXPECT_EQ(lookup->nodeCount(), static_cast<std::size_t>(g.size()));
  const float* row = lookup->find("house0001", g.viewpointId(3));
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row[36 * 8 - 1], 3.0f);
  EXPECT_EQ(observationRendering(s, setup.episodes, setup.body), nullptr);
  // What the lookup gives an observation: the node's rows, the candidates' by direction bin.
  agent::Observation obs;
  observeCandidates(g, 3, g.position(3), 0.3, 0, obs);
  lookup->observe("house0001", obs);
  ASSERT_EQ(obs.views.size(), 36u);
  EXPECT_EQ(obs.views[35].feature, std::vector<float>(8, 3.0f));
  EXPECT_EQ(obs.views[12].view_index, 12);
  for (const auto& c : obs.candidates) EXPECT_EQ(c.feature, std::vector<float>(8, 3.0f));

  const std::string missing = g.viewpointId(5);
  s.feature_file = writeFile("missing.tsv", 8, missing);
  EXPECT_THAT(
      fx::inputErrorOf([&] { observationLookup(s, setup.episodes, setup.worlds.graphs()); }),
      HasSubstr("--feature-file " + s.feature_file + ": house0001_" + missing +
                ": no features for this node (1 of the"));
  s.feature_file = path("absent.tsv");
  EXPECT_THAT(
      fx::inputErrorOf([&] { observationLookup(s, setup.episodes, setup.worlds.graphs()); }),
      HasSubstr("absent.tsv: no such file"));
}

TEST_F(EvalSetupLookup, AMarvalCheckpointRefusesAFileOfAnotherFeatureSize) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
#endif
  EvalSettings s = teleportOnTheWorld();
  s.agent = "marval:" + fx::sourceDir() + "/agent/models/marval_tiny.pt";
  const EvalSetup setup = loadEvalSetup(s);
  s.observations = "none";
  EXPECT_THAT(fx::inputErrorOf([&] { observationSource(s); }),
              HasSubstr("--observations: " + s.agent + " needs views"));
  s.observations = "lookup";
  s.feature_file = writeFile("small.tsv", 8);
  EXPECT_THAT(
      fx::inputErrorOf([&] { observationLookup(s, setup.episodes, setup.worlds.graphs()); }),
      HasSubstr("has 8 floats a view; " + s.agent + " was trained on 128"));
  s.feature_file = writeFile("right.tsv", 128);
  EXPECT_NE(observationLookup(s, setup.episodes, setup.worlds.graphs()), nullptr);
  EXPECT_EQ(observationRendering(s, setup.episodes, setup.body), nullptr);
}

}  // namespace
}  // namespace navbridge::bridge

namespace navbridge::bridge {
namespace {

TEST_F(EvalSetupFiles, VlnceEpisodesStartAtTheNearestNodeAndEndAtTheReferencePathsEnd) {
  // The world's own R2R episodes as VLN-CE episodes, their starts and ends moved 0.2 m off the
  // nodes: graph agents get the same paths back.
  const std::vector<Episode> graph_episodes = loadEpisodes(kWorld + "/episodes/val_seen_r2r.json");
  const NavGraphSet graphs = loadWorldGraphs({kWorld});
  const NavGraph& g = graphs.scan("house0001");
  VlnceEpisodeFile file;
  for (std::size_t i = 0; i < 5; ++i) {
    const Episode& e = graph_episodes[i];
    VlnceEpisode v;
    v.episode_id = static_cast<std::int64_t>(i) + 1;
    v.trajectory_id = std::stoll(e.path_id);
    v.scene_id = "mp3d/house0001/house0001.glb";
    v.scan = "house0001";
    v.start_W = g.floorPoint(*g.find(e.path.front())) + Eigen::Vector3d(0.2, 0.0, 0.0);
    v.start_rotation = vlnceRotation(e.heading_rad);
    for (const auto& vp : e.path) v.reference_path_W.push_back(g.floorPoint(*g.find(vp)));
    v.reference_path_W.back() += Eigen::Vector3d(0.0, -0.2, 0.0);
    v.goals.push_back({v.reference_path_W.back(), 3.0});
    v.instruction.text = e.instruction;
    file.episodes.push_back(v);
  }
  writeVlnceEpisodes(file, path("val_seen.json.gz"));
  EvalSettings s = teleportOnTheWorld();
  s.episode_sets = {};
  s.episodes = {path("val_seen.json.gz")};
  const EvalSetup setup = loadEvalSetup(s);
  ASSERT_EQ(setup.episodes.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    const Episode& e = setup.episodes[i];
    EXPECT_EQ(e.instr_id, std::to_string(i + 1));
    EXPECT_EQ(e.path.front(), graph_episodes[i].path.front());
    EXPECT_EQ(e.path.back(), graph_episodes[i].path.back());
    // The reference path is the graph's shortest path between them, as long as the original.
    std::vector<std::string> shortest;
    for (int n : g.shortestPath(*g.find(e.path.front()), *g.find(e.path.back())))
      shortest.push_back(g.viewpointId(n));
    EXPECT_EQ(e.path, shortest);
    EXPECT_EQ(e.path.size(), graph_episodes[i].path.size());
    EXPECT_NEAR(wrapPi(e.heading_rad - graph_episodes[i].heading_rad), 0.0, 1e-12);
    EXPECT_EQ(e.source, "val_seen.json.gz");
  }
}

}  // namespace
}  // namespace navbridge::bridge
