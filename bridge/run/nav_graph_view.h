#pragma once

// The navigation graph seen through the agent API (agent/graph_view.h), for the oracle and
// other agents that need shortest paths.

#include <string>
#include <vector>

#include "agent/graph_view.h"
#include "bridge/graph/nav_graph.h"

namespace navbridge::bridge {

/// Adapts a NavGraph (which must outlive it) to agent::GraphView. Unknown ids give an empty
/// path and an infinite distance. Thread-safe like the graph.
class NavGraphView : public agent::GraphView {
 public:
  explicit NavGraphView(const NavGraph& graph) : graph_(graph) {}
  std::vector<std::string> shortestPath(const std::string& from,
                                        const std::string& to) const override {
    const auto a = graph_.find(from);
    const auto b = graph_.find(to);
    std::vector<std::string> out;
    if (!a || !b) return out;
    for (int i : graph_.shortestPath(*a, *b)) out.push_back(graph_.viewpointId(i));
    return out;
  }
  double distance(const std::string& from, const std::string& to) const override {
    const auto a = graph_.find(from);
    const auto b = graph_.find(to);
    return (a && b) ? graph_.distance(*a, *b) : kInfDistance;
  }

 private:
  const NavGraph& graph_;
};

}  // namespace navbridge::bridge
