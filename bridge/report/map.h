#pragma once

// Top-down maps of worlds and episodes: one panel per storey with the mesh sliced at body height,
// the objects, the graph and an episode's paths (`navbridge map`; what is drawn and how:
// docs/reports.md).
//
// Pixels: x to the right is +x in W, up is +y (so headings, 0 = +y, point up the picture).
// pixel() gives the exact position where a point of W is drawn, for tests and overlays.
//
// Ownership: a TopDownMap copies what it draws into its picture; it keeps no reference to the
// World. Not thread-safe, const members included (the finished picture is cached): one thread
// draws one map; different maps are independent.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "bridge/episode/runner.h"
#include "bridge/world/world.h"

namespace navbridge::bridge {

/// An RGB colour, 0-255 each.
using Rgb = std::array<std::uint8_t, 3>;

/// Colours of the map's elements (the legend uses the same ones).
namespace map_colours {
constexpr Rgb kBackground{255, 255, 255};
constexpr Rgb kFloor{228, 224, 214};
constexpr Rgb kRaised{178, 178, 178};  ///< walkable-looking surfaces above the floor (stairs)
constexpr Rgb kStructure{64, 64, 64};  ///< walls, door frames, ... within the height band
constexpr Rgb kObject{206, 176, 134};  ///< objects of objects.json within the band
constexpr Rgb kObjectEdge{140, 105, 60};
constexpr Rgb kGraphEdge{150, 150, 165};
constexpr Rgb kGraphNode{40, 40, 60};
constexpr Rgb kReference{90, 200, 90};
constexpr Rgb kPlanned{255, 150, 0};
constexpr Rgb kTrajectory{20, 90, 235};
constexpr Rgb kContact{235, 0, 235};
constexpr Rgb kStart{0, 150, 0};
constexpr Rgb kGoal{215, 0, 0};
constexpr Rgb kLocalised{0, 110, 60};        ///< rings on the localised nodes (discrete path)
constexpr Rgb kOffGraph{255, 60, 0};         ///< crosses where an action ended off the graph
constexpr Rgb kDroppedFloor{244, 150, 150};  ///< walkable floor build-graph dropped
constexpr Rgb kDroppedLabel{150, 0, 0};
constexpr Rgb kFailedMove{0, 160, 180};  ///< dashed: the target of a move that failed
constexpr Rgb kFailedMoveLabel{0, 85, 100};
}  // namespace map_colours

/// A storey: its index (0 = ground) and floor height in W, m.
struct MapLevel {
  int index = 0;
  double floor_z = 0.0;
};

/// The storeys of a world: the distinct (floor, floor_z) of objects.json's rooms when it has
/// rooms, otherwise clusters of the nodes' floor-point heights (heights within 0.5 m of each
/// other; clusters holding fewer than max(3, 5% of the nodes), such as stair landings, are not
/// storeys). Sorted by height; never empty.
std::vector<MapLevel> worldLevels(const World& world);

struct MapOptions {
  double px_per_m = 64.0;  ///< scale, unless the panel would exceed max_panel_px.
  int max_panel_px = 1800;
  /// The slice: geometry between floor_z + slice_bottom_m and floor_z + slice_top_m (and below
  /// the next storey's floor) is drawn as an obstacle. Set them to the body's step height and
  /// height (`fromBody`).
  double slice_bottom_m = 0.15;
  double slice_top_m = 1.5;
  double margin_m = 0.5;
  std::vector<int> floors;  ///< storey indices to draw; empty: all.
  bool labels = true;       ///< object and room labels.
  std::string title;        ///< the heading line; empty: the world's name.
  /// The part of W (x, y) the panels show, grown by margin_m; unset: the scene's and the graph's
  /// bounds. An episode's crop (episodeBounds).
  std::optional<Eigen::AlignedBox2d> region_W;
  /// Added to the shown part (x, y; empty by default), e.g. an episode's bounds on an uncropped
  /// map so that its success circle is not clipped.
  Eigen::AlignedBox2d include_W;

  /// How writeEpisodeMap chooses the shown part: kAuto crops to the episode (autoCrop) when
  /// the whole scene's panel would be more than kAutoCropRatio times as wide or as tall as the
  /// cropped one; kOn always, kOff never.
  enum class Crop { kAuto, kOn, kOff };
  Crop crop = Crop::kAuto;
  static constexpr double kAutoCropRatio = 2.0;

  /// The slice of `body`: from its step height to its height.
  static MapOptions fromBody(const sim::BodySpec& body);
};

/// What an episode of an eval run (RUN_DIR/episodes.jsonl, docs/eval.md) puts on a map.
struct MapEpisode {
  std::string instr_id;
  std::string scan;
  std::vector<std::string> reference_path;  ///< viewpoints; empty for records without one.
  std::vector<std::string> discrete_path;   ///< localised viewpoints.
  std::vector<Eigen::Vector3d> trajectory_W;
  std::vector<std::vector<Eigen::Vector3d>> planned_paths;  ///< one per action with a plan.
  std::vector<ContactRecord> contacts;
  /// Where the body was when an action ended off the graph (localised to the nearest visible
  /// node beyond localise_radius): the trajectory sample at that action's end.
  std::vector<Eigen::Vector3d> off_graph_W;
  /// An action that failed (outcome other than "reached"): the target the agent chose, where
  /// the body was when the action began (the trajectory sample at its start), and why.
  struct FailedMove {
    std::string target;  ///< viewpoint id.
    Eigen::Vector3d from_W = Eigen::Vector3d::Zero();
    std::string outcome;  ///< actionOutcomeName(), e.g. "no-plan", "blocked".
    std::string reason;   ///< the record's details, possibly empty.
  };
  std::vector<FailedMove> failed_moves;
  /// Lines for the map's notes: end, first failure, successes, navigation error, contacts.
  std::vector<std::string> summary;
};

/// What `record` puts on a map.
MapEpisode mapEpisode(const EpisodeRecord& record);
/// Reads an episode from one record of episodes.jsonl (the JSON text of one line). Throws
/// InputError naming `source` for a malformed record.
MapEpisode parseMapEpisode(const std::string& json_line, const std::string& source);
/// The record of `instr_id` in `episodes_jsonl`; throws InputError naming the file when absent.
MapEpisode loadMapEpisode(const std::string& episodes_jsonl, const std::string& instr_id);

/// The episode's extent in W (x, y): its reference path, discrete path, trajectory, planned
/// paths, failed moves (start and target), contacts, off-graph ends and the success circle of
/// `success_radius_m` around the goal (the reference path's last node). Throws InputError for a
/// viewpoint not in `graph`.
Eigen::AlignedBox2d episodeBounds(const MapEpisode& episode, const NavGraph& graph,
                                  double success_radius_m = 3.0);

/// Whether writeEpisodeMap crops with options.crop == kAuto: `full_W` (the whole scene and
/// graph) is more than MapOptions::kAutoCropRatio times as wide or as tall as `episode_W`, both
/// grown by `margin_m` on every side. False when either is empty.
bool autoCrop(const Eigen::AlignedBox2d& full_W, const Eigen::AlignedBox2d& episode_W,
              double margin_m);

/// The bounds (x, y) of `world`'s scene and graph: what an uncropped map shows, before margins.
Eigen::AlignedBox2d worldBounds(const World& world);

/// A rectangle of a map's picture in pixels: left column, top row, width, height.
struct MapRect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
};

/// A label placed on a map: its text and its rectangle (the text's white outline included).
struct MapLabel {
  std::string text;
  MapRect rect;
};

/// The colour of one graph edge (nodes by index), for edgeColours of drawGraph.
struct MapEdgeColour {
  int from = -1;
  int to = -1;
  Rgb colour{0, 0, 0};
};

class TopDownMap;

/// The map of one eval episode, as writeEpisodeMap draws it (the picture for tests and callers
/// that add to it).
std::unique_ptr<TopDownMap> episodeMap(const World& world, const MapEpisode& episode,
                                       const MapOptions& options);

/// The map of one eval episode: `world`'s sliced mesh, graph and the episode, its summary as
/// notes, written to `png_path`. Without options.floors, only the storeys the episode visits.
/// Without options.region_W, options.crop chooses between the episode's bounds (episodeBounds,
/// with a margin of at least 1 m) and the whole world's (worldBounds, extended to the episode's);
/// the success circle is inside either.
void writeEpisodeMap(const World& world, const MapEpisode& episode, const MapOptions& options,
                     const std::string& png_path);

class TopDownMap {
 public:
  /// The map of `world` (loaded with its mesh; throws InputError naming the world otherwise, and
  /// for a storey in options.floors the world does not have). Draws the sliced mesh and the
  /// labels.
  TopDownMap(const World& world, const MapOptions& options);
  ~TopDownMap();
  TopDownMap(const TopDownMap&) = delete;
  TopDownMap& operator=(const TopDownMap&) = delete;

  /// The storeys drawn, left to right.
  const std::vector<MapLevel>& levels() const;
  /// The index into levels() of the storey a point at height z belongs to (from 0.5 m below its
  /// floor to 0.5 m below the next one), or -1 when that storey is not drawn.
  int levelOf(double z) const;
  /// Where `p_W` is drawn: (column, row) in the picture, the centre of pixel (c, r) being at
  /// (c, r) (OpenCV's convention: round to get the pixel); nullopt when its storey is not drawn.
  std::optional<Eigen::Vector2d> pixel(const Eigen::Vector3d& p_W) const;

  /// Draws the graph: edges (in `edge_colours` where given, grey otherwise) and nodes. An edge
  /// between storeys is drawn on both.
  void drawGraph(const NavGraph& graph, const std::vector<MapEdgeColour>& edge_colours = {},
                 const std::vector<std::pair<std::string, Rgb>>& edge_legend = {});
  /// Draws an episode: reference path, planned paths, trajectory, failed moves (a dashed line
  /// from where the body was to the target it tried, labelled with the outcome), the localised
  /// nodes (rings), off-graph action ends (crosses), start, goal (with the success radius),
  /// contacts on top. `graph` places the viewpoints. Throws InputError for a viewpoint not in
  /// the graph. The panels show only what the constructor's options chose: set region_W or
  /// include_W from episodeBounds() so that nothing is clipped (writeEpisodeMap does).
  void drawEpisode(const MapEpisode& episode, const NavGraph& graph, double success_radius_m = 3.0);
  /// Shades floor cells (their floor points; squares of cell_m) in `colour`, writes `label` at
  /// their mean point (nothing when empty) and adds `legend` to the legend's areas. For regions
  /// of walkable floor, e.g. the ones build-graph dropped.
  void drawCells(const std::vector<Eigen::Vector3d>& cells_W, double cell_m, const Rgb& colour,
                 const std::string& label, const std::string& legend);
  /// Adds a line of text under the legend (episode outcome, metrics, ...).
  void addNote(const std::string& text);
  /// The labels of the finished picture (rooms, objects, shaded cells, failed moves), where
  /// they are. Each is placed at its spot or at the first of a few offsets around it where it
  /// lies inside its panel and overlaps no label placed before it, no graph node, marker (start,
  /// goal, contacts, final position) or scale bar; one that fits nowhere is left out. Failed
  /// moves are placed first, then cells, rooms, objects.
  std::vector<MapLabel> placedLabels() const;
  /// How many labels fitted nowhere and were left out.
  int skippedLabels() const;

  /// The map area of storey levels()[k] in the picture (below its title; x, y: left column, top
  /// row).
  MapRect panelArea(int k) const;

  int width() const;
  int height() const;
  /// The colour of a pixel of the finished picture (legend and heading included).
  Rgb at(int column, int row) const;
  /// Writes the picture (legend and heading drawn) as PNG; throws InputError naming `path` when
  /// it cannot be written.
  void writePng(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace navbridge::bridge
