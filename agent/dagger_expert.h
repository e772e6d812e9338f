#pragma once

// The DAgger expert of the MARVAL paper (Kamath et al. 2023, Fig. 3): the action an expert would
// take from wherever the agent stands, given the episode's reference (ground-truth) trajectory.
//
//   (a) on the reference trajectory: the next node of the reference;
//   (b) off it, when the reference is a shortest path from start to goal: the first step of the
//       shortest path from the current node to the goal;
//   (c) off it, when the reference is not a shortest path: the first step of the shortest path
//       back to the closest node of the reference (by graph distance; ties go to the node
//       further along the reference), after which (a) continues along the reference.
//
// At the goal (the last reference node) the expert stops. "On the reference" means the current
// node is a node of the reference; when the reference visits it several times the last visit
// counts (as for the oracle), so that a reference that loops is followed to its end.
//
// Use it as a query, `nextAction(current)`, to label states visited by a learner (DAgger
// training), or as an Agent (`DaggerExpertAgent`) that plays the expert in eval.

#include <string>
#include <vector>

#include "agent/agent.h"
#include "agent/graph_view.h"

namespace navbridge::agent {

/// Which rule of Fig. 3 gave an expert action.
enum class ExpertCase {
  kStop,            ///< at the goal (or no reference / goal unreachable): STOP.
  kOnReference,     ///< (a) the next reference node.
  kShortestToGoal,  ///< (b) the first step of the shortest path to the goal.
  kBackToReference  ///< (c) the first step of the shortest path back to the closest reference node.
};
const char* expertCaseName(ExpertCase c);

/// The expert's answer for one state.
struct ExpertAction {
  ExpertCase kase = ExpertCase::kStop;
  std::string next;    ///< the viewpoint to move to; empty for STOP.
  std::string toward;  ///< the reference node the expert is heading for (the goal in (b)).
};

class DaggerExpert {
 public:
  /// `graph` must outlive the expert. The reference counts as a shortest path when its length
  /// (summed edge distances) exceeds the graph's start-goal distance by at most
  /// `shortest_tolerance_m` (rounding in the real graphs' float positions).
  DaggerExpert(const GraphView& graph, std::vector<std::string> reference,
               double shortest_tolerance_m = 1e-3);

  /// The expert action from `current`. An unknown or unreachable `current` gives STOP.
  ExpertAction nextAction(const std::string& current) const;

  /// Whether the reference is (within tolerance) a shortest start-goal path.
  bool referenceIsShortest() const { return reference_is_shortest_; }
  const std::vector<std::string>& reference() const { return reference_; }

 private:
  const GraphView& graph_;
  std::vector<std::string> reference_;
  bool reference_is_shortest_ = true;
};

/// A one-off query (for labelling a learner's states): the expert action from `current` for
/// `reference`. Build a DaggerExpert to label many states of one episode.
ExpertAction daggerExpertAction(const GraphView& graph, const std::vector<std::string>& reference,
                                const std::string& current);

/// The expert as an agent: moves to the candidate the expert names, stops at the goal, and
/// stops when that viewpoint is not among the candidates (it never guesses).
class DaggerExpertAgent : public Agent {
 public:
  DaggerExpertAgent(const GraphView& graph, std::vector<std::string> reference)
      : expert_(graph, std::move(reference)) {}
  std::string name() const override { return "dagger-expert"; }
  void reset(const EpisodeStart&) override { last_ = {}; }
  Action act(const Observation& obs) override;
  /// The expert's answer at the last step.
  const ExpertAction& lastAction() const { return last_; }
  const DaggerExpert& expert() const { return expert_; }

 private:
  DaggerExpert expert_;
  ExpertAction last_;
};

}  // namespace navbridge::agent
