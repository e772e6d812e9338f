#pragma once

// Inputs for MARVAL's tests (agent/marval/): a small instruction corpus and its tokenizer,
// observations with features, token ids that need no SentencePiece, a small model and its step
// samples.

#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "agent/directions.h"
#include "agent/marval/inputs.h"
#include "agent/marval/model.h"
#include "agent/marval/tokenizer.h"
#include "bridge/episode/observations.h"

namespace navbridge::testing::marval {

using agent::Candidate;
using agent::Observation;
using agent::marval::kViews;
using agent::marval::ModelConfig;
using agent::marval::StepSample;
using agent::marval::Tokenizer;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

inline const std::vector<std::string>& corpus() {
  static const std::vector<std::string> c = {
      "Turn left, walk past the blue sofa on your right, exit the living room.",
      "Leave the bedroom, cross the hallway and go into the kitchen. Wait next to the white "
      "fridge.",
      "Make your way past the green plant to the kitchen, then stop in front of the stove.",
      "Go up the stairs and stop by the red chair in the office.",
      "Walk straight, turn right at the table and stop next to the grey bookshelf."};
  return c;
}

/// A tokenizer trained on corpus(); needs SentencePiece (agent::marval::tokenizerAvailable()).
inline const Tokenizer& tokenizer() {
  static const Tokenizer t = Tokenizer::train(corpus(), 80);
  return t;
}

/// An observation with `n` candidates, views with features f(view, i) and the bins the runner
/// gives them (bridge::setViewDirection), at heading `heading`.
inline Observation makeObservation(int n, double heading, int feature_size, float base) {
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
    cand.direction_bin = agent::directionBin(cand.heading_rad, 0.0);
    cand.rel_direction_bin = agent::directionBin(cand.rel_heading_rad, 0.0);
    for (int i = 0; i < feature_size; ++i)
      cand.feature.push_back(base - 0.02f * static_cast<float>(c + i));
    obs.candidates.push_back(cand);
  }
  return obs;
}

/// Token ids for the model tests, which need ids, not SentencePiece (so they also run in
/// sanitizer builds, where the tokenizer is unavailable): each word hashed into [4, vocab),
/// then </s>.
constexpr int kTestVocab = 48;
inline std::vector<int> testTokens(const std::string& text) {
  std::vector<int> ids;
  std::istringstream words(text);
  for (std::string w; words >> w;) {
    ids.push_back(4 + static_cast<int>(std::hash<std::string>{}(w) % (kTestVocab - 4)));
  }
  ids.push_back(Tokenizer::kEos);
  return ids;
}

/// A model small enough to run in milliseconds, with features of 8 floats.
inline ModelConfig smallConfig() {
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

/// A sample with `history` earlier steps and `n` candidates (features of 8 floats).
inline StepSample makeSample(const std::string& text, int history, int n, float base) {
  using agent::marval::candidatesOf;
  using agent::marval::panoOf;
  using agent::marval::pastStepOf;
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

}  // namespace navbridge::testing::marval
