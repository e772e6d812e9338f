#pragma once

// GraphSim: MatterSim's discrete "teleport" simulator on the navigation graph, without rendering
// (spec/VLN-FORMATS.md §2.2-2.6, §2.8).
//
// The agent stands on a viewpoint (a node of a NavGraph) and looks along a camera heading and
// elevation. An action either turns the camera, or teleports the agent to one of the
// navigableLocations offered in the current state, or both. The rules (heading wrap, elevation
// clamp or 30-degree grid, which neighbours are offered and in which order) are MatterSim's,
// computed with the same float32 positions and the same float/double mix, so a GraphSim and a
// MatterSim Simulator with rendering disabled produce the same states.
//
// Frames and units: positions are in the scan's world frame W (z up, metres) and are the camera
// centres of the viewpoints. Angles are in radians. A heading is measured in the x-y plane from
// +y, clockwise seen from above (heading 0 faces +y, pi/2 faces +x); elevation is the angle above
// the x-y plane, positive up (sim/core/angles.h).
//
// Naming: the state and method names are MatterSim's (newEpisode, makeAction, scanId,
// navigableLocations, rel_heading, ...) so that code and documentation written for MatterSim
// read the same here.
//
// Ownership and thread safety: a GraphSim keeps a reference to a NavGraphSet, which must outlive
// it and is only read, so any number of GraphSims (one per thread) may share one NavGraphSet. A
// GraphSim itself holds only per-agent state and is not thread-safe: use one per thread.
//
// Errors: bad arguments (list lengths, unknown scan or viewpoint, excluded viewpoint, invalid
// action index, non-finite angles, bad config) throw navbridge::InputError, whose what() reads
// "<method>: <argument>[<agent>]: <message>"; MatterSim's wording is kept in the message
// ("Could not find viewpointId", "is excluded from the connectivity graph", "Invalid action
// index"). Every argument is checked before any agent changes, so after an exception the
// simulator is exactly as it was (MatterSim may have updated earlier agents of the batch).

#include <random>
#include <string>
#include <vector>

#include "bridge/graph/nav_graph.h"

namespace navbridge::bridge {

/// MatterSim's settings (spec §2.1-2.2), with its defaults. A plain struct: fill it, then hand
/// it to GraphSim. The camera size and vertical field of view matter only through the
/// horizontal field of view used by restricted navigation (§2.6); nothing is rendered.
struct GraphSimConfig {
  int camera_width_px = 320;   ///< Camera image width, pixels (> 0).
  int camera_height_px = 240;  ///< Camera image height, pixels (> 0).
  double vfov_rad = 0.8;       ///< Vertical field of view, radians (finite, > 0).
  /// Elevation limits in continuous mode, radians; ignored in discretized mode. Change them with
  /// setElevationLimits(), which enforces MatterSim's rule.
  double min_elevation_rad = -0.94;
  double max_elevation_rad = 0.94;
  /// MatterSim's setDiscretizedViewingAngles: headings snap to 30-degree steps and elevations to
  /// {-30, 0, +30} degrees, and viewIndex is set (§2.5).
  bool discretized_views = false;
  /// MatterSim's setRestrictedNavigation: only neighbours inside the horizontal field of view are
  /// offered as navigableLocations (§2.6).
  bool restricted_navigation = true;
  int batch_size = 1;  ///< Number of agents stepped together (>= 1).
  /// Seeds the engine that picks newRandomEpisode's viewpoints (MatterSim's setSeed).
  int seed = 1;

  /// MatterSim's setElevationLimits: accepts the limits, and returns true, only if
  /// -pi/2 < min_rad < 0 < max_rad < pi/2; otherwise returns false and changes nothing.
  bool setElevationLimits(double min_rad, double max_rad);
};

/// A viewpoint as seen from the agent: MatterSim's Viewpoint (spec §2.4).
struct ViewPoint {
  /// The viewpoint id. It points into the NavGraph's records (so a state copies no strings);
  /// null only in a state that no episode has set yet. Read it through viewpointId().
  const std::string* viewpoint_id = nullptr;
  int ix = 0;      ///< Index of the record in the scan's connectivity file.
  double x = 0.0;  ///< Camera centre in W, metres, as MatterSim parses it (float32 widened).
  double y = 0.0;
  double z = 0.0;
  /// Signed horizontal angle from the camera heading to the target, radians, positive to the
  /// right, in [-pi, pi]. Zero for the current location.
  double rel_heading = 0.0;
  /// Elevation angle of the target above the horizontal, minus the camera elevation, radians.
  double rel_elevation = 0.0;
  /// 3-D euclidean distance from the current camera centre to the target's, metres.
  double rel_distance = 0.0;

  /// The viewpoint id (the 32-hex-character image_id), or "" before any episode.
  const std::string& viewpointId() const;
};

/// One agent's state: MatterSim's SimState without images (spec §2.4).
///
/// Consistency rule: for every entry v of navigableLocations, with h = heading + v.rel_heading
/// and e = elevation + v.rel_elevation, v's position is location's position plus
/// v.rel_distance * (sin h cos e, cos h cos e, sin e), up to float32 rounding.
struct SimState;

/// MatterSim's camera update of `state`: the heading wrapped to [0, 2*pi); with discretized views
/// heading and elevation snapped to the 12 x 3 grid and viewIndex set, otherwise the elevation
/// clamped to the config's limits.
void setViewAngles(const GraphSimConfig& config, SimState& state, double heading_rad,
                   double elevation_rad);

/// MatterSim's populateNavigable: state.navigableLocations becomes state.location followed by
/// the neighbours of state.location.ix in `graph` (in the field of view when navigation is
/// restricted), seen from `camera_W` (the node's own camera in teleport mode, a body's true
/// camera when embodied) with MatterSim's float32 arithmetic, sorted by angular distance from
/// the view direction (ties in file order). `keys` is scratch; `candidate_of`, when given,
/// receives per entry its index in graph.neighbours (-1 for the location).
void populateNavigable(const GraphSimConfig& config, const NavGraph& graph,
                       const Eigen::Vector3f& camera_W, SimState& state, std::vector<double>& keys,
                       std::vector<int>* candidate_of = nullptr);

/// Measures the rel_* of state.navigableLocations[1...] again, from `camera_W`, with
/// populateNavigable's arithmetic, keeping the entries and their order. The embodied MatterSim
/// offers the localised node's candidates in the node's order (what agents index) measured from
/// where the body stands (docs/python.md).
void remeasureNavigable(const NavGraph& graph, const Eigen::Vector3f& camera_W, SimState& state);

struct SimState {
  std::string scanId;      ///< The scan the agent is in.
  int step = 0;            ///< makeAction calls since newEpisode (turns and stays included).
  ViewPoint location;      ///< The current viewpoint; its rel_* fields are 0.
  double heading = 0.0;    ///< Camera heading, radians, in [0, 2*pi).
  double elevation = 0.0;  ///< Camera elevation, radians.
  /// In discretized mode, 12 * level + heading step, where level 0 looks down (-30 degrees), 1
  /// at the horizon and 2 up (+30 degrees), and the heading step is heading / 30 degrees; so
  /// 0..35. Always 0 in continuous mode.
  int viewIndex = 0;
  /// The action candidates (§2.6). Entry 0 is always the current location (action 0 = stay);
  /// the rest are the adjacent viewpoints offered (inside the horizontal field of view when
  /// navigation is restricted), in ascending order of sqrt(rel_heading^2 + rel_elevation^2),
  /// ties kept in the connectivity file's order.
  std::vector<ViewPoint> navigableLocations;
};

/// The batched simulator. All agents share one config; each may be in a different scan.
class GraphSim {
 public:
  /// Prepares `config.batch_size` agents. `graphs` is kept by reference and must outlive the
  /// simulator. Throws InputError naming the GraphSimConfig field when the config is invalid
  /// (batch size < 1, non-positive camera size, non-finite or non-positive vfov, elevation
  /// limits that setElevationLimits would refuse).
  GraphSim(const NavGraphSet& graphs, GraphSimConfig config = {});
  /// A temporary NavGraphSet would dangle: keep the set alive outside the simulator.
  GraphSim(NavGraphSet&& graphs, GraphSimConfig config = {}) = delete;

  GraphSim(const GraphSim&) = delete;
  GraphSim& operator=(const GraphSim&) = delete;

  /// Starts an episode for every agent: agent i at viewpointIds[i] of scanIds[i], looking at
  /// (headings[i], elevations[i]) set by the rules of §2.5, step 0. Each list must have
  /// batch_size entries. Throws InputError for a wrong list length, an unknown scan, an
  /// unknown or excluded viewpoint, or a non-finite angle.
  void newEpisode(const std::vector<std::string>& scanIds,
                  const std::vector<std::string>& viewpointIds, const std::vector<double>& headings,
                  const std::vector<double>& elevations);

  /// Starts an episode for every agent at a random included viewpoint of scanIds[i], elevation
  /// 0, exactly as MatterSim draws them: the node index is uniform over all records from a
  /// std::default_random_engine seeded once with config.seed (it advances across calls); an
  /// excluded node is replaced by the next included one, wrapping. The headings are uniform in
  /// [0, 2*pi) from a std::default_random_engine created with its default seed on every call, so
  /// every call draws the same headings. Throws InputError for a wrong list length, an unknown
  /// scan or a scan without included viewpoints.
  void newRandomEpisode(const std::vector<std::string>& scanIds);

  /// The viewpoint newRandomEpisode would draw for `scanId`, drawn from the same engine (which
  /// advances): MatterSim v0.1's newEpisode with an empty viewpoint id starts there, with the
  /// heading and elevation it was given. Throws InputError for an unknown scan or a scan without
  /// included viewpoints.
  std::string drawRandomViewpoint(const std::string& scanId);

  /// Steps every agent: agent i moves to navigableLocations[indices[i]] (0 stays), step += 1,
  /// then its camera turns by (headingDeltas[i], elevationDeltas[i]) radians (in discretized
  /// mode a delta counts only by its sign: +-30 degrees or 0) and navigableLocations is
  /// recomputed. A move keeps the camera heading. Throws InputError for a wrong list length, an
  /// invalid index, a non-finite delta, or when no episode has been started. Allocates nothing
  /// once the episode has started.
  void makeAction(const std::vector<int>& indices, const std::vector<double>& headingDeltas,
                  const std::vector<double>& elevationDeltas);

  /// The agents' states, batch_size entries. The references stay valid for the simulator's
  /// lifetime; the contents change on the next newEpisode / makeAction.
  const std::vector<SimState>& getState() const { return states_; }

  /// MatterSim's setElevationLimits, usable at any time; see GraphSimConfig::setElevationLimits.
  /// New limits apply from the next newEpisode / makeAction.
  bool setElevationLimits(double min_rad, double max_rad);
  /// Camera size and vertical field of view (MatterSim applies them on every call too). They
  /// apply from the next newEpisode / makeAction. Throw InputError for invalid values.
  void setCameraResolution(int width_px, int height_px);
  void setCameraVFOV(double vfov_rad);

  const GraphSimConfig& config() const { return config_; }
  int batchSize() const { return config_.batch_size; }
  const NavGraphSet& graphs() const { return graphs_; }

 private:
  void checkBatchSize(const char* method, const char* argument, std::size_t size) const;
  const NavGraph& graphOf(const char* method, const std::vector<std::string>& scanIds,
                          std::size_t agent) const;
  void startAgent(std::size_t agent, const NavGraph& graph, int ix, double heading,
                  double elevation);
  int drawStart(const NavGraph& graph);

  const NavGraphSet& graphs_;
  GraphSimConfig config_;
  std::vector<SimState> states_;
  std::vector<const NavGraph*> agent_graphs_;    // per agent; null before its first episode
  std::vector<std::vector<double>> sort_keys_;   // per agent scratch, parallel to candidates
  std::default_random_engine viewpoint_engine_;  // MatterSim's NavGraph generator
};

}  // namespace navbridge::bridge
