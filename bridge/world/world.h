#pragma once

// World folders (docs/worlds.md): world.yaml, a scene mesh, connectivity.json, objects.json and
// episodes/.
//
// Reading: loadWorld(dir) parses world.yaml strictly, checks that every file it names exists,
// and loads the navigation graph, the semantic objects and (unless skipped) the scene mesh.
// Errors are InputError naming the file and the key or JSON field path, for example
// "worlds/house0001/world.yaml: up_axis: expected z or y, got x" or
// "worlds/house0001/objects.json: objects[3].size: expected 3 numbers, got 2".
//
// Writing: writeWorldYaml and writeObjectsJson write the same formats, byte-identically for equal
// inputs, so the world generator and loadWorld share one definition of the format. What they
// write always loads back (they check by parsing it before writing the file).
//
// Frames and units: everything is in the world frame W, z up, metres, radians.
//
// Ownership and thread safety: a World is a plain value, immutable after loading, and may be
// read by any number of threads. Its graph is held by std::shared_ptr<const NavGraph> so that
// simulators and planners may keep the graph beyond the World's lifetime. A NavGraphSet owns its
// graphs by unique_ptr, so addWorldGraph gives the set its own copy of the world's graph (same
// records, scan id and source; the copy costs O(records²) and fills its own shortest-path cache).

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "bridge/graph/nav_graph.h"
#include "sim/scene.h"

namespace navbridge::bridge {

/// The contents of world.yaml. Paths are as written in the file: relative to the world folder
/// (absolute paths are accepted too).
///
/// Keys: `name` (required), `units` (optional, only "metres"), `up_axis` (optional, z or y,
/// default z), `scale` (optional, finite and > 0, default 1), `mesh` (required), `connectivity`
/// (required), `objects` (optional), `episodes` (optional map: name -> file), `provenance`
/// (optional map: key -> free-form string). Any other key is an error.
struct WorldSpec {
  std::string name;  ///< the world's name; also the scan id of its graph and episodes.
  sim::UpAxis up_axis = sim::UpAxis::kZ;  ///< the mesh file's up axis.
  double scale = 1.0;        ///< multiplies mesh coordinates after the up-axis change (unitless).
  std::string mesh;          ///< the scene mesh file.
  std::string connectivity;  ///< the navigation graph, Matterport3D connectivity format.
  std::string objects;       ///< objects.json, or empty when the world has none.
  std::map<std::string, std::string> episodes;    ///< episode set name -> file.
  std::map<std::string, std::string> provenance;  ///< free-form: generator, seed, source, ...
};

/// A room of objects.json.
struct RoomInfo {
  std::string id;           ///< unique among the rooms, non-empty ("r3").
  std::string type;         ///< "kitchen", "bedroom", ...
  int floor = 0;            ///< storey index, 0 = ground floor.
  double floor_z = 0.0;     ///< height of the room's floor in W, m.
  Eigen::AlignedBox2d box;  ///< footprint [xmin, ymin] to [xmax, ymax] in W, m.
};

/// An object of objects.json: an oriented box in W.
struct SceneObjectInfo {
  int id = -1;         ///< unique, >= 0; triangles of mesh "object:<id>" carry it.
  std::string label;   ///< class name, non-empty ("fridge").
  std::string colour;  ///< colour name ("white"), or empty when unknown.
  std::string room;    ///< id of the room it stands in, or empty for none.
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< box centre in W, m.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();    ///< full extents along the box axes, m, >= 0.
  double yaw = 0.0;  ///< box rotation about +z, rad, counter-clockwise seen from above.
};

/// The parsed contents of an objects.json file.
struct WorldObjects {
  std::vector<RoomInfo> rooms;
  std::vector<SceneObjectInfo> objects;
};

struct WorldLoadOptions {
  /// false: skip loading the mesh (graph-only use: scoring, teleport, sampling). The mesh file
  /// must still exist; World::scene is then empty.
  bool load_mesh = true;
};

/// A loaded world folder.
struct World {
  std::string dir;  ///< the folder, as given to loadWorld.
  WorldSpec spec;
  /// The scene in W (up axis and scale applied); nullopt when loaded without the mesh.
  std::optional<sim::Scene> scene;
  std::shared_ptr<const NavGraph> graph;  ///< scan id = spec.name; never null.
  std::vector<RoomInfo> rooms;            ///< empty when the world has no objects.json.
  std::vector<SceneObjectInfo> objects;   ///< in file order.

  const std::string& name() const { return spec.name; }
  /// The object with this id, or nullptr.
  const SceneObjectInfo* findObject(int id) const;
  /// The room with this id, or nullptr.
  const RoomInfo* findRoom(std::string_view id) const;

  /// Paths of the world's files (the folder joined with the path in world.yaml).
  std::string meshPath() const;
  std::string connectivityPath() const;
  /// Empty when the world has no objects.json.
  std::string objectsPath() const;
  /// The file of episode set `set_name`; throws InputError naming world.yaml when there is none.
  std::string episodesPath(const std::string& set_name) const;
};

/// Loads the world in folder `dir`. Throws InputError naming the file and key or field: for
/// world.yaml an unknown or duplicate key, a wrong type, a missing required key, a missing file,
/// an unknown up axis or units other than metres; for objects.json any malformed field,
/// duplicate ids or an unknown room; for the mesh whatever sim::loadScene reports, and an object
/// id of the mesh that objects.json (when the world has one) does not list; for the graph
/// whatever parseConnectivity and NavGraph report.
World loadWorld(const std::string& dir, const WorldLoadOptions& options = {});

/// Parses world.yaml text strictly (the checks of loadWorld that need no other file). `source`
/// names it in messages.
WorldSpec parseWorldYaml(const std::string& text, const std::string& source);

/// Parses objects.json text strictly: {"rooms": [...], "objects": [...]}, both required, every
/// field of docs/worlds.md required, no others; ids unique; an object's room is empty or a room
/// id; sizes >= 0; boxes with min <= max.
WorldObjects parseObjectsJson(const std::string& text, const std::string& source);

/// The world.yaml text of `spec`: a comment line, then the keys in the order of docs/worlds.md
/// (units is always written as metres; objects, episodes and provenance only when non-empty;
/// episodes and provenance sorted by key, provenance values quoted). Throws InputError naming
/// `source` when the text would not load back (e.g. an empty name or a scale <= 0).
std::string worldYamlText(const WorldSpec& spec, const std::string& source = "world.yaml");

/// Writes worldYamlText(spec) to `path`. Throws InputError naming `path` when the spec is
/// invalid or the file cannot be written.
void writeWorldYaml(const WorldSpec& spec, const std::string& path);

/// The objects.json text: rooms then objects, one compact JSON object per line, in the order
/// given, numbers in shortest round-trip form. Throws InputError naming `source` when the text
/// would not load back (duplicate ids, unknown room, non-finite numbers, ...).
std::string objectsJsonText(const std::vector<RoomInfo>& rooms,
                            const std::vector<SceneObjectInfo>& objects,
                            const std::string& source = "objects.json");

/// Writes objectsJsonText(rooms, objects) to `path`; throws InputError naming `path`.
void writeObjectsJson(const std::vector<RoomInfo>& rooms,
                      const std::vector<SceneObjectInfo>& objects, const std::string& path);

/// Adds a copy of the world's graph to `set` (see the ownership note above). Throws InputError
/// when the set already holds a scan of that name.
void addWorldGraph(NavGraphSet& set, const World& world);

/// Loads the graphs of several world folders (without meshes) into one set, in the given order.
/// Throws InputError as loadWorld does, and for two worlds with the same name.
NavGraphSet loadWorldGraphs(const std::vector<std::string>& dirs);

/// The episode files of the sets named `sets` (world.yaml's `episodes`, e.g. val_seen_r2r) of
/// the worlds in `dirs`, set by set, in the order of `dirs`. Throws InputError naming `option`
/// when `dirs` is empty or no world has a set.
std::vector<std::string> episodeSetFiles(const std::vector<std::string>& dirs,
                                         const std::vector<std::string>& sets,
                                         const std::string& option);

}  // namespace navbridge::bridge
