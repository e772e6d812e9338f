#pragma once

// Summary statistics of navigation graphs (`navbridge graph-stats`).

#include <string>
#include <vector>

#include "bridge/graph/nav_graph.h"

namespace navbridge::bridge {

/// Statistics of one scan or of a whole set. Edges are undirected included-included edges;
/// degrees are over included nodes.
struct GraphStats {
  std::string name;  ///< scan id, or "all"
  int viewpoints = 0;
  int included = 0;
  int edges = 0;
  double edge_mean_m = 0.0;
  double edge_median_m = 0.0;
  double edge_p95_m = 0.0;
  double degree_mean = 0.0;
  double degree_median = 0.0;
};

/// Statistics of one graph.
GraphStats computeGraphStats(const NavGraph& graph);
/// Statistics pooled over all graphs of a set (edge lengths and degrees of every scan together).
GraphStats computeGraphStats(const NavGraphSet& set);

/// Quantile with linear interpolation between closest ranks (numpy's default); `values` is
/// sorted in place. Returns NaN for an empty vector.
double quantile(std::vector<double>& values, double q);

}  // namespace navbridge::bridge
