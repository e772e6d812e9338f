#include "agent/oracle_agent.h"

#include <algorithm>

#include "sim/core/rng.h"

namespace navbridge::agent {

void OracleAgent::reset(const EpisodeStart&) {
  target_.clear();
  failed_.clear();
}

Action OracleAgent::act(const Observation& obs) {
  // A move that left the body exactly where it was failed from this pose; it would fail again.
  if (!target_.empty() && obs.viewpoint_id == last_viewpoint_ && obs.heading_rad == last_heading_) {
    failed_.insert({obs.viewpoint_id, obs.heading_rad, target_});
  }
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
  auto failedFromHere = [&](const std::string& target) {
    return failed_.count({obs.viewpoint_id, obs.heading_rad, target}) > 0;
  };
  if (failedFromHere(next)) {
    // Another route: the candidate closest to the goal, if it is closer than here.
    const std::string& goal = reference_.back();
    const std::string failed = next;
    double best = graph_.distance(obs.viewpoint_id, goal);
    next.clear();
    for (const Candidate& c : obs.candidates) {
      const double d = graph_.distance(c.viewpoint_id, goal);
      if (!failedFromHere(c.viewpoint_id) && d < best) {
        best = d;
        next = c.viewpoint_id;
      }
    }
    if (next.empty()) {
      return Action::Stop("oracle: the move to " + failed +
                          " failed from this pose, and no other candidate is closer to the goal");
    }
  }
  for (std::size_t k = 0; k < obs.candidates.size(); ++k) {
    if (obs.candidates[k].viewpoint_id == next) {
      target_ = next;
      last_viewpoint_ = obs.viewpoint_id;
      last_heading_ = obs.heading_rad;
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
