#pragma once

// `navbridge graph-fit`: grid-search the edge rule's weights (lambda_d, lambda_p; see
// bridge/authoring/graph_build.h, step 4) against worlds' own graphs, as the MARVAL paper set
// them against Matterport3D's (docs/build-graph.md).
//
// Node positions are each world's own graph's; the walkable grid, g and p are computed for the
// body, and every grid point builds the rule-OR-MST edges. Precision, recall and F1 count all
// node pairs of every world (pooled), a pair being positive when the world's graph has that
// edge. Thread safety: the functions only read their arguments. Units: metres.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "bridge/authoring/graph_build.h"
#include "bridge/graph/nav_graph.h"
#include "sim/body_spec.h"
#include "sim/scene.h"

namespace navbridge::bridge {

/// Grid values: "LO:HI:STEP" gives LO, LO + STEP, ... up to HI (with a 1e-9 step tolerance),
/// each rounded to 1e-9; "V" gives {V}. Throws InputError naming `option` for anything else:
/// not numbers, STEP <= 0, HI < LO, or more than 10001 values.
std::vector<double> parseGridSpec(const std::string& text, const std::string& option);

/// A world's nodes and pair scores, ready for any (lambda_d, lambda_p).
struct FitWorld {
  std::string name;
  int nodes = 0;                 ///< included nodes of its graph (numbered 0.. in graph order).
  int unplaced = 0;              ///< nodes on no walkable cell of the body (their g is +inf).
  std::vector<PairScore> pairs;  ///< scorePairs over the nodes.
  std::vector<std::pair<int, int>> reference;  ///< the graph's edges (i < j), node numbers.
};

/// Scores the included nodes of `graph` (camera centres; floor points placed on the nearest
/// walkable cell within 0.5 m, 0.3 m in height) over the walkable grid of `scene` for `body`.
/// Every walkable region is kept (config.largest_region_only is ignored); the pair
/// probability is SightClearanceProbability(config.clearance_ref_m).
FitWorld scoreFitWorld(const std::string& name, const sim::Scene& scene, const NavGraph& graph,
                       const sim::BodySpec& body, const GraphBuildConfig& config);

/// scoreFitWorld of the world folder `dir` (its mesh and graph). Throws InputError as
/// loadWorld does.
FitWorld loadFitWorld(const std::string& dir, const sim::BodySpec& body,
                      const GraphBuildConfig& config);

/// One grid point, with the fit pooled over all worlds.
struct GraphFitPoint {
  double lambda_d = 0.0;
  double lambda_p = 0.0;
  EdgeFit fit;
};

struct GraphFitResult {
  /// Every (lambda_d, lambda_p), lambda_d in the outer loop, both in grid order.
  std::vector<GraphFitPoint> points;
  /// The best F1 (more than 1e-12 above all before it): ties go to the first in grid order.
  std::size_t best = 0;
  /// Per world, in `worlds` order: its fit at the best point.
  std::vector<EdgeFit> best_world_fits;
};

/// Builds the edges (selectEdges with `config`'s limits) of every world at every grid point and
/// compares them with the reference. `grid_d` and `grid_p` must not be empty.
GraphFitResult fitEdgeRule(const std::vector<FitWorld>& worlds, const std::vector<double>& grid_d,
                           const std::vector<double>& grid_p, const GraphBuildConfig& config);

/// Writes every grid point as one JSON line: lambda_d, lambda_p, precision, recall, f1 (6
/// decimals), tp, fp, fn. Throws InputError naming `path` when it cannot be written.
void writeGraphFitJsonl(const GraphFitResult& result, const std::string& path);

}  // namespace navbridge::bridge
