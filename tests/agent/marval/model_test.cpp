// MARVAL's model (agent/marval/model.h): batch and output shapes, padding, what changes the
// outputs, the relative position biases and the lookup tables.

#include "agent/marval/model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "tests/common/marval_fixtures.h"

namespace navbridge::agent::marval {
namespace {

using testing::marval::corpus;
using testing::marval::makeSample;
using testing::marval::smallConfig;
using testing::marval::testTokens;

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

}  // namespace
}  // namespace navbridge::agent::marval
