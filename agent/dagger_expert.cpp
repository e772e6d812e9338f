#include "agent/dagger_expert.h"

#include <algorithm>
#include <cmath>

namespace navbridge::agent {

const char* expertCaseName(ExpertCase c) {
  switch (c) {
    case ExpertCase::kStop:
      return "stop";
    case ExpertCase::kOnReference:
      return "on-reference";
    case ExpertCase::kShortestToGoal:
      return "shortest-to-goal";
    case ExpertCase::kBackToReference:
      return "back-to-reference";
  }
  return "unknown";
}

DaggerExpert::DaggerExpert(const GraphView& graph, std::vector<std::string> reference,
                           double shortest_tolerance_m)
    : graph_(graph), reference_(std::move(reference)) {
  if (reference_.size() < 2) return;
  double length = 0.0;
  for (std::size_t i = 1; i < reference_.size(); ++i) {
    length += graph_.distance(reference_[i - 1], reference_[i]);
  }
  const double shortest = graph_.distance(reference_.front(), reference_.back());
  reference_is_shortest_ = std::isfinite(length) && length <= shortest + shortest_tolerance_m;
}

ExpertAction DaggerExpert::nextAction(const std::string& current) const {
  ExpertAction out;
  if (reference_.empty() || current == reference_.back()) return out;
  // (a) On the reference: its next node (the last visit of `current` counts).
  const auto it = std::find(reference_.rbegin(), reference_.rend(), current);
  if (it != reference_.rend()) {
    out.kase = ExpertCase::kOnReference;
    out.next = *(it - 1);
    out.toward = out.next;
    return out;
  }
  std::string target = reference_.back();
  out.kase = ExpertCase::kShortestToGoal;
  if (!reference_is_shortest_) {
    // (c) The closest reference node; ties go to the one further along the reference.
    double best = graph_.distance(current, reference_.back());
    for (std::size_t i = reference_.size() - 1; i-- > 0;) {
      const double d = graph_.distance(current, reference_[i]);
      if (d < best) {
        best = d;
        target = reference_[i];
      }
    }
    out.kase = ExpertCase::kBackToReference;
  }
  const auto path = graph_.shortestPath(current, target);
  if (path.size() < 2) return ExpertAction{};
  out.next = path[1];
  out.toward = target;
  return out;
}

ExpertAction daggerExpertAction(const GraphView& graph, const std::vector<std::string>& reference,
                                const std::string& current) {
  return DaggerExpert(graph, reference).nextAction(current);
}

Action DaggerExpertAgent::act(const Observation& obs) {
  last_ = expert_.nextAction(obs.viewpoint_id);
  if (last_.next.empty()) return Action::Stop();
  for (std::size_t k = 0; k < obs.candidates.size(); ++k) {
    if (obs.candidates[k].viewpoint_id == last_.next) return Action::MoveTo(static_cast<int>(k));
  }
  return Action::Stop();
}

}  // namespace navbridge::agent
