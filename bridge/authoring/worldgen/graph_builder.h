#pragma once

// The navigation graph of a procedural house, in the Matterport3D connectivity format.
//
// Nodes are camera centres 1.5 m above the floor: two in front of every doorway (one in each
// room, on the doorway's axis), four along a staircase (its foot, two on the flight, its head),
// and room nodes spread over the free floor of every room (Poisson-disc sampling). Candidate
// edges join nodes of one storey up to `max_edge_m` apart whose straight segment a body of
// radius `body_radius_m` passes (ObstacleMap's 2-D rule), plus the edges along the staircase.
// Edges with a near-collinear detour through a common neighbour c (|ac|^2 + |cb|^2 < k |ab|^2)
// may be pruned; the room-node spacing and the pruning factor k (0: none) are searched over a
// fixed schedule until the mean edge length and mean degree fall in the configured ranges, and
// the minimum spanning tree of the candidates is always kept. The largest connected component is
// the graph; it must reach every room.
//
// `visible` is line of sight at camera height on one storey (ObstacleMap::lineOfSight); the
// staircase's nodes see each other. `unobstructed` is the edge set, symmetric, never on the
// diagonal. Records are ordered by storey and room; image ids are 32 hex characters from the
// generator.

#include <optional>
#include <utility>
#include <vector>

#include "bridge/authoring/worldgen/house.h"
#include "bridge/graph/nav_graph.h"
#include "sim/core/rng.h"

namespace navbridge::bridge::worldgen {

struct GraphConfig {
  double camera_height_m = 1.5;
  double body_radius_m = 0.2;
  double max_edge_m = 3.4;
  /// The search schedule: room-node spacings (Poisson-disc radius, m), tried in order, and for
  /// each the pruning factors (0: no pruning; larger prunes more), tried in order.
  std::vector<double> spacings_m = {1.6, 1.5, 1.7, 1.4, 1.8, 1.3, 1.9, 1.2, 2.0};
  std::vector<double> prune_factors = {0.0, 0.55, 0.6};
  /// Accepted ranges of the statistics (inside the 1.9-2.6 m and 3.5-5).
  double mean_edge_min_m = 1.95;
  double mean_edge_max_m = 2.55;
  double mean_degree_min = 3.6;
  double mean_degree_max = 4.9;
};

enum class NodeKind { kDoorway, kStairs, kRoom };

struct GraphNode {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< camera centre in W, m.
  int floor = 0;
  int room = -1;  ///< index into House::rooms.
  NodeKind kind = NodeKind::kRoom;
};

struct HouseGraph {
  std::vector<GraphNode> nodes;            ///< in record order.
  std::vector<std::pair<int, int>> edges;  ///< (i, j), i < j, sorted.
  std::vector<ViewpointRecord> records;    ///< the connectivity records.
  double mean_edge_m = 0.0;
  double mean_degree = 0.0;
};

/// Builds the graph, or nullopt when no schedule entry gives a connected graph that reaches
/// every room with statistics in range (the caller refurnishes or redraws the plan).
std::optional<HouseGraph> buildHouseGraph(const House& house, Rng& rng,
                                          const GraphConfig& config = {});

}  // namespace navbridge::bridge::worldgen
