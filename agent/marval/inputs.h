#pragma once

// What MARVAL reads at one step, before it becomes tensors: the instruction's tokens, the history
// (each earlier panorama and the action taken from it), the current panorama and the action
// candidates. The agent builds these from agent::Observation as it goes; the trainer builds them
// from the same observations along reference paths and DAgger roll-outs, so training and
// evaluation share one path from observation to input.

#include <memory>
#include <vector>

#include "agent/agent.h"

namespace navbridge::agent::marval {

constexpr int kViews = 36;

/// The 36 views of one panorama: features (36 x F, row-major) and direction bins.
struct Pano {
  std::vector<float> features;
  std::vector<int> abs_bin;  ///< 36
  std::vector<int> rel_bin;  ///< 36
};

/// One earlier step: the panorama seen there and the action taken from it.
struct PastStep {
  std::shared_ptr<const Pano> pano;
  std::vector<float> action;  ///< the chosen candidate's feature (F)
  int action_abs_bin = 0;
  int action_rel_bin = 0;
};

/// The candidates of a step (STOP not included; the model appends it).
struct CandidateSet {
  std::vector<float> features;  ///< count x F
  std::vector<int> abs_bin;
  std::vector<int> rel_bin;
  int count = 0;
};

/// One step's input, with the training targets when it is a training sample.
struct StepSample {
  std::shared_ptr<const std::vector<int>> tokens;
  std::vector<PastStep> history;  ///< oldest first
  std::shared_ptr<const Pano> pano;
  CandidateSet candidates;
  int target = -1;    ///< candidate index; candidates.count is STOP; -1 unknown
  int progress = -1;  ///< 0..progress_classes-1; -1 unknown
};

/// The panorama of `obs` (its 36 views, each with `feature_size` floats). Throws InputError
/// when the observation has no views or features of another size: MARVAL needs rendering.
std::shared_ptr<const Pano> panoOf(const Observation& obs, int feature_size);
/// The candidates of `obs`.
CandidateSet candidatesOf(const Observation& obs, int feature_size);
/// The history entry for taking candidate `k` of `obs` (whose panorama is `pano`).
PastStep pastStepOf(const Observation& obs, std::shared_ptr<const Pano> pano, int k);

/// MARVAL's masking for masked language modelling: each token (but the final </s>) is chosen
/// with probability `p`; every run of consecutive chosen tokens is replaced by one MASK token,
/// whose target is the run's first token. Returns the masked sequence; `targets` gets, per
/// position of it, the token to predict or -1. `u` gives uniform draws in [0, 1).
template <typename Uniform>
std::vector<int> maskSpans(const std::vector<int>& tokens, double p, int mask_id,
                           std::vector<int>& targets, Uniform&& u) {
  std::vector<int> out;
  targets.clear();
  bool in_span = false;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const bool last = i + 1 == tokens.size();
    const bool chosen = !last && u() < p;
    if (chosen && in_span) continue;
    in_span = chosen;
    out.push_back(chosen ? mask_id : tokens[i]);
    targets.push_back(chosen ? tokens[i] : -1);
  }
  return out;
}

}  // namespace navbridge::agent::marval
