#pragma once

// Per-episode navigation metrics on a navigation graph: TL, NE, OE, SR, OSR, SPL (both
// variants), nDTW, SDTW, CLS, steps. Distances are NavGraph::distance (geodesic, metres,
// +infinity when unreachable); no metric is ever NaN. Definitions, conventions and the
// settlement of 0/0 and inf/inf cases: docs/metrics.md. Pure functions; thread-safe.

#include <vector>

#include "bridge/graph/nav_graph.h"

namespace navbridge::bridge {

struct MetricOptions {
  double success_distance_m = 3.0;  ///< d_th, also the nDTW/CLS normaliser.
  bool collapse_repeats = false;    ///< remove consecutive repeated viewpoints of P first.
};

struct EpisodeMetrics {
  double trajectory_length = 0.0;
  double navigation_error = 0.0;
  double oracle_error = 0.0;
  double success = 0.0;
  double oracle_success = 0.0;
  double spl = 0.0;
  double spl_ref_length = 0.0;
  double ndtw = 0.0;
  double sdtw = 0.0;
  double cls = 0.0;
  int steps = 0;
};

/// Scores one episode. `reference` and `prediction` are node indices of `graph` and must not be
/// empty (a programmer error otherwise). Thread-safe.
EpisodeMetrics scoreEpisode(const NavGraph& graph, const std::vector<int>& reference,
                            const std::vector<int>& prediction, const MetricOptions& options = {});

/// Path length PL(X): sum of d between consecutive nodes (0 for repeats).
double pathLength(const NavGraph& graph, const std::vector<int>& path);
/// Total DTW cost D(n, m) with geodesic matching costs.
double dtw(const NavGraph& graph, const std::vector<int>& prediction,
           const std::vector<int>& reference);
/// nDTW = exp(-DTW / (|R| * d_th)).
double ndtw(const NavGraph& graph, const std::vector<int>& prediction,
            const std::vector<int>& reference, double success_distance_m = 3.0);
/// CLS as defined above.
double cls(const NavGraph& graph, const std::vector<int>& prediction,
           const std::vector<int>& reference, double success_distance_m = 3.0);
/// Removes consecutive repeats: (a, a, b, a) -> (a, b, a).
std::vector<int> collapseRepeats(const std::vector<int>& path);

}  // namespace navbridge::bridge
