#include "agent/marval/marval_agent.h"

#include <vector>

#include "agent/marval/checkpoint.h"
#include "agent/marval/inputs.h"

namespace navbridge::agent::marval {

struct MarvalAgent::State {
  StepSample sample;
};

MarvalAgent::MarvalAgent(std::shared_ptr<const Policy> policy)
    : policy_(std::move(policy)), state_(std::make_unique<State>()) {}

MarvalAgent::~MarvalAgent() = default;

void MarvalAgent::reset(const EpisodeStart& start) {
  resetTokens(std::make_shared<const std::vector<int>>(
      policy_->tokenizer.encode(start.instruction, policy_->config.max_text_tokens)));
}

void MarvalAgent::resetTokens(std::shared_ptr<const std::vector<int>> tokens) {
  state_->sample = {};
  state_->sample.tokens = std::move(tokens);
}

Action MarvalAgent::act(const Observation& obs) {
  StepSample& s = state_->sample;
  const int f = policy_->config.feature_size;
  s.pano = panoOf(obs, f);
  s.candidates = candidatesOf(obs, f);
  int choice = s.candidates.count;
  {
    torch::NoGradGuard no_grad;
    const Batch batch = collate({&s}, policy_->config);
    const Output out = policy_->model->forward(batch);
    choice = static_cast<int>(out.combined_logits.argmax(1).item<std::int64_t>());
  }
  if (choice >= s.candidates.count) return Action::Stop();
  s.history.push_back(pastStepOf(obs, s.pano, choice));
  return Action::MoveTo(choice);
}

}  // namespace navbridge::agent::marval
