#include "agent/replay_agent.h"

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

}  // namespace navbridge::agent
