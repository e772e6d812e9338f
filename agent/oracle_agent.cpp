#include "agent/oracle_agent.h"

#include <algorithm>

#include "sim/core/rng.h"

namespace navbridge::agent {

void OracleAgent::reset(const EpisodeStart&) { target_.clear(); }

Action OracleAgent::act(const Observation& obs) {
  target_.clear();
  if (reference_.empty() || obs.viewpoint_id == reference_.back()) return Action::Stop();
  // On the reference: its next node. The last occurrence counts, so that a reference that
  // revisits a node is followed to its end.
  std::string next;
  const auto it = std::find(reference_.rbegin(), reference_.rend(), obs.viewpoint_id);
  if (it != reference_.rend() && it != reference_.rbegin()) {
    next = *(it - 1);
  } else {
    const auto path = graph_.shortestPath(obs.viewpoint_id, reference_.back());
    if (path.size() < 2) return Action::Stop();
    next = path[1];
  }
  for (std::size_t k = 0; k < obs.candidates.size(); ++k) {
    if (obs.candidates[k].viewpoint_id == next) {
      target_ = next;
      return Action::MoveTo(static_cast<int>(k));
    }
  }
  return Action::Stop();
}

void NoisyOracleAgent::reset(const EpisodeStart& start) {
  oracle_.reset(start);
  rng_.seed(start.seed ^ 0x6E6F697379ull);
}

Action NoisyOracleAgent::act(const Observation& obs) {
  const Action best = oracle_.act(obs);
  const double u = random::fraction53(rng_);
  if (u >= error_probability_ || obs.candidates.size() < 2) return best;
  // Any candidate but the oracle's own choice (a stop becomes a move too).
  const std::size_t n = obs.candidates.size() - (best.stop ? 0 : 1);
  // A plain remainder (its bias is below 2^-58 for n < 64); kept so that records stay as made.
  std::size_t pick = static_cast<std::size_t>(rng_() % n);
  if (!best.stop && pick >= static_cast<std::size_t>(best.candidate)) ++pick;
  return Action::MoveTo(static_cast<int>(pick));
}

}  // namespace navbridge::agent
