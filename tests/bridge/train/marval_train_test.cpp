// MARVAL's training (bridge/train/marval_train.h): observations as the runner gives them, the
// feature cache, determinism, settings files, and overfitting 10 episodes to 100% training
// accuracy.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>

#include "agent/marval/checkpoint.h"
#include "bridge/episode/observations.h"
#include "bridge/episode/runner.h"
#include "bridge/train/marval_train.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using ::testing::HasSubstr;
namespace marval = agent::marval;

marval::FeatureSettings smallFeatures() {
  marval::FeatureSettings f;
  f.extractor = "semantic";
  f.width = 40;
  f.height = 40;
  return f;
}

const World& house() {
  static const World w = loadWorld(testing::sourceDir() + "/worlds/house0001");
  return w;
}

const MarvalWorld& houseFeatures() {
  static const MarvalWorld w = marvalWorldFeatures(house(), smallFeatures());
  return w;
}

class MarvalTrain : public testing::TempDirTest {};

TEST_F(MarvalTrain, ObservationsAreTheRunnersTeleportObservations) {
  const MarvalWorld& w = houseFeatures();
  const NavGraph& g = *w.graph;
  ObservationConfig oc;
  oc.render.width = 40;
  oc.render.height = 40;
  oc.features = "semantic";
  ViewObserver observer(*house().scene, oc);
  for (const int node : {0, 5, 11}) {
    const double heading = 1.3 + 0.7 * node;
    const agent::Observation mine = marvalObservation(w, node, heading, 2);
    agent::Observation theirs;
    const Eigen::Vector3d camera = g.floorPoint(node) + Eigen::Vector3d(0, 0, 1.25);
    observeCandidates(g, node, g.position(node), heading, 2, theirs);  // on the node: its camera
    observer.observe(camera, theirs);
    ASSERT_EQ(mine.views.size(), 36u);
    ASSERT_EQ(mine.candidates.size(), theirs.candidates.size());
    for (std::size_t k = 0; k < 36; ++k) {
      EXPECT_EQ(mine.views[k].rel_direction_bin, theirs.views[k].rel_direction_bin);
      EXPECT_EQ(mine.views[k].direction_bin, theirs.views[k].direction_bin);
      EXPECT_EQ(mine.views[k].feature, theirs.views[k].feature) << "view " << k;
    }
    for (std::size_t k = 0; k < mine.candidates.size(); ++k) {
      EXPECT_EQ(mine.candidates[k].rel_direction_bin, theirs.candidates[k].rel_direction_bin);
      ASSERT_EQ(mine.candidates[k].feature.size(), theirs.candidates[k].feature.size());
      for (std::size_t i = 0; i < mine.candidates[k].feature.size(); ++i) {
        EXPECT_NEAR(mine.candidates[k].feature[i], theirs.candidates[k].feature[i], 0.02);
      }
    }
  }
}

TEST_F(MarvalTrain, TheFeatureCacheRoundTrips) {
  const std::string cache = path("house.features");
  const MarvalWorld a = marvalWorldFeatures(house(), smallFeatures(), cache);
  const MarvalWorld b = marvalWorldFeatures(house(), smallFeatures(), cache);
  EXPECT_EQ(a.views, b.views);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.views, houseFeatures().views);
  // Other settings do not read a cache of these.
  marval::FeatureSettings other = smallFeatures();
  other.extractor = "builtin";
  const MarvalWorld c = marvalWorldFeatures(house(), other, cache);
  EXPECT_NE(c.views, a.views);
}

struct TenEpisodes {
  std::vector<MarvalWorld> worlds{houseFeatures()};
  marval::ModelConfig config;
  std::vector<MarvalTrajectory> trajectories;
  std::unique_ptr<marval::Policy> policy;

  explicit TenEpisodes(std::uint64_t seed) {
    auto episodes = loadEpisodes(house().episodesPath("train_r2r"));
    episodes.resize(10);
    std::vector<std::string> text;
    for (const auto& e : episodes) text.push_back(e.instruction);
    auto tok = marval::Tokenizer::train(text, 120);
    config.d_model = 32;
    config.layers = 2;
    config.heads = 4;
    config.ff = 64;
    config.dropout = 0.0;
    config.vocab_size = tok.vocabSize();
    for (const auto& e : episodes) {
      trajectories.push_back(referenceTrajectory(worlds[0], 0, e, tok, config));
    }
    torch::manual_seed(seed);
    policy = std::make_unique<marval::Policy>(marval::Policy{
        "overfit", config, smallFeatures(), std::move(tok), marval::MarvalModel(config), {}});
  }

  double accuracy() {
    torch::NoGradGuard no_grad;
    policy->model->eval();
    int right = 0, all = 0;
    for (const auto& t : trajectories) {
      const auto samples = trajectorySamples(worlds[0], t);
      std::vector<const marval::StepSample*> ptrs;
      for (const auto& s : samples) ptrs.push_back(&s);
      const auto batch = marval::collate(ptrs, config);
      const auto pred = policy->model->forward(batch).combined_logits.argmax(1);
      right += pred.eq(batch.target).sum().item<int>();
      all += static_cast<int>(samples.size());
    }
    return static_cast<double>(right) / all;
  }
};

TEST_F(MarvalTrain, ReferenceTrajectoriesEndWithStop) {
  if (!marval::tokenizerAvailable())
    GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  TenEpisodes ten(1);
  for (const auto& t : ten.trajectories) {
    ASSERT_EQ(t.nodes.size(), t.targets.size());
    EXPECT_EQ(t.targets.back(),
              static_cast<int>(ten.worlds[0].graph->neighbours(t.nodes.back()).size()));
    EXPECT_EQ(t.progress.front(), 0);
    EXPECT_EQ(t.progress.back(), 19);
    const auto samples = trajectorySamples(ten.worlds[0], t);
    ASSERT_EQ(samples.size(), t.nodes.size());
    for (std::size_t i = 0; i < samples.size(); ++i) EXPECT_EQ(samples[i].history.size(), i);
    // Steps of one episode share their history panoramas.
    EXPECT_EQ(samples.back().history.front().pano.get(), samples[1].history.front().pano.get());
  }
}

TEST_F(MarvalTrain, OverfitsTenEpisodesToFullTrainingAccuracy) {
  if (!marval::tokenizerAvailable())
    GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  TenEpisodes ten(7);
  const double before = ten.accuracy();
  MarvalStage stage;
  stage.steps = 150;
  stage.episodes_per_batch = 10;
  stage.max_samples_per_batch = 200;
  stage.lr = 3e-3;
  stage.warmup = 20;
  stage.weight_decay = 0.0;
  stage.mlm_probability = 0.0;
  trainMarvalStage(*ten.policy, ten.worlds, ten.trajectories, stage, 7, 0, 0);
  EXPECT_LT(before, 0.6);
  EXPECT_EQ(ten.accuracy(), 1.0);
  // Every action right: the greedy roll-out follows each reference path and stops at its goal.
  torch::NoGradGuard no_grad;
  for (const auto& t : ten.trajectories) {
    bool success = false;
    const auto r = rollout(*ten.policy, ten.worlds[0], t, 20, true, &success);
    EXPECT_TRUE(success);
    EXPECT_EQ(r.nodes, t.nodes);
    EXPECT_EQ(r.targets, t.targets);  // the expert agrees on the reference path
  }
}

TEST_F(MarvalTrain, StepsAreDeterministicForASeed) {
  if (!marval::tokenizerAvailable())
    GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  auto run = [](std::uint64_t seed) {
    TenEpisodes ten(3);
    MarvalStage stage;
    stage.steps = 4;
    stage.episodes_per_batch = 3;
    stage.mlm_probability = 0.15;
    trainMarvalStage(*ten.policy, ten.worlds, ten.trajectories, stage, seed, 0, 0);
    return ten.policy->model->parameters();
  };
  const auto a = run(11), b = run(11), c = run(12);
  bool same_ab = true, same_ac = true;
  for (std::size_t i = 0; i < a.size(); ++i) {
    same_ab = same_ab && torch::equal(a[i], b[i]);
    same_ac = same_ac && torch::equal(a[i], c[i]);
  }
  EXPECT_TRUE(same_ab);
  EXPECT_FALSE(same_ac);
}

TEST_F(MarvalTrain, EmbeddingOnlyStagesChangeOnlyTheTokenEmbeddings) {
  if (!marval::tokenizerAvailable())
    GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  TenEpisodes ten(5);
  std::vector<torch::Tensor> before;
  for (const auto& p : ten.policy->model->parameters()) before.push_back(p.clone());
  MarvalStage stage;
  stage.steps = 3;
  stage.episodes_per_batch = 2;
  stage.embeddings_only = true;
  trainMarvalStage(*ten.policy, ten.worlds, ten.trajectories, stage, 1, 1, 0);
  const auto named = ten.policy->model->named_parameters();
  std::size_t i = 0;
  for (const auto& p : named) {
    const bool changed = !torch::equal(p.value(), before[i++]);
    EXPECT_EQ(changed, p.key() == "tok_emb.weight") << p.key();
  }
}

TEST_F(MarvalTrain, LookupTablesTrainAtTheirOwnRate) {
  if (!marval::tokenizerAvailable())
    GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  // Adam's first step moves every weight by about its learning rate (the sign of its gradient),
  // so one step shows each group's rate.
  TenEpisodes ten(6);
  std::map<std::string, torch::Tensor> before;
  for (const auto& p : ten.policy->model->named_parameters()) before[p.key()] = p.value().clone();
  MarvalStage stage;
  stage.steps = 1;
  stage.episodes_per_batch = 3;
  stage.lr = 1e-4;
  stage.warmup = 0;
  stage.weight_decay = 0.0;
  stage.table_lr_scale = 100.0;
  trainMarvalStage(*ten.policy, ten.worlds, ten.trajectories, stage, 1, 0, 0);
  auto moved = [&](const std::string& name) {
    const auto now = ten.policy->model->named_parameters()[name];
    return (now - before.at(name)).abs().max().item<double>();
  };
  EXPECT_NEAR(moved("tok_emb.weight"), 1e-2, 1e-3);
  EXPECT_NEAR(moved("type_pair_bias"), 1e-2, 1e-3);
  EXPECT_NEAR(moved("layers.0.qkv.weight"), 1e-4, 1e-5);
  EXPECT_NEAR(moved("cand_head.weight"), 1e-4, 1e-5);
}

TEST_F(MarvalTrain, BatchesHoldInstructionsOfAboutOneLength) {
  // 30 short instructions (10 tokens) and 10 long ones (40 tokens).
  std::vector<MarvalTrajectory> t(40);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i].tokens = std::make_shared<const std::vector<int>>(i < 30 ? 10 : 40, 5);
  }
  std::mt19937_64 rng(3);
  const MarvalBatchSampler bucketed(t, 16), mixed(t, 0);
  std::vector<int> drawn(t.size(), 0);
  int mixed_batches = 0;
  const int batches = 4000;
  for (int b = 0; b < batches; ++b) {
    const auto one = bucketed.draw(8, rng);
    ASSERT_EQ(one.size(), 8u);
    for (const auto e : one) {
      EXPECT_EQ(e < 30, one.front() < 30) << "a batch mixes lengths";
      ++drawn[e];
    }
    const auto any = mixed.draw(8, rng);
    mixed_batches += std::any_of(any.begin(), any.end(),
                                 [&](std::size_t e) { return (e < 30) != (any.front() < 30); });
  }
  // Every episode is still drawn about equally often: 8 * 4000 / 40 = 800 times.
  for (const int n : drawn) EXPECT_NEAR(n, 800, 120);
  EXPECT_GT(mixed_batches, batches / 2);
  EXPECT_TRUE(MarvalBatchSampler({}, 16).draw(8, rng).empty());
}

TEST_F(MarvalTrain, SettingsFiles) {
  const auto c = loadMarvalTrainConfig(testing::sourceDir() + "/configs/agents/marval_tiny.yaml");
  EXPECT_EQ(c.name, "marval_tiny");
  EXPECT_EQ(c.model.layers, 4);
  EXPECT_EQ(c.model.d_model, 128);
  EXPECT_TRUE(c.finetune.embeddings_only);
  EXPECT_FALSE(c.pretrain.embeddings_only);
  EXPECT_EQ(c.dagger_iterations, 1);
  EXPECT_DOUBLE_EQ(c.pretrain.table_lr_scale, 10.0);
  EXPECT_DOUBLE_EQ(c.finetune.table_lr_scale, 1.0);
  EXPECT_EQ(c.pretrain.bucket_tokens, 16);
  EXPECT_EQ(c.finetune.bucket_tokens, 0);
  auto bad = [&](const std::string& text, const std::string& what) {
    const std::string file = path("bad.yaml");
    std::ofstream(file) << text;
    try {
      loadMarvalTrainConfig(file);
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(what)) << text;
    }
  };
  bad("out: a.pt\nwork_dir: w\nmodel: {layerz: 3}\n", "model.layerz");
  bad("out: a.pt\nwork_dir: w\nmodel: {d_model: 100, heads: 3}\n", "model.heads");
  bad("out: a.pt\nwork_dir: w\npretrain: {lr: -1}\n", "pretrain.lr");
  bad("out: a.pt\nwork_dir: w\npretrain: {table_lr_scale: -1}\n", "pretrain.table_lr_scale");
  bad("out: a.pt\nwork_dir: w\nfeatures: {extractor: clip}\n", "features.extractor");
  bad("work_dir: w\n", "out");
  bad("out: a.pt\nwork_dir: w\nfinetune: {update: some}\n", "finetune.update");
  bad("out: a.pt\nwork_dir: w\npretrain: {bucket_tokens: 2.5}\n", "pretrain.bucket_tokens");
  bad("out: a.pt\nwork_dir: w\ndagger: {source: val}\n", "dagger.source");
  bad("out: a.pt\nwork_dir: w\ndagger: {references: some}\n", "dagger.references");
}

}  // namespace
}  // namespace navbridge::bridge
