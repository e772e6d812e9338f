#include "bridge/world/world.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <system_error>
#include <unordered_set>
#include <utility>

#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/yaml_config.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

constexpr const char* kWorldKeys =
    "name, units, up_axis, scale, mesh, connectivity, objects, "
    "episodes, provenance";

std::string joinPath(const std::string& dir, const std::string& rel) {
  return (fs::path(dir) / fs::path(rel)).string();
}

// Reads a map of strings (episodes, provenance); `paths`: the values are file names.
std::map<std::string, std::string> yamlStringMap(const YAML::Node& node, const std::string& source,
                                                 const std::string& field, bool paths) {
  std::map<std::string, std::string> out;
  for (const yaml::Entry& e : yaml::entries(node, source, field)) {
    out.emplace(e.key, yaml::string(e.value, source, e.field, paths));
  }
  return out;
}

// Object fields of objects.json, checked for unknown members.
void expectFields(const JsonCursor& c, std::initializer_list<const char*> names) {
  c.expectObject();
  for (const auto& item : c.json().items()) {
    const bool known =
        std::any_of(names.begin(), names.end(), [&](const char* n) { return item.key() == n; });
    if (!known) {
      std::string list;
      for (const char* n : names) list += (list.empty() ? "" : ", ") + std::string(n);
      const std::string path = c.path().empty() ? item.key() : c.path() + "." + item.key();
      throw InputError(c.source(), path, "unknown field (expected " + list + ")");
    }
  }
}

int jsonIntIn(const JsonCursor& c, std::int64_t lo, std::int64_t hi) {
  const std::int64_t v = c.asInt();
  if (v < lo || v > hi) c.fail(fmt::format("expected an integer in [{}, {}], got {}", lo, hi, v));
  return static_cast<int>(v);
}

std::vector<double> jsonNumbers(const JsonCursor& c, std::size_t n, const char* what) {
  if (!c.isArray() || c.arraySize() != n) {
    c.fail(fmt::format(
        "expected {} numbers {}, got {}", n, what,
        c.isArray() ? std::to_string(c.arraySize()) + " elements" : jsonTypeName(c.json())));
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = c[i].asDouble();
  return out;
}

std::string jsonNonEmpty(const JsonCursor& c) {
  std::string s = c.asString();
  if (s.empty()) c.fail("expected a non-empty string");
  return s;
}

void requireFile(const std::string& yaml_source, const std::string& key, const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(yaml_source, key, "file not found: " + path);
  }
}

void writeText(const std::string& text, const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, "", "cannot open file for writing");
  out << text;
  out.close();
  if (!out) throw InputError(path, "", "write error");
}

std::string formatScale(double scale) {
  // Shortest round-trip form, with ".0" on integers so that the value reads as a number.
  if (std::isfinite(scale) && scale == std::floor(scale) && std::fabs(scale) < 1e15) {
    return fmt::format("{:.1f}", scale);
  }
  return fmt::format("{}", scale);
}

// Checks a world's files and loads its graph (the shared part of loadWorld and loadWorldGraphs).
struct WorldFiles {
  std::string yaml_path;
  WorldSpec spec;
};

WorldFiles readWorldSpec(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "", "not a world folder (no such folder)");
  WorldFiles out;
  // The folder's path is recorded in run summaries (JSON), so it must be UTF-8 like the name.
  requireUtf8(dir, escapeInvalidUtf8(dir), "folder");
  out.yaml_path = joinPath(dir, "world.yaml");
  if (!fs::is_regular_file(out.yaml_path, ec)) {
    throw InputError(out.yaml_path, "", "cannot open file (a world folder needs a world.yaml)");
  }
  out.spec = parseWorldYaml(readFileText(out.yaml_path), out.yaml_path);
  const WorldSpec& s = out.spec;
  requireFile(out.yaml_path, "mesh", joinPath(dir, s.mesh));
  requireFile(out.yaml_path, "connectivity", joinPath(dir, s.connectivity));
  if (!s.objects.empty()) requireFile(out.yaml_path, "objects", joinPath(dir, s.objects));
  for (const auto& [set_name, file] : s.episodes) {
    requireFile(out.yaml_path, "episodes." + set_name, joinPath(dir, file));
  }
  return out;
}

std::unique_ptr<NavGraph> loadGraph(const std::string& dir, const WorldSpec& spec) {
  const std::string path = joinPath(dir, spec.connectivity);
  return std::make_unique<NavGraph>(spec.name, parseConnectivity(readFileText(path), path), path);
}

}  // namespace

const SceneObjectInfo* World::findObject(int id) const {
  auto it = std::find_if(objects.begin(), objects.end(),
                         [id](const SceneObjectInfo& o) { return o.id == id; });
  return it == objects.end() ? nullptr : &*it;
}

const RoomInfo* World::findRoom(std::string_view id) const {
  auto it =
      std::find_if(rooms.begin(), rooms.end(), [id](const RoomInfo& r) { return r.id == id; });
  return it == rooms.end() ? nullptr : &*it;
}

std::string World::meshPath() const { return joinPath(dir, spec.mesh); }
std::string World::connectivityPath() const { return joinPath(dir, spec.connectivity); }
std::string World::objectsPath() const {
  return spec.objects.empty() ? std::string() : joinPath(dir, spec.objects);
}

std::string World::episodesPath(const std::string& set_name) const {
  auto it = spec.episodes.find(set_name);
  if (it == spec.episodes.end()) {
    std::string known;
    for (const auto& kv : spec.episodes) known += (known.empty() ? "" : ", ") + kv.first;
    throw InputError(joinPath(dir, "world.yaml"), "episodes",
                     fmt::format("no episode set \"{}\" (the world has: {})", set_name,
                                 known.empty() ? "none" : known));
  }
  return joinPath(dir, it->second);
}

WorldSpec parseWorldYaml(const std::string& text, const std::string& source) {
  const YAML::Node root =
      yaml::parseMapping(text, source, fmt::format("world keys ({})", kWorldKeys));
  WorldSpec spec;
  std::set<std::string> seen;
  for (const yaml::Entry& entry : yaml::entries(root, source)) {
    const std::string& key = entry.key;
    const YAML::Node& v = entry.value;
    seen.insert(key);
    if (key == "name") {
      spec.name = yaml::string(v, source, key, true);
      requireUtf8(spec.name, source, key);  // it goes into every record as the scan id
      if (spec.name.find_first_of(" \t\r\n/\\") != std::string::npos) {
        throw InputError(source, key,
                         "expected a name without spaces or slashes (it is the scan id), got \"" +
                             spec.name + "\"");
      }
    } else if (key == "units") {
      const std::string units = yaml::string(v, source, key);
      if (units != "metres") throw InputError(source, key, "expected metres, got " + units);
    } else if (key == "up_axis") {
      spec.up_axis = sim::parseUpAxis(yaml::string(v, source, key), source, key);
    } else if (key == "scale") {
      spec.scale = yaml::number(v, source, key);
      if (!(spec.scale > 0.0)) {
        throw InputError(source, key, "expected a number > 0, got " + v.Scalar());
      }
    } else if (key == "mesh") {
      spec.mesh = yaml::string(v, source, key, true);
    } else if (key == "connectivity") {
      spec.connectivity = yaml::string(v, source, key, true);
    } else if (key == "objects") {
      spec.objects = yaml::string(v, source, key, true);
    } else if (key == "episodes") {
      spec.episodes = yamlStringMap(v, source, key, true);
    } else if (key == "provenance") {
      spec.provenance = yamlStringMap(v, source, key, false);
    } else {
      throw InputError(source, key, fmt::format("unknown key (expected {})", kWorldKeys));
    }
  }
  for (const char* required : {"name", "mesh", "connectivity"}) {
    if (!seen.count(required)) throw InputError(source, required, "missing key");
  }
  return spec;
}

WorldObjects parseObjectsJson(const std::string& text, const std::string& source) {
  const Json doc = parseJson(text, source);
  const JsonCursor top(doc, source);
  expectFields(top, {"rooms", "objects"});
  WorldObjects out;

  const JsonCursor rooms = top["rooms"];
  rooms.expectArray();
  std::unordered_set<std::string> room_ids;
  for (std::size_t i = 0; i < rooms.arraySize(); ++i) {
    const JsonCursor r = rooms[i];
    expectFields(r, {"id", "type", "floor", "floor_z", "box"});
    RoomInfo room;
    room.id = jsonNonEmpty(r["id"]);
    room.type = jsonNonEmpty(r["type"]);
    room.floor =
        jsonIntIn(r["floor"], std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
    room.floor_z = r["floor_z"].asDouble();
    const std::vector<double> b = jsonNumbers(r["box"], 4, "[xmin, ymin, xmax, ymax]");
    if (b[0] > b[2] || b[1] > b[3]) {
      r["box"].fail(fmt::format("expected xmin <= xmax and ymin <= ymax, got [{}, {}, {}, {}]",
                                b[0], b[1], b[2], b[3]));
    }
    room.box = Eigen::AlignedBox2d(Eigen::Vector2d(b[0], b[1]), Eigen::Vector2d(b[2], b[3]));
    if (!room_ids.insert(room.id).second) r["id"].fail("duplicate room id " + room.id);
    out.rooms.push_back(std::move(room));
  }

  const JsonCursor objects = top["objects"];
  objects.expectArray();
  std::unordered_set<int> object_ids;
  for (std::size_t i = 0; i < objects.arraySize(); ++i) {
    const JsonCursor o = objects[i];
    expectFields(o, {"id", "label", "colour", "room", "center", "size", "yaw"});
    SceneObjectInfo obj;
    obj.id = jsonIntIn(o["id"], 0, std::numeric_limits<int>::max());
    obj.label = jsonNonEmpty(o["label"]);
    obj.colour = o["colour"].asString();
    obj.room = o["room"].asString();
    if (!obj.room.empty() && !room_ids.count(obj.room)) {
      o["room"].fail("unknown room " + obj.room + " (not in rooms)");
    }
    const std::vector<double> c = jsonNumbers(o["center"], 3, "[x, y, z]");
    const std::vector<double> s = jsonNumbers(o["size"], 3, "[sx, sy, sz]");
    if (s[0] < 0.0 || s[1] < 0.0 || s[2] < 0.0) {
      o["size"].fail(fmt::format("expected sizes >= 0, got [{}, {}, {}]", s[0], s[1], s[2]));
    }
    obj.center = Eigen::Vector3d(c[0], c[1], c[2]);
    obj.size = Eigen::Vector3d(s[0], s[1], s[2]);
    obj.yaw = o["yaw"].asDouble();
    if (!object_ids.insert(obj.id).second) {
      o["id"].fail(fmt::format("duplicate object id {}", obj.id));
    }
    out.objects.push_back(std::move(obj));
  }
  return out;
}

std::string worldYamlText(const WorldSpec& spec, const std::string& source) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << spec.name;
  e << YAML::Key << "units" << YAML::Value << "metres";
  e << YAML::Key << "up_axis" << YAML::Value << sim::upAxisName(spec.up_axis);
  e << YAML::Key << "scale" << YAML::Value << formatScale(spec.scale);
  e << YAML::Key << "mesh" << YAML::Value << spec.mesh;
  e << YAML::Key << "connectivity" << YAML::Value << spec.connectivity;
  if (!spec.objects.empty()) e << YAML::Key << "objects" << YAML::Value << spec.objects;
  if (!spec.episodes.empty()) {
    e << YAML::Key << "episodes" << YAML::Value << YAML::BeginMap;
    for (const auto& [k, v] : spec.episodes) e << YAML::Key << k << YAML::Value << v;
    e << YAML::EndMap;
  }
  if (!spec.provenance.empty()) {
    e << YAML::Key << "provenance" << YAML::Value << YAML::BeginMap;
    for (const auto& [k, v] : spec.provenance) {
      e << YAML::Key << k << YAML::Value << YAML::DoubleQuoted << v;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  if (!e.good()) throw InputError(source, "", "cannot write world.yaml: " + e.GetLastError());
  std::string text = "# navbridge world (docs/worlds.md)\n";
  text += e.c_str();
  text += "\n";
  // What we write must load back, and to the same spec.
  const WorldSpec back = parseWorldYaml(text, source);
  if (back.name != spec.name || back.scale != spec.scale || back.mesh != spec.mesh ||
      back.connectivity != spec.connectivity || back.objects != spec.objects ||
      back.episodes != spec.episodes || back.provenance != spec.provenance) {
    throw InputError(source, "", "world spec does not survive writing (unusual characters?)");
  }
  return text;
}

void writeWorldYaml(const WorldSpec& spec, const std::string& path) {
  writeText(worldYamlText(spec, path), path);
}

std::string objectsJsonText(const std::vector<RoomInfo>& rooms,
                            const std::vector<SceneObjectInfo>& objects,
                            const std::string& source) {
  using OJson = nlohmann::ordered_json;
  std::string text = "{\n  \"rooms\": [";
  for (std::size_t i = 0; i < rooms.size(); ++i) {
    const RoomInfo& r = rooms[i];
    OJson j;
    j["id"] = r.id;
    j["type"] = r.type;
    j["floor"] = r.floor;
    j["floor_z"] = r.floor_z;
    j["box"] = {r.box.min().x(), r.box.min().y(), r.box.max().x(), r.box.max().y()};
    text += (i == 0 ? "\n    " : ",\n    ") + j.dump();
  }
  text += rooms.empty() ? "],\n" : "\n  ],\n";
  text += "  \"objects\": [";
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const SceneObjectInfo& o = objects[i];
    OJson j;
    j["id"] = o.id;
    j["label"] = o.label;
    j["colour"] = o.colour;
    j["room"] = o.room;
    j["center"] = {o.center.x(), o.center.y(), o.center.z()};
    j["size"] = {o.size.x(), o.size.y(), o.size.z()};
    j["yaw"] = o.yaw;
    text += (i == 0 ? "\n    " : ",\n    ") + j.dump();
  }
  text += objects.empty() ? "]\n}\n" : "\n  ]\n}\n";
  parseObjectsJson(text, source);  // what we write must load back
  return text;
}

void writeObjectsJson(const std::vector<RoomInfo>& rooms,
                      const std::vector<SceneObjectInfo>& objects, const std::string& path) {
  writeText(objectsJsonText(rooms, objects, path), path);
}

World loadWorld(const std::string& dir, const WorldLoadOptions& options) {
  WorldFiles files = readWorldSpec(dir);
  World w;
  w.dir = dir;
  w.spec = std::move(files.spec);
  w.graph = std::shared_ptr<const NavGraph>(loadGraph(dir, w.spec));
  if (!w.spec.objects.empty()) {
    const std::string path = w.objectsPath();
    WorldObjects objs = parseObjectsJson(readFileText(path), path);
    w.rooms = std::move(objs.rooms);
    w.objects = std::move(objs.objects);
  }
  if (options.load_mesh) {
    sim::SceneLoadOptions scene_options;
    scene_options.up_axis = w.spec.up_axis;
    scene_options.scale = w.spec.scale;
    w.scene = sim::loadScene(w.meshPath(), scene_options);
    if (!w.spec.objects.empty()) {
      std::unordered_set<int> listed;
      for (const SceneObjectInfo& o : w.objects) listed.insert(o.id);
      std::set<int> missing;
      for (int id : w.scene->triangle_object) {
        if (id >= 0 && !listed.count(id)) missing.insert(id);
      }
      if (!missing.empty()) {
        throw InputError(w.meshPath(), fmt::format("object:{}", *missing.begin()),
                         fmt::format("object id not listed in {} ({} such ids)", w.objectsPath(),
                                     missing.size()));
      }
    }
  }
  return w;
}

void addWorldGraph(NavGraphSet& set, const World& world) {
  if (set.find(world.name()) != nullptr) {
    throw InputError(joinPath(world.dir, "world.yaml"), "name",
                     "a graph named " + world.name() + " is already loaded");
  }
  const NavGraph& g = *world.graph;
  set.add(std::make_unique<NavGraph>(g.scanId(), g.records(), g.source()));
}

std::vector<std::string> episodeSetFiles(const std::vector<std::string>& dirs,
                                         const std::vector<std::string>& sets,
                                         const std::string& option) {
  std::vector<std::string> out;
  if (sets.empty()) return out;
  if (dirs.empty()) throw InputError(option, "", "needs --world");
  WorldLoadOptions wo;
  wo.load_mesh = false;
  std::vector<World> worlds;
  for (const auto& dir : dirs) worlds.push_back(loadWorld(dir, wo));
  for (const auto& set : sets) {
    bool found = false;
    for (const World& w : worlds) {
      if (!w.spec.episodes.count(set)) continue;
      found = true;
      out.push_back(w.episodesPath(set));
    }
    if (!found) throw InputError(option, "", "no world given has a set named " + set);
  }
  return out;
}

NavGraphSet loadWorldGraphs(const std::vector<std::string>& dirs) {
  NavGraphSet set;
  for (const std::string& dir : dirs) {
    WorldFiles files = readWorldSpec(dir);
    if (set.find(files.spec.name) != nullptr) {
      throw InputError(files.yaml_path, "name",
                       "a graph named " + files.spec.name + " is already loaded");
    }
    set.add(loadGraph(dir, files.spec));
  }
  return set;
}

}  // namespace navbridge::bridge
