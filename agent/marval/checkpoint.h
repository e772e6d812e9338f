#pragma once

// MARVAL checkpoints: one file (libtorch's archive format) with the model's parameters, its
// settings and the feature settings as JSON, and the SentencePiece model, so a checkpoint is
// all `--agent marval:FILE` needs.

#include <string>

#include <nlohmann/json.hpp>

#include "agent/marval/marval_agent.h"
#include "agent/marval/model.h"
#include "agent/marval/tokenizer.h"

namespace navbridge::agent::marval {

struct Policy {
  std::string name;
  ModelConfig config;
  FeatureSettings features;
  Tokenizer tokenizer;
  // Mutable: forward() is not const, but a loaded model in eval mode is only read.
  mutable MarvalModel model{nullptr};
  nlohmann::json info;  ///< training provenance (stages, steps, seed)
};

nlohmann::json modelConfigJson(const ModelConfig& c);
/// Reads model settings; every key is optional (defaults as ModelConfig); InputError naming
/// `source` and the key for a bad value.
ModelConfig modelConfigFromJson(const nlohmann::json& j, const std::string& source);

/// Writes the checkpoint atomically (a temporary file renamed into place).
void saveCheckpoint(const std::string& path, const Policy& policy);
/// Loads a checkpoint, the model in eval mode.
Policy loadCheckpoint(const std::string& path);

}  // namespace navbridge::agent::marval
