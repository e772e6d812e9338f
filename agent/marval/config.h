#pragma once

// MARVAL's settings that do not need libtorch: the model's sizes and the views it reads.

#include <string>

namespace navbridge::agent::marval {

struct ModelConfig {
  int d_model = 128;
  int layers = 4;
  int heads = 4;
  int ff = 512;
  int history_layers = 1;  ///< layers of the panorama encoder for the history
  double dropout = 0.1;
  int feature_size = 128;
  int vocab_size = 0;
  int max_text_tokens = 128;
  int max_history = 20;  ///< the most recent steps kept
  int progress_classes = 20;
  int rel_buckets = 32;  ///< T5 relative-position buckets (bidirectional)
  int rel_max_distance = 128;
};

/// How the views the model was trained on were rendered and encoded; eval renders the same.
struct FeatureSettings {
  std::string extractor = "semantic";  ///< bridge::makeFeatureExtractor spec
  int width = 112;
  int height = 112;
  double vfov_deg = 60.0;
  double camera_height_m = 1.25;  ///< the body the training views were rendered for
  /// Where the candidates were measured from in training (bridge::CandidateOrigin's names):
  /// "graph-camera"; checkpoints that do not say were trained with "body-camera".
  std::string candidates = "graph-camera";
};

}  // namespace navbridge::agent::marval
