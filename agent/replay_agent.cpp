#include "agent/replay_agent.h"

#include <cmath>

#include "sim/core/rng.h"

namespace navbridge::agent {

void ReplayAgent::reset(const EpisodeStart& start) {
  next_ = 0;
  diverged_ = false;
  // Skip the leading entries equal to the start (a path normally begins at the start).
  while (next_ < path_.size() && path_[next_] == start.start_viewpoint_id) ++next_;
}

Action ReplayAgent::act(const Observation& obs) {
  while (next_ < path_.size() && path_[next_] == obs.viewpoint_id) ++next_;
  if (next_ >= path_.size()) return Action::Stop();
  for (std::size_t k = 0; k < obs.candidates.size(); ++k) {
    if (obs.candidates[k].viewpoint_id == path_[next_]) {
      ++next_;
      return Action::MoveTo(static_cast<int>(k));
    }
  }
  diverged_ = true;
  return Action::Stop();
}

Action RandomAgent::act(const Observation& obs) {
  if (obs.candidates.empty() || random::canonical(rng_) < stop_probability_) return Action::Stop();
  return Action::MoveTo(static_cast<int>(random::uniformIndex(rng_, obs.candidates.size())));
}

void WalkerAgent::reset(const EpisodeStart& start) {
  moves_ = 0;
  visited_ = {start.start_viewpoint_id};
}

Action WalkerAgent::act(const Observation& obs) {
  visited_.insert(obs.viewpoint_id);
  if (moves_ >= max_moves_) return Action::Stop();
  int best = -1;
  for (std::size_t k = 0; k < obs.candidates.size(); ++k) {
    const Candidate& c = obs.candidates[k];
    if (visited_.count(c.viewpoint_id)) continue;
    if (best < 0 || std::abs(c.rel_heading_rad) <
                        std::abs(obs.candidates[static_cast<std::size_t>(best)].rel_heading_rad)) {
      best = static_cast<int>(k);
    }
  }
  if (best < 0) return Action::Stop();
  ++moves_;
  return Action::MoveTo(best);
}

}  // namespace navbridge::agent
