#pragma once

// MARVAL (Kamath et al., CVPR 2023, "Approach"): one transformer encoder over one multimodal
// sequence, no attention mask,
//
//   [instruction tokens] [history] [36 current views] [candidates + STOP] [CLS]
//
// - every image feature gets a learned absolute- and a relative-direction embedding (37 bins,
//   agent/directions.h; STOP has bin 36 in both);
// - each history entry is an earlier panorama, its 36 views compressed to one vector by a
//   separate small transformer and mean-pooled, added to the embedding of the action taken;
// - attention logits get a learned bias for each pair of input types, and T5-style relative
//   position biases inside the instruction and inside the history;
// - heads: constrained action (a learned projection of each candidate's output), unconstrained
//   action (an MLP on CLS over 36 relative directions + STOP), combined with equal weight;
//   progress (an MLP on CLS, 20 classes); masked language modelling (on the token outputs,
//   weights tied to the token embeddings).
//
// Padding (shorter instructions, histories, candidate sets in a batch) is masked out of the
// attention keys; that is the only mask. docs/marval.md has the details.

#include <torch/torch.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "agent/marval/config.h"
#include "agent/marval/inputs.h"

namespace navbridge::agent::marval {

/// Input type ids (for the type-pair attention biases).
enum InputType : int { kText = 0, kHistory = 1, kView = 2, kCandidate = 3, kCls = 4, kTypes = 5 };

/// A batch of steps as tensors. K counts the STOP slot.
struct Batch {
  torch::Tensor text;         ///< [B, T] int64
  torch::Tensor text_valid;   ///< [B, T] bool
  torch::Tensor mlm_target;   ///< [B, T] int64, -100 where nothing is predicted
  torch::Tensor panos;        ///< [P, 36, F] the distinct history panoramas
  torch::Tensor pano_abs;     ///< [P, 36]
  torch::Tensor pano_rel;     ///< [P, 36]
  torch::Tensor hist_pano;    ///< [B, H] index into panos
  torch::Tensor hist_action;  ///< [B, H, F]
  torch::Tensor hist_abs;     ///< [B, H]
  torch::Tensor hist_rel;     ///< [B, H]
  torch::Tensor hist_valid;   ///< [B, H] bool
  torch::Tensor views;        ///< [B, 36, F]
  torch::Tensor view_abs;     ///< [B, 36]
  torch::Tensor view_rel;     ///< [B, 36]
  torch::Tensor cand;         ///< [B, K, F]
  torch::Tensor cand_abs;     ///< [B, K]
  torch::Tensor cand_rel;     ///< [B, K]
  torch::Tensor cand_valid;   ///< [B, K] bool
  torch::Tensor stop_index;   ///< [B] the STOP slot of each row
  torch::Tensor target;       ///< [B] candidate index (STOP = stop_index), -100 unknown
  torch::Tensor unc_target;   ///< [B] relative bin of the target (36 STOP), -100 unknown
  torch::Tensor progress;     ///< [B] class, -100 unknown
  std::int64_t size() const { return text.size(0); }
};

struct MlmOptions {
  double probability = 0.0;  ///< 0: no masking
  std::mt19937_64* rng = nullptr;
};

/// Stacks samples into a batch (histories longer than config.max_history keep their most
/// recent steps). History panoramas shared by several samples (the same shared_ptr) are
/// encoded once.
Batch collate(const std::vector<const StepSample*>& samples, const ModelConfig& config,
              const MlmOptions& mlm = {});

struct Output {
  torch::Tensor cand_logits;      ///< [B, K], -inf on padding
  torch::Tensor unc_logits;       ///< [B, 37]
  torch::Tensor combined_logits;  ///< [B, K]: 0.5 (constrained + unconstrained at each bin)
  torch::Tensor progress_logits;  ///< [B, classes]
  torch::Tensor mlm_logits;       ///< [B, T, V]
};

struct Losses {
  torch::Tensor total;
  double action = 0.0, unconstrained = 0.0, progress = 0.0, mlm = 0.0;
  double accuracy = 0.0;  ///< of the combined logits, over rows with a target
  std::int64_t rows = 0;
};

class MarvalModelImpl : public torch::nn::Module {
 public:
  explicit MarvalModelImpl(const ModelConfig& config);
  Output forward(const Batch& batch);
  /// The paper's losses: constrained and unconstrained action, progress, and MLM where the
  /// batch has MLM targets.
  Losses losses(const Batch& batch, const Output& out) const;
  const ModelConfig& config() const { return config_; }
  /// The token embeddings (what fine-tuning updates).
  torch::nn::Embedding& tokenEmbedding() { return tok_emb_; }
  /// Per-float mean and standard deviation of the image features: every feature is
  /// standardised with them before its projection (saved with the parameters). The trainer
  /// sets them from its training views; the defaults (0, 1) leave features as they are.
  void setFeatureStatistics(const torch::Tensor& mean, const torch::Tensor& std);

 private:
  torch::Tensor embedFeatures(const torch::Tensor& f, const torch::Tensor& abs_bin,
                              const torch::Tensor& rel_bin);
  torch::Tensor relativeBias(const torch::Tensor& table, std::int64_t n) const;

  ModelConfig config_;
  torch::nn::Embedding tok_emb_{nullptr}, abs_emb_{nullptr}, rel_emb_{nullptr}, type_emb_{nullptr};
  torch::nn::Linear feat_proj_{nullptr};
  torch::nn::LayerNorm feat_norm_{nullptr};
  torch::Tensor cls_, type_pair_bias_, text_rel_bias_, hist_rel_bias_;
  torch::Tensor feat_mean_, feat_std_;  // buffers [F]
  torch::nn::ModuleList layers_{nullptr}, pano_layers_{nullptr};
  torch::nn::LayerNorm final_norm_{nullptr}, pano_norm_{nullptr};
  torch::nn::Linear cand_head_{nullptr};
  torch::nn::Sequential unc_head_{nullptr}, progress_head_{nullptr};
  torch::nn::Dropout dropout_{nullptr};
};
TORCH_MODULE(MarvalModel);

/// Whether the parameter called `name` (as named_parameters() names it) is a lookup table: an
/// embedding (token, direction, type, CLS) or an attention-bias table.
bool isLookupTable(const std::string& name);

/// The T5 bucket of relative position `rel` (key minus query), bidirectional.
int relativePositionBucket(int rel, int buckets, int max_distance);

/// The starting value of the T5 relative-position biases [buckets, heads]: ALiBi's (Press et
/// al., 2022) distance penalty, -slope_h * distance with slopes 2^(-8 (h + 1) / heads), so that
/// attention over the instruction sees word order from the first step instead of learning it
/// from zero.
torch::Tensor localityBias(const ModelConfig& config);

}  // namespace navbridge::agent::marval
