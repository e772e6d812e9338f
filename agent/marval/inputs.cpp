#include "agent/marval/inputs.h"

#include <algorithm>
#include <string>

#include "agent/directions.h"
#include "sim/core/error.h"

namespace navbridge::agent::marval {

std::shared_ptr<const Pano> panoOf(const Observation& obs, int feature_size) {
  if (obs.views.size() != static_cast<std::size_t>(kViews)) {
    throw InputError("--agent", "marval",
                     "the MARVAL agent needs the 36 panorama views in every observation "
                     "(rendering on), got " +
                         std::to_string(obs.views.size()));
  }
  auto pano = std::make_shared<Pano>();
  const auto f = static_cast<std::size_t>(feature_size);
  pano->features.resize(kViews * f);
  pano->abs_bin.resize(kViews);
  pano->rel_bin.resize(kViews);
  for (std::size_t v = 0; v < static_cast<std::size_t>(kViews); ++v) {
    const View& view = obs.views[v];
    if (view.feature.size() != f) {
      throw InputError("--agent", "marval",
                       "view features have " + std::to_string(view.feature.size()) +
                           " floats, the model was trained on " + std::to_string(feature_size));
    }
    std::copy(view.feature.begin(), view.feature.end(), pano->features.begin() + v * f);
    pano->abs_bin[v] = view.direction_bin;
    pano->rel_bin[v] = view.rel_direction_bin;
  }
  return pano;
}

CandidateSet candidatesOf(const Observation& obs, int feature_size) {
  CandidateSet c;
  const auto f = static_cast<std::size_t>(feature_size);
  c.count = static_cast<int>(obs.candidates.size());
  c.features.assign(obs.candidates.size() * f, 0.0f);
  for (std::size_t k = 0; k < obs.candidates.size(); ++k) {
    const Candidate& cand = obs.candidates[k];
    if (cand.feature.size() != f) {
      throw InputError("--agent", "marval",
                       "candidate features have " + std::to_string(cand.feature.size()) +
                           " floats, the model was trained on " + std::to_string(feature_size));
    }
    std::copy(cand.feature.begin(), cand.feature.end(), c.features.begin() + k * f);
    c.abs_bin.push_back(cand.direction_bin);
    c.rel_bin.push_back(cand.rel_direction_bin);
  }
  return c;
}

PastStep pastStepOf(const Observation& obs, std::shared_ptr<const Pano> pano, int k) {
  NAVBRIDGE_CHECK(k >= 0 && k < static_cast<int>(obs.candidates.size()), "no such candidate");
  const Candidate& c = obs.candidates[static_cast<std::size_t>(k)];
  return {std::move(pano), c.feature, c.direction_bin, c.rel_direction_bin};
}

}  // namespace navbridge::agent::marval
