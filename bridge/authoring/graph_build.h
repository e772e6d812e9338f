#pragma once

// Navigation graphs for any mesh and body, by the MARVAL paper's Gibson method: a walkable-floor
// grid, Poisson-disk panoramas, pair scores, the edge rule OR a spanning tree, edges checked with
// the planner (`navbridge build-graph`, `navbridge graph-fit`; the method step by step, with the
// rule's terms: docs/build-graph.md).
//
// Determinism: every random draw comes from `seed`; threads change only the speed. Thread
// safety: the functions only read their arguments; EdgeProbability::probability must be
// callable concurrently. Units: metres, world frame W (z up).

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "bridge/graph/nav_graph.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/scene.h"

namespace navbridge::bridge {

/// Pairs whose geodesic is longer than this many times their straight distance get g = +inf.
constexpr double kGeodesicRatioCap = 2.0;

struct GraphBuildConfig {
  double cell_m = 0.1;  ///< walkable-grid resolution, > 0.
  /// The body's radius grows by this much for the walkable test, m (>= 0). Half a cell's
  /// diagonal (0.0707 for 0.1 m cells) makes every move between two walkable cells free for the
  /// body itself all along, not only at the cell centres; the default 0 keeps narrow passages
  /// (edges are checked with the planner anyway, verify_edges).
  double body_margin_m = 0.0;
  double spacing_m = 1.6;  ///< Poisson-disk radius: least horizontal node spacing, > 0.
  /// Panoramas only on cells with at least this clearance (WalkableGrid::Cell::clearance_m),
  /// m, >= 0; every walkable cell when none has it.
  double node_clearance_m = 0.1;
  /// A panorama is placed only where the planner stands the body, and finds floor under the
  /// body at every pose within this distance of it (16 directions): where a driven body arrives
  /// (the controller's goal_tolerance_m, bridge/motion/controller.h), m, >= 0.
  double arrival_tolerance_m = 0.2;
  double lambda_d = 1.0;    ///< weight of g / s in the rule.
  double lambda_p = 0.2;    ///< weight of p in the rule.
  double max_edge_m = 3.5;  ///< s limit of the rule (Anderson et al.'s 3.5 m).
  double max_dz_m = 3.0;    ///< |z_i - z_j| limit of the rule.
  /// SightClearanceProbability: clearance beyond the body radius at which p saturates.
  double clearance_ref_m = 0.3;
  bool largest_region_only = true;  ///< false: keep every walkable region (graph-fit).
  /// Surfaces less than the body's height below the top of the scene's bounds are roofs (or
  /// wall tops), not floor. When that leaves no floor at all (a scene that is only a floor),
  /// the rule is dropped.
  bool exclude_roofs = true;
  std::uint64_t seed = 0;  ///< the Poisson sampling and the viewpoint ids.
  /// Check every chosen edge with the planner (bridge/motion/planner.h, default PlannerConfig) and
  /// exclude pairs it cannot execute (see buildGraph).
  bool verify_edges = true;
  unsigned threads = 1;  ///< 0: all cores.
  int max_layers = 24;   ///< surfaces recorded per column.
};

/// Throws InputError(source, field) for a value out of range (fields as the CLI options:
/// "--spacing", "--lambda-d", ...).
void validateGraphBuildConfig(const GraphBuildConfig& config, const std::string& source);

/// Progress of a long build: stage name, work done, work total. Called from the calling thread
/// or a worker (serialised by the builder).
using GraphBuildProgress =
    std::function<void(const char* stage, std::size_t done, std::size_t total)>;

/// A walkable region that largest_region_only dropped: where it is and how large.
struct DroppedRegion {
  double area_m2 = 0.0;
  Eigen::Vector3d centroid_W = Eigen::Vector3d::Zero();  ///< mean floor point of its cells.
  Eigen::Vector2d min_W = Eigen::Vector2d::Zero();       ///< bounding box corners (x, y), m.
  Eigen::Vector2d max_W = Eigen::Vector2d::Zero();
  /// Floor points (centres) of its cells, cell_m x cell_m each (for maps).
  std::vector<Eigen::Vector3d> cells_W;
  double cell_m = 0.0;
};

/// The walkable floor of a scene for a body.
class WalkableGrid {
 public:
  struct Cell {
    int ix = 0;
    int iy = 0;
    float z = 0.0f;             ///< floor height, m.
    bool walkable = false;      ///< the body stands here (and it is in a kept region).
    int region = -1;            ///< connected region id (walkable cells only).
    float clearance_m = 0.0f;   ///< grid distance to the nearest non-walkable cell, m.
    std::array<int, 8> next{};  ///< walkable neighbour per direction, -1 for none.
  };

  /// Builds the grid (docs/build-graph.md, method step 1). `progress` may be empty.
  WalkableGrid(const sim::Scene& scene, const sim::CollisionWorld& world, const sim::BodySpec& body,
               const GraphBuildConfig& config, const GraphBuildProgress& progress = {});

  double cellSize() const { return cell_m_; }
  int columnsX() const { return nx_; }
  int columnsY() const { return ny_; }
  const std::vector<Cell>& cells() const { return cells_; }
  const Cell& cell(int c) const { return cells_[static_cast<std::size_t>(c)]; }
  /// Centre of column (ix, iy) in W.
  Eigen::Vector2d columnCentre(int ix, int iy) const;
  /// The floor point of a cell.
  Eigen::Vector3d floorPoint(int c) const;

  /// The walkable cell under (x, y) whose floor is nearest z within `tolerance_m`, or -1.
  int findWalkable(double x, double y, double z, double tolerance_m) const;
  /// The walkable cell nearest p_W (floor point) within `radius_m` horizontally and
  /// `tolerance_m` vertically, or -1.
  int nearestWalkable(const Eigen::Vector3d& p_W, double radius_m, double tolerance_m) const;

  int walkableCount() const { return walkable_count_; }
  /// Area of the walkable cells kept, m^2.
  double walkableAreaM2() const { return walkable_count_ * cell_m_ * cell_m_; }
  /// Walkable area in regions dropped by largest_region_only, m^2.
  double droppedAreaM2() const { return dropped_area_m2_; }
  /// The dropped regions, largest first (empty when every region is kept).
  const std::vector<DroppedRegion>& droppedRegions() const { return dropped_regions_; }
  int regionCount() const { return region_count_; }

  /// Walks the straight floor segment from cell a to cell b on the grid: true when every sample
  /// (every half cell) is on a walkable cell reached within the step height of the previous
  /// one; `min_clearance_m` gets the least clearance met (0 when the walk fails).
  bool walkStraight(int a, int b, double* min_clearance_m) const;

 private:
  int columnIndex(int ix, int iy) const { return iy * nx_ + ix; }
  /// The walkable cell of column (ix, iy) nearest in height to z, within tolerance_m; -1 if none
  /// (or outside the grid).
  int walkableInColumn(int ix, int iy, double z, double tolerance_m) const;

  double cell_m_ = 0.1;
  double step_m_ = 0.2;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  // corner of column (0, 0)
  int nx_ = 0;
  int ny_ = 0;
  std::vector<Cell> cells_;
  std::vector<int> column_offsets_;  // CSR: cells of column k are [offsets[k], offsets[k+1])
  int walkable_count_ = 0;
  int region_count_ = 0;
  double dropped_area_m2_ = 0.0;
  std::vector<DroppedRegion> dropped_regions_;
};

/// What an edge-probability source sees of a node pair.
struct EdgePairContext {
  int i = -1;
  int j = -1;
  Eigen::Vector3d camera_i = Eigen::Vector3d::Zero();  ///< camera centres in W.
  Eigen::Vector3d camera_j = Eigen::Vector3d::Zero();
  double s_m = 0.0;                   ///< straight camera-to-camera distance.
  double g_m = 0.0;                   ///< geodesic distance (+inf when none within the cap).
  bool straight_walkable = false;     ///< the body walks the straight floor segment on the grid.
  double straight_clearance_m = 0.0;  ///< least grid clearance along it (0 when not walkable).
};

/// p of the rule: the probability that a pair is a navigable edge, in [0, 1]. The paper uses a
/// learned panorama model; sources must be thread-safe (probability() is called concurrently).
class EdgeProbability {
 public:
  virtual ~EdgeProbability() = default;
  virtual double probability(const EdgePairContext& pair,
                             const sim::CollisionWorld& world) const = 0;
};

/// The default source, with no learned model: p = LOS * min(1, straight_clearance_m /
/// clearance_ref_m), where LOS is 1 when the camera centres see each other
/// (CollisionWorld::lineOfSight) and 0 otherwise, and the clearance term is 0 when the body
/// cannot walk the straight segment.
class SightClearanceProbability : public EdgeProbability {
 public:
  explicit SightClearanceProbability(double clearance_ref_m) : clearance_ref_m_(clearance_ref_m) {}
  double probability(const EdgePairContext& pair, const sim::CollisionWorld& world) const override;

 private:
  double clearance_ref_m_;
};

/// The scores of one node pair (i < j) within kGeodesicRatioCap * max_edge_m.
struct PairScore {
  int i = -1;
  int j = -1;
  double s_m = 0.0;
  double g_m = 0.0;  ///< +inf when no geodesic within the cap.
  double p = 0.0;
  double dz_m = 0.0;  ///< |z_i - z_j|
  /// Least grid clearance along the straight floor segment; -1 when the body cannot walk it on
  /// the grid.
  double straight_clearance_m = -1.0;
};

/// An edge whose straight floor segment the grid walks with at least this clearance is not
/// re-checked with the planner (verify_edges): a body that much thinner than the free width,
/// over continuous floor, walks it.
constexpr double kTrustedClearanceM = 0.15;

/// Scores every pair of `cameras` (camera centres) whose straight distance is within
/// kGeodesicRatioCap * max_edge_m. `cells[k]` is node k's walkable cell (-1: none; its g is
/// +inf). Sorted by (i, j).
std::vector<PairScore> scorePairs(const WalkableGrid& grid, const sim::CollisionWorld& world,
                                  const std::vector<Eigen::Vector3d>& cameras,
                                  const std::vector<int>& cells, const EdgeProbability& source,
                                  const GraphBuildConfig& config,
                                  const GraphBuildProgress& progress = {});

/// The first term of the rule, lambda_d * g / s - lambda_p * p.
double ruleWeight(const PairScore& pair, double lambda_d, double lambda_p);
/// The whole rule e(i, j).
bool ruleEdge(const PairScore& pair, double lambda_d, double lambda_p, const GraphBuildConfig& c);

struct EdgeSelection {
  std::vector<std::pair<int, int>> edges;  ///< (i, j), i < j, sorted.
  int rule_edges = 0;                      ///< edges the rule gives.
  int mst_added = 0;                       ///< spanning-tree edges the rule did not give.
  int bridge_added = 0;                    ///< longer links that joined components.
  std::vector<int> component;              ///< component id per node (0: the largest).
  int components = 0;
};

/// The rule OR the spanning tree over `n` nodes (docs/build-graph.md, method step 4).
EdgeSelection selectEdges(int n, const std::vector<PairScore>& pairs, double lambda_d,
                          double lambda_p, const GraphBuildConfig& config);

/// Edge-prediction quality over all node pairs (i < j).
struct EdgeFit {
  long long true_positive = 0;
  long long false_positive = 0;
  long long false_negative = 0;
  double precision() const;
  double recall() const;
  double f1() const;
  EdgeFit& operator+=(const EdgeFit& o);
};

/// Compares predicted with reference edge lists (both i < j).
EdgeFit compareEdges(const std::vector<std::pair<int, int>>& predicted,
                     const std::vector<std::pair<int, int>>& reference);

struct BuiltGraphStats {
  int nodes = 0;
  int edges = 0;
  int components = 0;
  double mean_edge_m = 0.0;
  double median_edge_m = 0.0;
  double mean_degree = 0.0;
  double median_degree = 0.0;
  int min_degree = 0;
  int max_degree = 0;
};

struct BuiltGraph {
  std::vector<ViewpointRecord> records;    ///< the connectivity records.
  std::vector<Eigen::Vector3d> cameras;    ///< camera centres, record order.
  std::vector<std::pair<int, int>> edges;  ///< i < j, sorted.
  EdgeSelection selection;
  BuiltGraphStats stats;
  double walkable_area_m2 = 0.0;
  double dropped_area_m2 = 0.0;
  std::vector<DroppedRegion> dropped_regions;  ///< largest first.
  int sampled_nodes = 0;  ///< before dropping nodes outside the largest component.
  /// Sampled positions not placed because the planner does not stand the body there or finds
  /// no floor within arrival_tolerance_m of it (a drop-off, a hole).
  int unsupported_rejected = 0;
  /// Pairs the planner could not execute, excluded (verify_edges).
  int unexecutable_dropped = 0;
};

/// Builds a graph for `scene` and `body` (docs/build-graph.md, method steps 1-6). With
/// verify_edges, pairs the planner cannot execute as `navbridge validate` checks them are excluded
/// and the edges selected again, so the edges are executable for the body. `source` null:
/// SightClearanceProbability(config.clearance_ref_m). Throws InputError naming the scene when it
/// has no walkable floor for the body.
BuiltGraph buildGraph(const sim::Scene& scene, const sim::CollisionWorld& world,
                      const sim::BodySpec& body, const GraphBuildConfig& config,
                      const EdgeProbability* source = nullptr,
                      const GraphBuildProgress& progress = {});

/// The records of nodes at `cameras` (camera height `camera_height_m`) with `edges`: ids from
/// `seed`, identity rotation, `visible` from line of sight between camera centres, `unobstructed`
/// the edges.
std::vector<ViewpointRecord> graphRecords(const sim::CollisionWorld& world,
                                          const std::vector<Eigen::Vector3d>& cameras,
                                          const std::vector<std::pair<int, int>>& edges,
                                          double camera_height_m, std::uint64_t seed,
                                          unsigned threads,
                                          const GraphBuildProgress& progress = {});

/// Statistics of a graph given by camera centres and edges.
BuiltGraphStats graphStats(const std::vector<Eigen::Vector3d>& cameras,
                           const std::vector<std::pair<int, int>>& edges);

}  // namespace navbridge::bridge
