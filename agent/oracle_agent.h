#pragma once

// The oracle: follows the reference path; once off it, takes the shortest path to the goal.

#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "agent/agent.h"
#include "agent/graph_view.h"

namespace navbridge::agent {

/// On the reference path it moves to the next reference node; anywhere else (after a failed or
/// displaced motion) it moves along the graph's shortest path from its localised node to the
/// goal. It stops at the goal, or when the next node it wants is not among the candidates. A
/// move that left the body exactly where it was is not tried again from that pose: the oracle
/// takes the candidate closest to the goal instead, if it is closer than where it stands, or
/// stops and says why (Action::reason, recorded as stop_reason).
class OracleAgent : public Agent {
 public:
  /// `graph` must outlive the agent; `reference` is the episode's reference path.
  OracleAgent(const GraphView& graph, std::vector<std::string> reference)
      : graph_(graph), reference_(std::move(reference)) {}
  std::string name() const override { return "oracle"; }
  void reset(const EpisodeStart& start) override;
  Action act(const Observation& obs) override;
  /// The viewpoint the agent chose last (empty after STOP).
  const std::string& target() const { return target_; }

 private:
  const GraphView& graph_;
  std::vector<std::string> reference_;
  std::string target_;
  std::string last_viewpoint_;  // where the last move started from
  double last_heading_ = 0.0;
  std::set<std::tuple<std::string, double, std::string>> failed_;  // (node, heading, target)
};

/// The oracle with mistakes: at each step, with probability `error_probability`, it moves to a
/// uniformly chosen candidate other than the oracle's choice (when there is one). Draws come
/// only from the episode's seed.
class NoisyOracleAgent : public Agent {
 public:
  NoisyOracleAgent(const GraphView& graph, std::vector<std::string> reference,
                   double error_probability)
      : oracle_(graph, std::move(reference)), error_probability_(error_probability) {}
  std::string name() const override { return "noisy-oracle"; }
  void reset(const EpisodeStart& start) override;
  Action act(const Observation& obs) override;

 private:
  OracleAgent oracle_;
  double error_probability_;
  std::mt19937_64 rng_;
};

}  // namespace navbridge::agent
