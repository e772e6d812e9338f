#include "bridge/authoring/worldgen/scene_world.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "bridge/authoring/worldgen/worldgen.h"
#include "bridge/world/world.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge::worldgen {
namespace {

namespace fs = std::filesystem;

constexpr const char* kSceneWorldVersion = "navbridge worldgen --from-scene 0.1.0";
constexpr std::int64_t kRxrIdOffset = 50000;

std::string readFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the " + what);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, "", "cannot open the file for writing");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw InputError(path, "", "cannot write the file");
}

// Signed turn from heading a to heading b in (-pi, pi]; positive is clockwise (to the right).
double turnBetween(double a, double b) { return wrapPi(b - a); }

struct Leg {
  double turn_rad = 0.0;  // before the leg
  double length_m = 0.0;
  double climb_m = 0.0;
};

std::string turnPhrase(double turn_rad, int wording) {
  const double deg = radToDeg(std::abs(turn_rad));
  const bool right = turn_rad > 0.0;
  if (deg < 30.0) return "";
  if (deg >= 135.0) return wording == 1 ? "turn back" : "turn around";
  if (deg < 60.0)
    return std::string(wording == 2 ? "bear " : "turn slightly ") + (right ? "right" : "left");
  return std::string(wording == 1 ? "go " : "turn ") + (right ? "right" : "left");
}

std::string distancePhrase(double m) {
  const long n = std::max(1L, std::lround(m));
  return n == 1 ? "about 1 metre" : fmt::format("about {} metres", n);
}

// Files a mesh names beside itself, relative to its folder: an OBJ's `mtllib` files, a .gltf's
// buffer and image URIs (not data: URIs). Only paths inside the mesh's folder that exist.
std::vector<std::string> companionFiles(const std::string& mesh) {
  std::vector<std::string> names;
  std::string ext = fs::path(mesh).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".obj") {
    std::istringstream in(readFile(mesh, "mesh"));
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("mtllib", 0) != 0) continue;
      std::istringstream words(line.substr(6));
      std::string name;
      while (words >> name) names.push_back(name);
    }
  } else if (ext == ".gltf") {
    const Json doc = parseJson(readFile(mesh, "mesh"), mesh);
    for (const char* key : {"buffers", "images"}) {
      if (!doc.contains(key) || !doc[key].is_array()) continue;
      for (const Json& item : doc[key]) {
        if (item.contains("uri") && item["uri"].is_string()) {
          names.push_back(item["uri"].get<std::string>());
        }
      }
    }
  }
  std::vector<std::string> out;
  const fs::path dir = fs::path(mesh).parent_path();
  for (const std::string& name : names) {
    if (name.rfind("data:", 0) == 0) continue;
    const fs::path rel = fs::path(name).lexically_normal();
    if (rel.empty() || rel.is_absolute() || *rel.begin() == "..") continue;
    if (fs::is_regular_file(dir / rel)) out.push_back(rel.generic_string());
  }
  return out;
}

}  // namespace

std::vector<Instruction> genericInstructions(const NavGraph& graph, const std::vector<int>& path,
                                             double heading_rad, int count, std::uint64_t seed) {
  std::vector<Leg> legs;
  double heading = heading_rad;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const int a = path[k];
    const int b = path[k + 1];
    const double h = graph.headingBetween(a, b);
    const double turn = turnBetween(heading, h);
    const Eigen::Vector3d d = graph.position(b) - graph.position(a);
    if (legs.empty() || std::abs(turn) >= degToRad(30.0)) legs.push_back({turn, 0.0, 0.0});
    legs.back().length_m += d.norm();
    legs.back().climb_m += d.z();
    heading = h;
  }
  std::vector<Instruction> out;
  for (int c = 0; c < count; ++c) {
    const int wording = static_cast<int>((seed + static_cast<std::uint64_t>(c)) % 3);
    std::vector<std::string> clauses;
    for (std::size_t k = 0; k < legs.size(); ++k) {
      const Leg& leg = legs[k];
      const std::string turn = turnPhrase(leg.turn_rad, wording);
      std::string walk;
      if (leg.climb_m > 1.0) {
        walk = "go up the stairs";
      } else if (leg.climb_m < -1.0) {
        walk = "go down the stairs";
      } else {
        const char* verb = wording == 0 ? "walk" : wording == 1 ? "go forward" : "continue";
        walk = fmt::format("{} {}", k == 0 && wording == 2 ? "walk" : verb,
                           distancePhrase(leg.length_m));
      }
      clauses.push_back(turn.empty() ? walk : turn + " and " + walk);
    }
    std::string text;
    for (std::size_t k = 0; k < clauses.size(); ++k) {
      if (k > 0) text += k + 1 == clauses.size() ? ", then " : ", ";
      text += clauses[k];
    }
    text += wording == 1 ? " and wait there." : wording == 2 ? " and stop." : ". Stop there.";
    if (!text.empty())
      text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
    out.push_back({text, {}});
  }
  return out;
}

SceneWorldSummary writeSceneWorld(const SceneWorldOptions& o, const std::string& dir) {
  if (!fs::is_regular_file(o.scene)) throw InputError(o.scene, "", "no such mesh file");
  if (!fs::is_regular_file(o.graph)) throw InputError(o.graph, "", "no such connectivity file");
  SceneWorldSummary summary;
  if (!o.name.empty()) checkWorldName(o.name, "--name");
  summary.name = o.name.empty() ? worldNameFromStem(fs::path(o.scene).stem().string()) : o.name;
  sim::SceneLoadOptions load;
  load.up_axis = o.up_axis;
  const sim::Scene scene = sim::loadScene(o.scene, load);  // checks that the mesh loads
  std::vector<ViewpointRecord> records = parseConnectivity(readFile(o.graph, "graph"), o.graph);
  const NavGraph nav(summary.name, records, o.graph);
  summary.nodes = nav.includedCount();
  summary.edges = nav.edgeCount();

  std::error_code ec;
  fs::create_directories(fs::path(dir) / "episodes", ec);
  if (ec) throw InputError(dir, "", "cannot create the folder: " + ec.message());
  // The mesh and the textures it names inside its folder.
  const fs::path mesh_dir = fs::absolute(o.scene).parent_path().lexically_normal();
  const std::string mesh_name = fs::path(o.scene).filename().string();
  writeFile((fs::path(dir) / mesh_name).string(), readFile(o.scene, "mesh"));
  std::vector<std::string> textures = companionFiles(o.scene);
  for (const sim::Material& m : scene.materials) {
    if (m.base_color_texture.empty()) continue;
    const fs::path rel = fs::path(m.base_color_texture).lexically_relative(mesh_dir);
    if (rel.empty() || *rel.begin() == ".." || !fs::is_regular_file(m.base_color_texture)) continue;
    textures.push_back(rel.generic_string());
  }
  std::sort(textures.begin(), textures.end());
  textures.erase(std::unique(textures.begin(), textures.end()), textures.end());
  for (const std::string& rel : textures) {
    const fs::path to = fs::path(dir) / rel;
    fs::create_directories(to.parent_path(), ec);
    if (ec) throw InputError(to.parent_path().string(), "", "cannot create the folder");
    writeFile(to.string(), readFile((mesh_dir / rel).string(), "texture"));
  }
  summary.textures = static_cast<int>(textures.size());
  writeFile((fs::path(dir) / "connectivity.json").string(), writeConnectivity(records));

  // Episodes, with generic instructions (no objects to name).
  WorldSpec spec;
  spec.name = summary.name;
  spec.up_axis = o.up_axis;
  spec.mesh = mesh_name;
  spec.connectivity = "connectivity.json";
  for (const bool rxr : {false, true}) {
    SamplerConfig config;
    config.style = rxr ? EpisodeStyle::kRxr : EpisodeStyle::kR2r;
    config.count = rxr ? o.rxr_paths : o.r2r_paths;
    config.first_path_id = rxr ? kRxrIdOffset : 0;
    if (config.count <= 0) continue;
    const Rng root(o.seed);
    std::vector<SampledEpisode> eps =
        sampleEpisodes(nav, {}, {}, config, root.fork(rxr ? 2 : 1).next());
    for (SampledEpisode& e : eps) {
      e.split = "val_unseen";
      e.instructions = genericInstructions(nav, e.nodes, e.heading_rad, rxr ? 1 : 3,
                                           static_cast<std::uint64_t>(e.path_id));
    }
    (rxr ? summary.rxr : summary.r2r) = static_cast<int>(eps.size());
    if (eps.empty()) continue;
    const std::string set = rxr ? "val_unseen_rxr" : "val_unseen_r2r";
    const std::string file = "episodes/" + set + ".json";
    spec.episodes[set] = file;
    writeFile((fs::path(dir) / file).string(), rxr ? rxrJsonText(eps, nav) : r2rJsonText(eps, nav));
  }
  spec.provenance = {{"generator", kSceneWorldVersion},
                     {"scene", o.scene},
                     {"graph", o.graph},
                     {"seed", std::to_string(o.seed)},
                     {"r2r_paths", std::to_string(o.r2r_paths)},
                     {"rxr_paths", std::to_string(o.rxr_paths)},
                     {"instructions", "generic (no objects)"}};
  writeWorldYaml(spec, (fs::path(dir) / "world.yaml").string());
  return summary;
}

}  // namespace navbridge::bridge::worldgen
