// MARVAL's model, inputs, tokenizer and checkpoints (agent/marval/): shapes, masking, the
// direction binning, save/load.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "agent/directions.h"
#include "agent/marval/checkpoint.h"
#include "agent/marval/inputs.h"
#include "agent/marval/model.h"
#include "agent/marval/threads.h"
#include "agent/marval/tokenizer.h"
#include "bridge/episode/observations.h"
#include "sim/core/error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::agent::marval {
namespace {

using ::testing::HasSubstr;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

const std::vector<std::string>& corpus() {
  static const std::vector<std::string> c = {
      "Turn left, walk past the blue sofa on your right, exit the living room.",
      "Leave the bedroom, cross the hallway and go into the kitchen. Wait next to the white "
      "fridge.",
      "Make your way past the green plant to the kitchen, then stop in front of the stove.",
      "Go up the stairs and stop by the red chair in the office.",
      "Walk straight, turn right at the table and stop next to the grey bookshelf."};
  return c;
}

const Tokenizer& tokenizer() {
  static const Tokenizer t = Tokenizer::train(corpus(), 80);
  return t;
}

// An observation with `n` candidates, views with features f(view, i) and the bins the runner
// gives them (bridge::setViewDirection), at heading `heading`.
Observation makeObservation(int n, double heading, int feature_size, float base) {
  Observation obs;
  obs.heading_rad = heading;
  obs.views.resize(kViews);
  for (int k = 0; k < kViews; ++k) {
    bridge::setViewDirection(k, heading, 0.0, obs.views[static_cast<std::size_t>(k)]);
    auto& f = obs.views[static_cast<std::size_t>(k)].feature;
    for (int i = 0; i < feature_size; ++i) f.push_back(base + 0.01f * static_cast<float>(k + i));
  }
  for (int c = 0; c < n; ++c) {
    Candidate cand;
    cand.viewpoint_id = "v" + std::to_string(c);
    cand.rel_heading_rad = (-90.0 + 60.0 * c) * kDeg;
    cand.heading_rad = std::fmod(heading + cand.rel_heading_rad + 4 * M_PI, 2 * M_PI);
    cand.direction_bin = directionBin(cand.heading_rad, 0.0);
    cand.rel_direction_bin = directionBin(cand.rel_heading_rad, 0.0);
    for (int i = 0; i < feature_size; ++i)
      cand.feature.push_back(base - 0.02f * static_cast<float>(c + i));
    obs.candidates.push_back(cand);
  }
  return obs;
}

// Token ids for the model tests, which need ids, not SentencePiece (so they also run in
// sanitizer builds, where the tokenizer is unavailable): each word hashed into [4, vocab),
// then </s>.
constexpr int kTestVocab = 48;
std::vector<int> testTokens(const std::string& text) {
  std::vector<int> ids;
  std::istringstream words(text);
  for (std::string w; words >> w;) {
    ids.push_back(4 + static_cast<int>(std::hash<std::string>{}(w) % (kTestVocab - 4)));
  }
  ids.push_back(Tokenizer::kEos);
  return ids;
}

ModelConfig smallConfig() {
  ModelConfig c;
  c.d_model = 32;
  c.layers = 2;
  c.heads = 4;
  c.ff = 64;
  c.feature_size = 8;
  c.dropout = 0.0;
  c.vocab_size = kTestVocab;
  return c;
}

// A sample with `history` earlier steps and `n` candidates.
StepSample makeSample(const std::string& text, int history, int n, float base) {
  StepSample s;
  s.tokens = std::make_shared<const std::vector<int>>(testTokens(text));
  for (int h = 0; h < history; ++h) {
    const Observation past = makeObservation(3, 0.5 * h, 8, base + static_cast<float>(h));
    s.history.push_back(pastStepOf(past, panoOf(past, 8), h % 3));
  }
  const Observation obs = makeObservation(n, 1.0, 8, base);
  s.pano = panoOf(obs, 8);
  s.candidates = candidatesOf(obs, 8);
  s.target = n;  // STOP
  s.progress = 7;
  return s;
}

TEST(MarvalDirections, RelativeBinsSnapToTheNearestOfThe36) {
  EXPECT_EQ(directionBin(0.0, 0.0), 12);          // ahead, horizon
  EXPECT_EQ(directionBin(29.0 * kDeg, 0.0), 13);  // nearest 30 deg to the right
  EXPECT_EQ(directionBin(14.9 * kDeg, 0.0), 12);
  EXPECT_EQ(directionBin(15.0 * kDeg, 0.0), 13);        // halfway rounds up
  EXPECT_EQ(directionBin(-90.0 * kDeg, 0.0), 12 + 9);   // left = 270 deg
  EXPECT_EQ(directionBin(-14.0 * kDeg, 0.0), 12);       // just left of ahead
  EXPECT_EQ(directionBin(-16.0 * kDeg, 0.0), 12 + 11);  // nearer 330 deg
  EXPECT_EQ(directionBin(M_PI, 0.0), 12 + 6);           // behind
  EXPECT_EQ(directionBin(0.0, 20.0 * kDeg), 24);        // above
  EXPECT_EQ(directionBin(0.0, -20.0 * kDeg), 0);        // below
  EXPECT_EQ(directionBin(0.0, 15.0 * kDeg), 12);        // 15 deg is still the horizon
  EXPECT_EQ(kStopDirectionBin, 36);
  EXPECT_EQ(kDirectionBins, 37);
}

TEST(MarvalDirections, ViewBinsAreRelativeToTheAgentsHeading) {
  // Facing 90 degrees (east): view 3 (heading 90, horizon: index 15) is straight ahead.
  const Observation obs = makeObservation(2, 90.0 * kDeg, 8, 0.0f);
  const auto pano = panoOf(obs, 8);
  EXPECT_EQ(pano->abs_bin[15], 15);
  EXPECT_EQ(pano->rel_bin[15], 12);
  EXPECT_EQ(pano->rel_bin[12], 12 + 9);  // view heading 0 is 90 deg to the left
  EXPECT_EQ(pano->rel_bin[24 + 3], 24);  // above, ahead
  const CandidateSet c = candidatesOf(obs, 8);
  EXPECT_EQ(c.rel_bin[0], 12 + 9);   // -90 deg
  EXPECT_EQ(c.abs_bin[0], 12);       // 90 - 90 = 0 deg
  EXPECT_EQ(c.rel_bin[1], 12 + 11);  // -30 deg
}

TEST(MarvalInputs, ObservationsWithoutViewsAreAnInputError) {
  Observation obs = makeObservation(2, 0.0, 8, 0.0f);
  obs.views.clear();
  EXPECT_THROW(panoOf(obs, 8), InputError);
  Observation wrong = makeObservation(2, 0.0, 8, 0.0f);
  EXPECT_THROW(panoOf(wrong, 16), InputError);
}

TEST(MarvalMasking, SpansBecomeOneMaskTokenAndPredictTheirFirstToken) {
  const std::vector<int> tokens = {10, 11, 12, 13, 14, 15, 1};
  // Chosen: 11, 12 (one span), 14; never the final </s>.
  const std::vector<double> draws = {0.9, 0.1, 0.1, 0.9, 0.1, 0.9, 0.0};
  std::size_t i = 0;
  std::vector<int> targets;
  const auto masked =
      maskSpans(tokens, 0.15, Tokenizer::kMask, targets, [&] { return draws[i++]; });
  EXPECT_EQ(masked, (std::vector<int>{10, 3, 13, 3, 15, 1}));
  EXPECT_EQ(targets, (std::vector<int>{-1, 11, -1, 14, -1, -1}));
}

TEST(MarvalMasking, AboutFifteenPercentOfTokensAreChosen) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<int> tokens(20000, 7);
  tokens.back() = Tokenizer::kEos;
  // Count the chosen tokens by masking distinct tokens (no two in a span look alike).
  for (std::size_t k = 0; k < tokens.size() - 1; ++k) tokens[k] = static_cast<int>(10 + k);
  int chosen = 0;
  std::vector<int> targets;
  std::size_t calls = 0;
  maskSpans(tokens, 0.15, Tokenizer::kMask, targets, [&] {
    ++calls;
    const double x = u(rng);
    chosen += x < 0.15 ? 1 : 0;
    return x;
  });
  EXPECT_EQ(calls, tokens.size() - 1);
  EXPECT_NEAR(static_cast<double>(chosen) / static_cast<double>(calls), 0.15, 0.01);
}

TEST(MarvalTokenizer, EncodesWithEosAndKeepsItsSpecialPieces) {
  if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  const Tokenizer& t = tokenizer();
  const auto ids = t.encode("Turn left at the blue sofa.", 64);
  ASSERT_FALSE(ids.empty());
  EXPECT_EQ(ids.back(), Tokenizer::kEos);
  for (int id : ids) EXPECT_LT(id, t.vocabSize());
  EXPECT_EQ(t.encode("TURN LEFT", 64), t.encode("turn left", 64));  // lower-cased
  const auto cut = t.encode(corpus()[1], 5);
  EXPECT_EQ(cut.size(), 5u);
  EXPECT_EQ(cut.back(), Tokenizer::kEos);
  const Tokenizer back = Tokenizer::fromSerialized(t.serialized(), "test");
  EXPECT_EQ(back.encode(corpus()[2], 64), t.encode(corpus()[2], 64));
  EXPECT_THROW(Tokenizer::fromSerialized("not a model", "x.pt"), InputError);
  EXPECT_THROW(Tokenizer::train({"", ""}, 50), InputError);
}

TEST(MarvalModel, BatchAndOutputShapes) {
  torch::manual_seed(1);
  const ModelConfig config = smallConfig();
  MarvalModel model(config);
  model->eval();
  const StepSample a = makeSample(corpus()[0], 0, 2, 0.1f);
  const StepSample b = makeSample(corpus()[1], 3, 5, 0.2f);
  StepSample c = makeSample(corpus()[2], 1, 1, 0.3f);
  c.history.push_back(b.history[0]);  // shared with b: encoded once
  const Batch batch = collate({&a, &b, &c}, config);
  const std::int64_t t =
      static_cast<std::int64_t>(std::max({a.tokens->size(), b.tokens->size(), c.tokens->size()}));
  EXPECT_EQ(batch.text.sizes(), (std::vector<std::int64_t>{3, t}));
  EXPECT_EQ(batch.hist_pano.sizes(), (std::vector<std::int64_t>{3, 3}));
  EXPECT_EQ(batch.panos.size(0), 3 + 1);  // b's three, c's own; the shared one once
  EXPECT_EQ(batch.views.sizes(), (std::vector<std::int64_t>{3, 36, 8}));
  EXPECT_EQ(batch.cand.sizes(), (std::vector<std::int64_t>{3, 6, 8}));  // 5 + STOP
  EXPECT_EQ(batch.stop_index[0].item<std::int64_t>(), 2);
  EXPECT_EQ(batch.cand_abs[0][2].item<std::int64_t>(), kStopDirectionBin);
  EXPECT_EQ(batch.cand_rel[0][2].item<std::int64_t>(), kStopDirectionBin);
  EXPECT_EQ(batch.cand_valid[0].sum().item<std::int64_t>(), 3);
  EXPECT_EQ(batch.unc_target[0].item<std::int64_t>(), kStopDirectionBin);
  const Output out = model->forward(batch);
  EXPECT_EQ(out.cand_logits.sizes(), (std::vector<std::int64_t>{3, 6}));
  EXPECT_EQ(out.unc_logits.sizes(), (std::vector<std::int64_t>{3, 37}));
  EXPECT_EQ(out.combined_logits.sizes(), (std::vector<std::int64_t>{3, 6}));
  EXPECT_EQ(out.progress_logits.sizes(), (std::vector<std::int64_t>{3, 20}));
  EXPECT_FALSE(out.mlm_logits.defined());  // no masking asked for
  // Padding candidates can never be chosen.
  EXPECT_TRUE(std::isinf(out.combined_logits[0][5].item<float>()));
  const Losses l = model->losses(batch, out);
  EXPECT_EQ(l.rows, 3);
  EXPECT_TRUE(std::isfinite(l.total.item<double>()));

  std::mt19937_64 rng(5);
  const Batch masked = collate({&a, &b}, config, {0.5, &rng});
  const Output mo = model->forward(masked);
  ASSERT_TRUE(mo.mlm_logits.defined());
  EXPECT_EQ(mo.mlm_logits.size(2), config.vocab_size);
  EXPECT_GT(model->losses(masked, mo).mlm, 0.0);
}

TEST(MarvalModel, PaddingDoesNotChangeAStepsOutputs) {
  // Alone or batched with longer instructions, histories and candidate sets, a step gets the
  // same logits: padding is masked out of the attention keys.
  torch::manual_seed(2);
  const ModelConfig config = smallConfig();
  MarvalModel model(config);
  model->eval();
  torch::NoGradGuard no_grad;
  const StepSample a = makeSample(corpus()[3], 1, 2, 0.1f);
  const StepSample b = makeSample(corpus()[1], 4, 6, 0.2f);
  const Output alone = model->forward(collate({&a}, config));
  const Output both = model->forward(collate({&b, &a}, config));
  const auto k = alone.combined_logits.size(1);
  EXPECT_TRUE(torch::allclose(alone.combined_logits[0], both.combined_logits[1].narrow(0, 0, k),
                              1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(alone.progress_logits[0], both.progress_logits[1], 1e-4, 1e-5));
}

TEST(MarvalModel, TheHistoryAndTheInstructionChangeTheOutputs) {
  torch::manual_seed(3);
  const ModelConfig config = smallConfig();
  MarvalModel model(config);
  model->eval();
  torch::NoGradGuard no_grad;
  const StepSample a = makeSample(corpus()[0], 2, 3, 0.1f);
  StepSample no_history = a;
  no_history.history.clear();
  StepSample other_text = a;
  other_text.tokens = std::make_shared<const std::vector<int>>(testTokens(corpus()[4]));
  const auto base = model->forward(collate({&a}, config)).combined_logits;
  EXPECT_FALSE(
      torch::allclose(base, model->forward(collate({&no_history}, config)).combined_logits));
  EXPECT_FALSE(
      torch::allclose(base, model->forward(collate({&other_text}, config)).combined_logits));
}

TEST(MarvalModel, RelativeBiasesStartAsADistancePenalty) {
  ModelConfig c;
  c.heads = 4;
  c.vocab_size = 16;  // no tokenizer needed
  const torch::Tensor bias = localityBias(c);
  ASSERT_EQ(bias.sizes(), (std::vector<std::int64_t>{c.rel_buckets, c.heads}));
  auto at = [&](int rel, int head) {
    return bias[relativePositionBucket(rel, c.rel_buckets, c.rel_max_distance)][head]
        .item<double>();
  };
  for (int h = 0; h < c.heads; ++h) {
    const double slope = std::pow(2.0, -8.0 * (h + 1) / c.heads);
    EXPECT_DOUBLE_EQ(at(0, h), 0.0);
    // Exact buckets: the penalty is the distance times the head's slope, on both sides.
    EXPECT_NEAR(at(3, h), -3 * slope, 1e-6);
    EXPECT_NEAR(at(-5, h), -5 * slope, 1e-6);
    // Logarithmic buckets: farther is penalised more, never more than the distance says.
    EXPECT_LT(at(60, h), at(12, h));
    EXPECT_GE(at(60, h), -60 * slope - 1e-6);
  }
  EXPECT_LT(at(10, 0), at(10, 3));  // the first head is the most local
  // A new model starts with it, in the text and in the history.
  MarvalModel model(c);
  const auto params = model->named_parameters();
  EXPECT_TRUE(torch::equal(params["text_rel_bias"], bias));
  EXPECT_TRUE(torch::equal(params["hist_rel_bias"], bias));
}

TEST(MarvalModel, LookupTablesAreNamedAsTheModelNamesThem) {
  ModelConfig c;
  c.vocab_size = 16;
  MarvalModel model(c);
  int tables = 0;
  for (const auto& p : model->named_parameters()) tables += isLookupTable(p.key()) ? 1 : 0;
  EXPECT_EQ(tables, 8);  // 4 embeddings, CLS, 3 bias tables
  EXPECT_FALSE(isLookupTable("layers.0.qkv.weight"));
}

TEST(MarvalThreads, SetsLibtorchsThreads) {
  setComputeThreads(2, 1);
  EXPECT_EQ(torch::get_num_threads(), 2);
  setComputeThreads(1, 1);
  EXPECT_EQ(torch::get_num_threads(), 1);
}

class MarvalCheckpoint : public testing::TempDirTest {};

TEST_F(MarvalCheckpoint, SaveLoadRoundTrip) {
  if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  torch::manual_seed(4);
  FeatureSettings features;
  features.extractor = "builtin";
  features.width = 64;
  ModelConfig config = smallConfig();
  config.vocab_size = tokenizer().vocabSize();
  Policy p{"tiny_test",
           config,
           features,
           Tokenizer::fromSerialized(tokenizer().serialized(), "t"),
           MarvalModel(config),
           {{"seed", 4}}};
  p.model->eval();
  const std::string file = path("m.pt");
  saveCheckpoint(file, p);
  const auto q = loadPolicy(file);
  EXPECT_EQ(q->name, "tiny_test");
  EXPECT_EQ(q->features.extractor, "builtin");
  EXPECT_EQ(q->features.width, 64);
  EXPECT_EQ(q->config.d_model, 32);
  EXPECT_EQ(q->info["seed"], 4);
  EXPECT_EQ(q->tokenizer.encode(corpus()[0], 64), p.tokenizer.encode(corpus()[0], 64));
  const StepSample s = makeSample(corpus()[1], 2, 3, 0.4f);
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(torch::equal(p.model->forward(collate({&s}, p.config)).combined_logits,
                           q->model->forward(collate({&s}, q->config)).combined_logits));
  EXPECT_THAT(policyDescription(*q), HasSubstr("tiny_test"));

  // The agent: STOP or a candidate, with the history it keeps.
  MarvalAgent agent(q);
  agent.reset({"1_0", "scan", corpus()[0], "v", 0.0, 1});
  const Observation obs = makeObservation(3, 0.0, 8, 0.5f);
  const Action a = agent.act(obs);
  EXPECT_TRUE(a.stop || (a.candidate >= 0 && a.candidate < 3));
  Observation bad = obs;
  bad.views.clear();
  EXPECT_THROW(agent.act(bad), InputError);
}

TEST_F(MarvalCheckpoint, BadFilesAreInputErrors) {
  try {
    loadPolicy(path("missing.pt"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not found"));
  }
  std::ofstream(path("junk.pt")) << "this is not a checkpoint";
  try {
    loadPolicy(path("junk.pt"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not a MARVAL checkpoint"));
  }
}

}  // namespace
}  // namespace navbridge::agent::marval
