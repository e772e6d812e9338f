// The MARVAL agent (agent/marval/marval_agent.h): it takes the candidate (or STOP) with the
// model's highest combined logit, keeps the history of its steps until the next reset, and
// needs views in every observation.

#include "agent/marval/marval_agent.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>

#include "agent/marval/checkpoint.h"
#include "sim/core/error.h"
#include "tests/common/marval_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::agent::marval {
namespace {

using ::testing::HasSubstr;
using testing::marval::corpus;
using testing::marval::makeObservation;
using testing::marval::smallConfig;
using testing::marval::tokenizer;

std::shared_ptr<const Policy> smallPolicy() {
  torch::manual_seed(11);
  ModelConfig config = smallConfig();
  config.vocab_size = tokenizer().vocabSize();
  const FeatureSettings features;
  auto p = std::make_shared<Policy>(Policy{"small", config, features,
                                           Tokenizer::fromSerialized(tokenizer().serialized(), "t"),
                                           MarvalModel(config), nlohmann::json::object()});
  p->model->eval();
  return p;
}

// The action the model chooses for `s` (argmax of the combined logits; the last slot is STOP).
Action modelChoice(const Policy& p, const StepSample& s) {
  torch::NoGradGuard no_grad;
  const Output out = p.model->forward(collate({&s}, p.config));
  const int k = static_cast<int>(out.combined_logits.argmax(1).item<std::int64_t>());
  return k >= s.candidates.count ? Action::Stop() : Action::MoveTo(k);
}

class MarvalAgentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
    policy_ = smallPolicy();
  }
  std::shared_ptr<const Policy> policy_;
};

TEST_F(MarvalAgentTest, ChoosesTheHighestCombinedLogitWithItsHistory) {
  MarvalAgent agent(policy_);
  EXPECT_EQ(agent.name(), "marval");
  auto tokens = std::make_shared<const std::vector<int>>(
      policy_->tokenizer.encode(corpus()[2], policy_->config.max_text_tokens));
  agent.resetTokens(tokens);
  // The same steps built by hand: the history grows by each move taken.
  StepSample expected;
  expected.tokens = tokens;
  for (int step = 0; step < 4; ++step) {
    const Observation obs =
        makeObservation(3 + step % 2, 0.7 * step, 8, 0.1f * static_cast<float>(step));
    expected.pano = panoOf(obs, 8);
    expected.candidates = candidatesOf(obs, 8);
    const Action want = modelChoice(*policy_, expected);
    const Action got = agent.act(obs);
    ASSERT_EQ(got.stop, want.stop) << "step " << step;
    ASSERT_EQ(got.candidate, want.candidate) << "step " << step;
    if (!got.stop) expected.history.push_back(pastStepOf(obs, expected.pano, got.candidate));
  }
}

TEST_F(MarvalAgentTest, ResetTokenisesTheInstructionAndForgetsTheHistory) {
  const Observation a = makeObservation(3, 0.0, 8, 0.5f);
  const Observation b = makeObservation(4, 1.0, 8, 0.2f);
  MarvalAgent agent(policy_);
  agent.reset({"1_0", "scan", corpus()[0], "v", 0.0, 1});
  const Action first_a = agent.act(a);
  const Action first_b = agent.act(b);
  // After a reset the agent acts as a fresh one, and as one given the instruction's tokens.
  agent.reset({"1_0", "scan", corpus()[0], "v", 0.0, 1});
  MarvalAgent fresh(policy_);
  fresh.resetTokens(std::make_shared<const std::vector<int>>(
      policy_->tokenizer.encode(corpus()[0], policy_->config.max_text_tokens)));
  for (MarvalAgent* x : {&agent, &fresh}) {
    const Action again_a = x->act(a);
    const Action again_b = x->act(b);
    EXPECT_EQ(again_a.stop, first_a.stop);
    EXPECT_EQ(again_a.candidate, first_a.candidate);
    EXPECT_EQ(again_b.stop, first_b.stop);
    EXPECT_EQ(again_b.candidate, first_b.candidate);
  }
}

TEST_F(MarvalAgentTest, ObservationsWithoutViewsOrWithOtherFeaturesAreInputErrors) {
  MarvalAgent agent(policy_);
  agent.reset({"1_0", "scan", corpus()[1], "v", 0.0, 1});
  Observation bare = makeObservation(3, 0.0, 8, 0.5f);
  bare.views.clear();
  EXPECT_THROW(agent.act(bare), InputError);
  EXPECT_THROW(agent.act(makeObservation(3, 0.0, 16, 0.5f)), InputError);
}

TEST(MarvalAgentBundled, TheBundledCheckpointActs) {
  if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  const auto policy = loadPolicy(testing::sourceDir() + "/agent/models/marval_tiny.pt");
  EXPECT_THAT(policyDescription(*policy), HasSubstr("parameters"));
  // Trained before the candidate rule was a setting: from the body's camera.
  EXPECT_EQ(policy->features.candidates, "body-camera");
  MarvalAgent agent(policy);
  agent.reset({"1_0", "scan", corpus()[3], "v", 0.0, 1});
  const Action act = agent.act(makeObservation(3, 0.0, policy->config.feature_size, 0.3f));
  EXPECT_TRUE(act.stop || (act.candidate >= 0 && act.candidate < 3));
}

}  // namespace
}  // namespace navbridge::agent::marval
