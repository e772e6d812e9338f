#pragma once

// Collision-aware validation of navigation graphs, episodes and submissions for a robot body
// (`navbridge validate`, docs/validate.md).
//
// Every edge of a graph gets a verdict for a body, from the same rules the planner and the
// embodied bridge use (docs/planning.md):
//
//   free      the straight walk along the surface is free (Planner::walkStraight), or Planner::plan
//             walks it straight after moving a node that touches the scene to free space (as the
//             embodied bridge does; straight_free is then false);
//   detour    the straight walk fails but Planner::plan finds a path (plan_ratio = its length over
//             the straight floor-to-floor distance);
//   blocked   no plan; the straight walk collides with the scene (blocking object given);
//   headroom  no plan; the straight walk collides, but only with geometry in the top
//             kHeadroomBandM of the body: the body shortened by that band walks it freely;
//   step      no plan; the straight walk meets a ledge higher than max_step_height_m;
//   slope     no plan; the straight walk loses walkable support where the ground under the body
//             is steeper than max_slope_rad (sim::SupportResult::steep_probes > 0 there);
//   no-floor  no plan; a node or the segment lies over no walkable surface.
//
// `free` and `detour` edges are executable. Episodes and predicted trajectories are executable
// when every consecutive pair of distinct viewpoints is an executable edge.
//
// Units and frames: metres, world frame W (z up). Thread safety: the functions are pure and
// only read their arguments; a CollisionWorld may be shared by threads validating in parallel.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "bridge/graph/nav_graph.h"
#include "bridge/motion/planner.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/core/progress.h"

namespace navbridge::bridge {

/// Lateral clearances are measured up to this margin, metres, ...
constexpr double kClearanceCapM = 1.0;
/// ... to this resolution, metres.
constexpr double kClearanceResolutionM = 0.01;

/// The top band of the body that headroom verdicts are about, in metres.
constexpr double kHeadroomBandM = 0.5;

enum class EdgeVerdict { kFree, kDetour, kBlocked, kHeadroom, kStep, kSlope, kNoFloor };

/// "free", "detour", "blocked", "headroom", "step", "slope", "no-floor".
const char* edgeVerdictName(EdgeVerdict verdict);
/// All verdicts, in the order above.
const std::vector<EdgeVerdict>& allEdgeVerdicts();
/// Whether a body can traverse an edge of this verdict (free or detour).
bool edgeExecutable(EdgeVerdict verdict);

struct ValidationConfig {
  PlannerConfig planner;
  /// Spacing of the clearance samples along the straight walk, metres (> 0).
  double clearance_step_m = 0.3;
  /// true: validate every edge in both directions; false: once, from the lower node index.
  bool directed = false;
  /// Worker threads for validateGraph (0: all cores). Edges are independent and seeded by the
  /// edge, so the result does not depend on the number of threads.
  unsigned threads = 1;
  /// Ticked once per validated edge by validateGraph, from its worker threads; may be null.
  ProgressBar* progress = nullptr;
};

/// The verdict of one edge for one body.
struct EdgeValidation {
  int from = -1;
  int to = -1;
  EdgeVerdict verdict = EdgeVerdict::kFree;
  bool straight_free = false;  ///< the straight walk along the surface is free.
  /// Smallest lateral clearance sampled along the straight walk, up to where it failed (0 when
  /// it failed by collision): at each sample, the largest margin (to kClearanceResolutionM, at
  /// most kClearanceCapM) by which the body's radius could grow with the body still free. The
  /// floor and ledges below the step height do not count, as in every collision query.
  double min_clearance_m = 0.0;
  bool planned = false;        ///< a plan exists (free or detour).
  double plan_ratio = 0.0;     ///< plan length / straight floor distance; 0 when not planned.
  int blocking_object = -1;    ///< the object that blocked the straight walk, when known.
  std::string blocking_label;  ///< its label from objects.json, when the world has one.
};

/// The verdicts of all edges of one graph for one body.
struct GraphValidation {
  std::string scan;
  std::string robot;
  std::vector<EdgeValidation> edges;
  bool directed = false;  ///< edges were validated in both directions.
  /// (from, to) -> index into `edges` (filled by validateGraph).
  std::map<std::pair<int, int>, std::size_t> lookup;
  /// The edge (from, to), or its reverse when edges are undirected; nullptr when absent.
  const EdgeValidation* find(int from, int to) const;
};

/// Validates the edge from node `from` to node `to` of `graph` (floor points of the nodes) for
/// `body` in `world`. `objects` (may be empty) gives labels of blocking objects. The plan, when
/// one is needed, is seeded by the edge as the embodied bridge seeds node-to-node plans.
EdgeValidation validateEdge(const sim::CollisionWorld& world, const NavGraph& graph,
                            const sim::BodySpec& body, int from, int to,
                            const ValidationConfig& config,
                            const std::vector<SceneObjectInfo>& objects = {});

/// Validates every edge of `graph` (included nodes only), in node order, on config.threads
/// threads.
GraphValidation validateGraph(const sim::CollisionWorld& world, const NavGraph& graph,
                              const sim::BodySpec& body, const ValidationConfig& config,
                              const std::vector<SceneObjectInfo>& objects = {});

/// Whether a path (an episode's reference path or a predicted trajectory) is executable.
struct PathValidation {
  std::string instr_id;
  std::string scan;
  std::string robot;
  std::string group;  ///< the episode file's name, or "predictions".
  /// The episode set (splitOfFile of the file: "val_seen_r2r"), or "predictions". Summaries
  /// group by scan and split, so same-named files of several worlds stay apart.
  std::string split;
  bool executable = true;
  std::string first_failing_edge;  ///< "FROM_VIEWPOINT->TO_VIEWPOINT", empty when executable.
  /// Why it fails: an edge verdict, "not-adjacent" (consecutive viewpoints with no edge) or
  /// "unknown-viewpoint"; empty when executable.
  std::string reason;
};

/// Checks the consecutive distinct viewpoints of `viewpoints` against the edge verdicts.
PathValidation validatePath(const GraphValidation& edges, const NavGraph& graph,
                            const std::vector<std::string>& viewpoints);

/// A continuous trajectory: floor points of the body in W with their times, e.g. the
/// `trajectory` of an eval run's episodes.jsonl (docs/eval.md) or a VLN-CE-style pose list.
struct Trajectory {
  std::string instr_id;
  std::string scan;
  std::vector<double> t_s;                ///< one per point, seconds.
  std::vector<Eigen::Vector3d> points_W;  ///< floor points of the body, metres.
};

/// Reads the trajectories of an eval run's episodes.jsonl: every line's `instr_id`, `scan` and
/// `trajectory` ([t_s, x, y, z, heading_rad] samples; other fields are ignored). Throws
/// InputError naming the file and line for a malformed line or a trajectory with no samples.
std::vector<Trajectory> loadTrajectories(const std::string& path);

/// Whether the body can move along a trajectory without touching the scene: every segment
/// between consecutive points is swept (sim::CollisionWorld::sweep; the body's query cylinder,
/// so the floor and ledges below its step height do not count).
struct TrajectoryValidation {
  std::string instr_id;
  std::string scan;
  std::string robot;
  int points = 0;
  bool collision_free = true;
  int first_collision_segment = -1;  ///< index i of the segment from point i to i + 1.
  double first_collision_t_s = 0.0;  ///< the time of first contact (interpolated).
  Eigen::Vector3d first_contact_W = Eigen::Vector3d::Zero();  ///< contact point of it.
  int blocking_object = -1;                                   ///< object touched first, when known.
  std::string blocking_label;                                 ///< its label, when known.
  int colliding_segments = 0;  ///< segments whose sweep touches the scene.
  /// The deepest penetration of the body at any trajectory point, metres (0 when none is
  /// in collision).
  double max_penetration_m = 0.0;
};

TrajectoryValidation validateTrajectory(const sim::CollisionWorld& world, const sim::BodySpec& body,
                                        const Trajectory& trajectory,
                                        const std::vector<SceneObjectInfo>& objects = {});

/// One JSON line of trajectories.jsonl: instr_id, scan, robot, points, collision_free,
/// first_collision_segment, first_collision_t_s, first_contact (x, y, z), blocking_object,
/// blocking_label (null where there is no collision or it is unknown), colliding_segments,
/// max_penetration_m.
std::string trajectoryValidationJson(const TrajectoryValidation& t);

/// The results of one body over every graph, path and trajectory.
struct RobotValidation {
  std::string robot;
  std::vector<GraphValidation> graphs;
  std::vector<PathValidation> paths;
  std::vector<TrajectoryValidation> trajectories;
};

/// One JSON line of edges.jsonl (no newline): scan, from, to (viewpoint ids), robot, verdict,
/// straight_free, min_clearance_m, plan_ratio (null when not planned),
/// blocking_object (null when none), blocking_label (null when unknown).
std::string edgeValidationJson(const GraphValidation& graph_result, const NavGraph& graph,
                               const EdgeValidation& edge);
/// One JSON line of episodes.jsonl: instr_id, scan, robot, group, split, executable,
/// first_failing_edge and reason (null when executable).
std::string pathValidationJson(const PathValidation& path);
/// summary.json: per robot, edge counts and shares per verdict, and per group the episode count,
/// executable share and counts per failure reason; with trajectories, their count and
/// collision-free share; by_scan (per scan: its edges' counts, and its episodes') and by_split
/// (per split, then per scan: the episodes' counts, so a split of several worlds is never one
/// row).
std::string validationSummaryJson(const std::vector<RobotValidation>& robots);
/// The side-by-side table of the robots: one row per edge verdict (share of edges), then one
/// executable-share row per episode group, then the collision-free share of trajectories.
std::string validationTable(const std::vector<RobotValidation>& robots);

/// The RGB colour (0-255 each) that PNGs give an edge of this verdict: free green, detour blue,
/// blocked red, headroom orange, step purple, slope brown, no-floor grey.
std::array<std::uint8_t, 3> verdictColour(EdgeVerdict verdict);

/// Writes a top-down PNG (OpenCV) of one scan's graph for one body: every validated edge as a line
/// between its nodes' floor points in verdictColour(), nodes as black squares, on white; x to
/// the right, y up, at most 50 pixels a metre and 1600 pixels a side, 1 m margin around the
/// nodes. Throws InputError naming `path` when it cannot be written.
void writeGraphPng(const GraphValidation& result, const NavGraph& graph, const std::string& path);

/// Writes OUT/edges.jsonl, OUT/episodes.jsonl, OUT/summary.json and, when any robot has
/// trajectory results, OUT/trajectories.jsonl, and OUT/<scan>_<robot>.png per scan and robot
/// (writeGraphPng), creating OUT. `graphs`
/// must hold every scan of the results. Throws InputError naming the file when one cannot be
/// written.
void writeValidation(const std::vector<RobotValidation>& robots, const NavGraphSet& graphs,
                     const std::string& out_dir);

}  // namespace navbridge::bridge
