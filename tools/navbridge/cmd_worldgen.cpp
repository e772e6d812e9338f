// navbridge worldgen: write a procedural house as a world folder.

#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <string>

#include "bridge/authoring/worldgen/scene_world.h"
#include "bridge/authoring/worldgen/worldgen.h"
#include "sim/core/error.h"
#include "sim/core/progress.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {
namespace {

// "MIN-MAX" or "N" (MIN = MAX = N).
void parseRooms(const std::string& text, bridge::worldgen::WorldgenOptions& o) {
  const auto dash = text.find('-');
  try {
    std::size_t used = 0;
    if (dash == std::string::npos) {
      o.min_rooms = o.max_rooms = std::stoi(text, &used);
      if (used != text.size()) throw std::invalid_argument(text);
    } else {
      const std::string lo = text.substr(0, dash);
      const std::string hi = text.substr(dash + 1);
      o.min_rooms = std::stoi(lo, &used);
      if (used != lo.size()) throw std::invalid_argument(text);
      o.max_rooms = std::stoi(hi, &used);
      if (used != hi.size()) throw std::invalid_argument(text);
    }
  } catch (const std::logic_error&) {
    throw InputError("--rooms", "", "expected MIN-MAX (for example 6-9) or N, got '" + text + "'");
  }
}

}  // namespace

Command addWorldgen(CLI::App& app) {
  struct Options {
    bridge::worldgen::WorldgenOptions gen;
    std::string out;
    std::string rooms = "5-14";
    std::string split = "seen";
    bool quiet = false;
    std::string from_scene;  // a real scene with a built graph instead of a generated house
    std::string up = "z";
    std::string graph;
  };
  auto opt = std::make_shared<Options>();
  CLI::Option* seed =
      app.add_option("--seed", opt->gen.seed, "Seed of every random draw (0..9999999999)");
  app.add_option("--out", opt->out,
                 "New folder to write the world into (created; an existing non-empty folder is "
                 "refused)")
      ->required();
  app.add_option("--floors", opt->gen.floors, "Storeys: 1, or 2 joined by a straight staircase")
      ->check(CLI::IsMember({1, 2}))
      ->default_val(1);
  app.add_option("--rooms", opt->rooms, "Rooms over all storeys, MIN-MAX within 5-14")
      ->default_val("5-14");
  app.add_option("--name", opt->gen.name,
                 "World (scan) name: letters, digits and '-' (no '_': agents split "
                 "<scan>_<viewpoint> feature keys); default house<seed> with the seed padded to 4 "
                 "digits, or with --from-scene the mesh file's stem with other characters as '-'");
  app.add_option("--r2r", opt->gen.r2r_paths, "R2R-style paths (3 instructions each)")
      ->default_val(60);
  app.add_option("--rxr", opt->gen.rxr_paths, "RxR-style paths (1 instruction each)")
      ->default_val(30);
  app.add_option("--split", opt->split,
                 "seen: episodes split into train (4 in 5) and val_seen; unseen: all val_unseen")
      ->check(CLI::IsMember({"seen", "unseen"}))
      ->default_val("seen");
  app.add_flag("--quiet", opt->quiet, "No progress bar");
  app.add_option(
         "--from-scene", opt->from_scene,
         "Wrap a real scene mesh and its --graph (navbridge build-graph) as a world instead")
      ->needs(app.add_option("--graph", opt->graph, "Connectivity JSON of --from-scene"));
  app.add_option("--up", opt->up, "--from-scene: the mesh file's up axis, z or y")
      ->default_val("z");
  app.footer(
      "With --from-scene FILE --graph JSON: copies the mesh (and its textures), the graph, and\n"
      "samples --r2r/--rxr val_unseen episodes with generic instructions (the scene has no\n"
      "objects to name); see docs/build-graph.md. Otherwise --seed is required and it\n"
      "writes world.yaml, house.glb (z-up metres; meshes object:<id> and structure:<kind>),\n"
      "connectivity.json (Matterport3D format, nodes 1.5 m above the floor), objects.json and\n"
      "episodes/<split>_r2r.json, <split>_rxr.json. The same options give the same bytes.\n"
      "R2R-style paths are shortest paths of 4-7 edges and 5-20 m; RxR-style paths visit 3\n"
      "random nodes in the shortest order (at most 40 m and 16 steps), as MARVAL samples Gibson.\n"
      "See docs/worldgen.md.");
  return [opt, seed] {
    bridge::worldgen::requireNewWorldFolder(opt->out);
    if (!opt->from_scene.empty()) {
      bridge::worldgen::SceneWorldOptions so;
      so.scene = opt->from_scene;
      so.up_axis = sim::parseUpAxis(opt->up, "--up", "");
      so.graph = opt->graph;
      so.name = opt->gen.name;
      so.seed = opt->gen.seed;
      so.r2r_paths = opt->gen.r2r_paths;
      so.rxr_paths = opt->gen.rxr_paths;
      const auto s = bridge::worldgen::writeSceneWorld(so, opt->out);
      std::printf(
          "wrote %s to %s: %d nodes, %d edges, %d files beside the mesh, %d R2R paths, %d RxR "
          "paths "
          "(generic instructions: the scene has no objects)\n",
          s.name.c_str(), opt->out.c_str(), s.nodes, s.edges, s.textures, s.r2r, s.rxr);
      return 0;
    }
    if (seed->count() == 0) throw InputError("--seed", "", "required (unless --from-scene)");
    if (opt->graph.size() || opt->up != "z") {
      throw InputError("--graph", "", "--graph and --up go with --from-scene");
    }
    parseRooms(opt->rooms, opt->gen);
    opt->gen.unseen = opt->split == "unseen";
    // Two steps: generating (house, mesh, graph, episodes) and writing the files.
    ProgressBar progress(2, "steps", opt->quiet);
    const bridge::worldgen::GeneratedWorld w = bridge::worldgen::generateWorld(opt->gen);
    progress.update(1);
    bridge::worldgen::writeWorld(w, opt->out);
    progress.finish();
    std::printf("%s\n",
                fmt::format("wrote {} to {}: {} rooms on {} storey(s), {} objects, {} nodes, {} "
                            "edges (mean {:.2f} m, mean degree {:.2f}), {} R2R paths, {} RxR paths",
                            w.options.name, opt->out, w.house.rooms.size(), w.house.levels.size(),
                            w.house.objects.size(), w.graph.nodes.size(), w.graph.edges.size(),
                            w.graph.mean_edge_m, w.graph.mean_degree, w.r2r.size(), w.rxr.size())
                    .c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
