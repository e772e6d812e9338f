#pragma once

// The MARVAL agent (agent/marval/model.h) behind `--agent marval:CHECKPOINT`. This header keeps
// libtorch out of its includers: a Policy (model, tokenizer, settings) is loaded once and shared
// read-only by every agent made from it, one per worker thread.

#include <memory>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "agent/marval/config.h"

namespace navbridge::agent::marval {

struct Policy;

/// Loads a checkpoint written by saveCheckpoint (agent/marval/checkpoint.h); InputError naming
/// the file when it is missing or not a MARVAL checkpoint.
std::shared_ptr<const Policy> loadPolicy(const std::string& path);
const FeatureSettings& policyFeatures(const Policy& policy);
/// The checkpoint's name ("marval_tiny") and parameter count, for logs.
std::string policyDescription(const Policy& policy);

/// An agent acting with `policy`: it tokenises the instruction at reset, keeps the history of
/// panoramas and actions, and at each step takes the candidate (or STOP) with the highest
/// combined logit. Needs views with features in every observation (InputError otherwise).
class MarvalAgent : public Agent {
 public:
  explicit MarvalAgent(std::shared_ptr<const Policy> policy);
  ~MarvalAgent() override;
  std::string name() const override { return "marval"; }
  void reset(const EpisodeStart& start) override;
  Action act(const Observation& obs) override;
  /// reset() with the instruction already tokenised (the trainer's roll-outs).
  void resetTokens(std::shared_ptr<const std::vector<int>> tokens);

 private:
  struct State;
  std::shared_ptr<const Policy> policy_;
  std::unique_ptr<State> state_;
};

}  // namespace navbridge::agent::marval
