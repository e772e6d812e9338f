#include "bridge/authoring/worldgen/worldgen.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "bridge/authoring/worldgen/floor_plan.h"
#include "bridge/authoring/worldgen/furnisher.h"
#include "bridge/authoring/worldgen/mesher.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "sim/mesh_export.h"

namespace navbridge::bridge::worldgen {
namespace {

constexpr int kMaxPlanAttempts = 20000;
constexpr int kFurnishingsPerPlan = 3;
constexpr int kMaxShortOfPaths = 200;  // houses with too few paths before giving up
constexpr int kMaxPaths = 50000;
constexpr std::int64_t kIdsPerWorld = 100000;

// Stream tags of the seed's generators.
enum Stream : std::uint64_t { kPlan = 1, kFurnish = 2, kGraph = 3, kR2r = 4, kRxr = 5 };

std::vector<RoomInfo> roomInfos(const House& house) {
  std::vector<RoomInfo> out;
  for (const PlanRoom& r : house.rooms) {
    RoomInfo info;
    info.id = r.id;
    info.type = roomTypeName(r.type);
    info.floor = r.floor;
    info.floor_z = house.levels[static_cast<std::size_t>(r.floor)].floor_z;
    info.box = r.box;
    out.push_back(info);
  }
  return out;
}

std::vector<SceneObjectInfo> objectInfos(const House& house) {
  std::vector<SceneObjectInfo> out;
  for (const HouseObject& o : house.objects) out.push_back(o.info);
  return out;
}

void setSplits(std::vector<SampledEpisode>& episodes, bool unseen) {
  for (std::size_t k = 0; k < episodes.size(); ++k) {
    episodes[k].split = unseen ? "val_unseen" : (k % 5 == 4 ? "val_seen" : "train");
  }
}

// The episodes of one split, in order.
std::vector<SampledEpisode> ofSplit(const std::vector<SampledEpisode>& all,
                                    const std::string& split) {
  std::vector<SampledEpisode> out;
  for (const SampledEpisode& e : all) {
    if (e.split == split) out.push_back(e);
  }
  return out;
}

}  // namespace

std::string defaultWorldName(std::uint64_t seed) { return fmt::format("house{:04d}", seed); }

namespace {
bool worldNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-';
}
}  // namespace

void checkWorldName(const std::string& name, const std::string& option) {
  if (name.empty()) throw InputError(option, "", "expected a world name, got an empty one");
  if (name.find('_') != std::string::npos) {
    throw InputError(option, "",
                     "'" + name +
                         "' contains '_': agents key features by <scan>_<viewpoint> and split "
                         "at the first '_'; use letters, digits and '-' (e.g. '" +
                         worldNameFromStem(name) + "')");
  }
  for (char c : name) {
    if (!worldNameChar(c)) {
      throw InputError(option, "", "expected letters, digits and '-' only, got '" + name + "'");
    }
  }
}

std::string worldNameFromStem(const std::string& stem) {
  std::string name;
  for (char c : stem) name += worldNameChar(c) ? c : '-';
  return name.empty() ? "world" : name;
}

void validateOptions(const WorldgenOptions& o) {
  if (o.seed > kMaxSeed) {
    throw InputError("--seed", "", fmt::format("expected 0..{}, got {}", kMaxSeed, o.seed));
  }
  if (o.floors != 1 && o.floors != 2) {
    throw InputError("--floors", "", fmt::format("expected 1 or 2, got {}", o.floors));
  }
  if (o.min_rooms < 5 || o.max_rooms > 14 || o.min_rooms > o.max_rooms) {
    throw InputError("--rooms", "",
                     fmt::format("expected MIN-MAX with 5 <= MIN <= MAX <= 14, got {}-{}",
                                 o.min_rooms, o.max_rooms));
  }
  if (o.r2r_paths < 0 || o.r2r_paths > kMaxPaths) {
    throw InputError("--r2r", "", fmt::format("expected 0..{}, got {}", kMaxPaths, o.r2r_paths));
  }
  if (o.rxr_paths < 0 || o.rxr_paths > kMaxPaths) {
    throw InputError("--rxr", "", fmt::format("expected 0..{}, got {}", kMaxPaths, o.rxr_paths));
  }
  if (!o.name.empty()) checkWorldName(o.name, "--name");
}

GeneratedWorld generateWorld(const WorldgenOptions& options) {
  validateOptions(options);
  GeneratedWorld w;
  w.options = options;
  if (w.options.name.empty()) w.options.name = defaultWorldName(options.seed);

  const Rng root(options.seed);
  Rng plan_rng = root.fork(kPlan);
  Rng furnish_rng = root.fork(kFurnish);
  Rng graph_rng = root.fork(kGraph);
  HouseOptions house_options;
  house_options.floors = options.floors;
  house_options.min_rooms = options.min_rooms;
  house_options.max_rooms = options.max_rooms;
  const std::int64_t base = static_cast<std::int64_t>(options.seed) * kIdsPerWorld;
  SamplerConfig r2r;
  r2r.style = EpisodeStyle::kR2r;
  r2r.count = options.r2r_paths;
  r2r.first_path_id = base;
  SamplerConfig rxr;
  rxr.style = EpisodeStyle::kRxr;
  rxr.count = options.rxr_paths;
  rxr.first_path_id = base + kIdsPerWorld / 2;

  // Draw houses until one has a valid graph and enough distinct paths for the episodes asked
  // for (a small house may have too few R2R-style paths).
  bool found = false;
  int short_of_paths = 0;
  for (int attempt = 1; attempt <= kMaxPlanAttempts && !found && short_of_paths < kMaxShortOfPaths;
       ++attempt) {
    std::optional<House> plan = generateFloorPlan(house_options, plan_rng);
    if (!plan) continue;
    for (int k = 0; k < kFurnishingsPerPlan && !found; ++k) {
      furnishHouse(*plan, furnish_rng);
      if (!everyRoomFurnished(*plan)) continue;
      std::optional<HouseGraph> g = buildHouseGraph(*plan, graph_rng);
      if (!g) continue;
      auto nav = std::make_unique<NavGraph>(w.options.name, g->records,
                                            w.options.name + "/connectivity.json");
      const std::vector<RoomInfo> rooms = roomInfos(*plan);
      const std::vector<SceneObjectInfo> objects = objectInfos(*plan);
      std::vector<SampledEpisode> r2r_eps =
          sampleEpisodes(*nav, rooms, objects, r2r, root.fork(kR2r).next());
      std::vector<SampledEpisode> rxr_eps =
          sampleEpisodes(*nav, rooms, objects, rxr, root.fork(kRxr).next());
      if (static_cast<int>(r2r_eps.size()) < options.r2r_paths ||
          static_cast<int>(rxr_eps.size()) < options.rxr_paths) {
        ++short_of_paths;
        break;  // this plan's graph is too small: draw another plan
      }
      w.house = std::move(*plan);
      w.graph = std::move(*g);
      w.nav = std::move(nav);
      w.r2r = std::move(r2r_eps);
      w.rxr = std::move(rxr_eps);
      w.plan_attempts = attempt;
      found = true;
    }
  }
  if (!found) {
    throw std::runtime_error(fmt::format(
        "worldgen: no valid house found ({} houses had too few distinct paths for {} R2R-style "
        "and {} RxR-style episodes; seed {}, floors {}, rooms {}-{})",
        short_of_paths, options.r2r_paths, options.rxr_paths, options.seed, options.floors,
        options.min_rooms, options.max_rooms));
  }
  setSplits(w.r2r, options.unseen);
  setSplits(w.rxr, options.unseen);
  return w;
}

std::vector<std::pair<std::string, std::string>> worldFiles(const GeneratedWorld& w) {
  const WorldgenOptions& o = w.options;
  std::vector<std::pair<std::string, std::string>> episode_files;
  WorldSpec spec;
  spec.name = o.name;
  spec.up_axis = sim::UpAxis::kZ;
  spec.scale = 1.0;
  spec.mesh = "house.glb";
  spec.connectivity = "connectivity.json";
  spec.objects = "objects.json";
  const std::vector<std::string> splits = o.unseen ? std::vector<std::string>{"val_unseen"}
                                                   : std::vector<std::string>{"train", "val_seen"};
  for (const std::string& split : splits) {
    const std::vector<SampledEpisode> r2r = ofSplit(w.r2r, split);
    if (!r2r.empty()) {
      const std::string file = "episodes/" + split + "_r2r.json";
      spec.episodes[split + "_r2r"] = file;
      episode_files.emplace_back(file, r2rJsonText(r2r, *w.nav));
    }
    const std::vector<SampledEpisode> rxr = ofSplit(w.rxr, split);
    if (!rxr.empty()) {
      const std::string file = "episodes/" + split + "_rxr.json";
      spec.episodes[split + "_rxr"] = file;
      episode_files.emplace_back(file, rxrJsonText(rxr, *w.nav));
    }
  }
  spec.provenance = {{"generator", kWorldgenVersion},
                     {"seed", std::to_string(o.seed)},
                     {"floors", std::to_string(o.floors)},
                     {"rooms", fmt::format("{}-{}", o.min_rooms, o.max_rooms)},
                     {"r2r_paths", std::to_string(o.r2r_paths)},
                     {"rxr_paths", std::to_string(o.rxr_paths)},
                     {"split", o.unseen ? "unseen" : "seen"}};

  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("world.yaml", worldYamlText(spec, o.name + "/world.yaml"));
  files.emplace_back("house.glb", sim::encodeGlb(meshHouse(w.house)));
  files.emplace_back("connectivity.json", writeConnectivity(w.graph.records));
  files.emplace_back("objects.json", objectsJsonText(roomInfos(w.house), objectInfos(w.house),
                                                     o.name + "/objects.json"));
  for (auto& f : episode_files) files.push_back(std::move(f));
  return files;
}

void writeWorld(const GeneratedWorld& world, const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "episodes", ec);
  if (ec) throw InputError(dir, "", "cannot create the folder: " + ec.message());
  for (const auto& [name, bytes] : worldFiles(world)) {
    const std::string path = (fs::path(dir) / name).string();
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path, "", "cannot open the file for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw InputError(path, "", "cannot write the file");
  }
}

void requireNewWorldFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(dir, ec))) {
    throw InputError("--out", "", dir + " is a symbolic link: give a new folder for the world");
  }
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec))
    throw InputError("--out", "", dir + " is a file: give a new folder");
  if (!fs::is_empty(dir, ec)) {
    throw InputError("--out", "",
                     dir +
                         " exists and is not empty: give a new folder (or remove this one "
                         "first); an existing world is never replaced");
  }
}

}  // namespace navbridge::bridge::worldgen
