// MARVAL checkpoints (agent/marval/checkpoint.h): a save/load round trip gives the same policy,
// the model settings' JSON, and bad files are input errors naming the file and field.

#include "agent/marval/checkpoint.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/core/error.h"
#include "tests/common/marval_fixtures.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::agent::marval {
namespace {

using ::testing::HasSubstr;
using testing::marval::corpus;
using testing::marval::makeSample;
using testing::marval::smallConfig;
using testing::marval::tokenizer;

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
  // The folder is created; the temporary file is renamed into place.
  const std::string file = path("sub/dir/m.pt");
  saveCheckpoint(file, p);
  EXPECT_TRUE(std::filesystem::is_regular_file(file));
  EXPECT_FALSE(std::filesystem::exists(file + ".tmp"));
  const auto q = loadPolicy(file);
  EXPECT_EQ(q->name, "tiny_test");
  EXPECT_EQ(q->features.extractor, "builtin");
  EXPECT_EQ(q->features.width, 64);
  EXPECT_EQ(policyFeatures(*q).width, 64);
  EXPECT_EQ(q->features.candidates, "graph-camera");  // written by this version
  EXPECT_EQ(q->config.d_model, 32);
  EXPECT_EQ(q->info["seed"], 4);
  EXPECT_FALSE(q->model->is_training());
  EXPECT_EQ(q->tokenizer.encode(corpus()[0], 64), p.tokenizer.encode(corpus()[0], 64));
  const StepSample s = makeSample(corpus()[1], 2, 3, 0.4f);
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(torch::equal(p.model->forward(collate({&s}, p.config)).combined_logits,
                           q->model->forward(collate({&s}, q->config)).combined_logits));
  EXPECT_THAT(policyDescription(*q), HasSubstr("tiny_test ("));
  EXPECT_THAT(policyDescription(*q), HasSubstr("parameters, 2 layers, width 32"));
}

TEST_F(MarvalCheckpoint, AVocabularyUnlikeTheTokenizersIsNamed) {
  if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  ModelConfig config = smallConfig();
  config.vocab_size = tokenizer().vocabSize() + 1;
  const FeatureSettings features;
  Policy p{"mismatch",
           config,
           features,
           Tokenizer::fromSerialized(tokenizer().serialized(), "t"),
           MarvalModel(config),
           nlohmann::json::object()};
  saveCheckpoint(path("m.pt"), p);
  try {
    loadPolicy(path("m.pt"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path("m.pt"));
    EXPECT_EQ(e.field(), "model.vocab_size");
  }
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

TEST(MarvalModelConfig, JsonRoundTripsAndBadValuesNameTheKey) {
  ModelConfig c = smallConfig();
  c.max_history = 7;
  c.dropout = 0.25;
  const ModelConfig back = modelConfigFromJson(modelConfigJson(c), "m.pt");
  EXPECT_EQ(modelConfigJson(back), modelConfigJson(c));
  // Every key is optional.
  EXPECT_EQ(modelConfigJson(modelConfigFromJson(nlohmann::json::object(), "m.pt")),
            modelConfigJson(ModelConfig{}));
  const auto fieldOf = [](const nlohmann::json& j) {
    try {
      modelConfigFromJson(j, "m.pt");
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), "m.pt");
      return e.field() + ": " + e.message();
    }
    return std::string("no error");
  };
  EXPECT_EQ(fieldOf({{"heads", 0}}), "heads: expected an integer >= 1");
  EXPECT_EQ(fieldOf({{"d_model", "wide"}}), "d_model: expected an integer >= 1");
  EXPECT_EQ(fieldOf({{"layers", 2.5}}), "layers: expected an integer >= 1");
  EXPECT_EQ(fieldOf({{"max_text_tokens", 1}}), "max_text_tokens: expected an integer >= 2");
  EXPECT_EQ(fieldOf({{"dropout", 1.0}}), "dropout: expected a number in [0, 1)");
  EXPECT_EQ(fieldOf({{"dropout", -0.1}}), "dropout: expected a number in [0, 1)");
  EXPECT_EQ(fieldOf(nlohmann::json::array()), "model: expected an object");
  EXPECT_EQ(fieldOf({{"max_history", 0}, {"vocab_size", 0}}), "no error");
}

}  // namespace
}  // namespace navbridge::agent::marval
