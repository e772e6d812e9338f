#pragma once

// Per-episode navigation metrics on a navigation graph (spec/VLN-FORMATS.md §4, §5).
//
// All distances d(a, b) are NavGraph::distance: Dijkstra over 3-D euclidean edge weights, in
// metres, +infinity when unreachable. Let R = (r_1..r_m) be the reference path, s = r_1 its
// start, g = r_m its goal, P = (p_1..p_n) the predicted viewpoints and d_th the success distance
// (3 m).
//
//  trajectory_length  TL = sum over k of d(p_{k-1}, p_k) (an edge's weight for adjacent nodes,
//                     0 for a repeat, the geodesic for non-adjacent pairs, as HAMT does)
//  navigation_error   NE = d(p_n, g)
//  oracle_error       OE = min_k d(p_k, g)
//  success            1 if NE < d_th else 0   (strict, as the official R2R evaluator)
//  oracle_success     1 if OE < d_th else 0
//  spl                success * L* / max(TL, L*), L* = d(s, g) (official R2R); 1 * success
//                     when TL = L* = 0
//  spl_ref_length     success * L_R / max(TL, L_R, 0.01), L_R = path length of R (HAMT/DUET)
//  ndtw               exp(-DTW(P, R) / (m * d_th)), DTW with cost d(p_i, r_j) (R4R)
//  sdtw               success * ndtw
//  cls                PC * LS (Jain et al. 2019): PC = mean_r exp(-min_p d(r, p) / d_th),
//                     EPL = PC * PL(R), LS = EPL / (EPL + |EPL - PL(P)|), PL as TL above;
//                     LS = 1 when EPL = PL(P) = 0 (upstream gives NaN there)
//  steps              n - 1
//
// With MetricOptions::collapse_repeats, consecutive repeated viewpoints of P are removed first
// (the VLN-CE convention); this changes steps, ndtw and sdtw, not TL, NE or OE. cls is computed
// on the collapsed P too but cannot change: a repeat adds 0 to PL(P) and no node to PC's minimum.
//
// Unreachable distances propagate as +infinity: NE, OE, TL may be infinite, success is then 0,
// and nDTW / CLS terms exp(-inf) are 0. No metric is ever NaN. The cases that would be 0/0 or
// inf/inf need a reference that crosses components (L*, L_R or PL(R) infinite) or TL = L* = 0,
// and are settled thus: a ratio L / max(TL, L, ...) is 1 whenever its denominator is L (so
// spl = success when TL <= L*, also for L* = 0 or inf); cls = 0 when PC = 0; LS = 1 when
// EPL = PL(P) (both 0 or both inf) and LS = 1/2, its limit, when EPL = inf > PL(P).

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
