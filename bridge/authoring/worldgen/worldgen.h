#pragma once

// Procedural worlds: `navbridge worldgen` (docs/worldgen.md).
//
// generateWorld draws a house (floor plan, furnishing), builds its navigation graph and samples
// R2R-style and RxR-style episodes, all from one seed; writeWorld writes it as a world folder
// (docs/worlds.md): world.yaml, house.glb, connectivity.json, objects.json and episodes/.
// The same options give the same bytes (for one navbridge and assimp version): every draw comes
// from Rng streams of the seed, and nothing depends on clocks, addresses or hash order.
//
// Episode sets: a "seen" world splits its episodes into train (four in five) and val_seen
// (every fifth); an "unseen" world puts all of them in val_unseen. Path ids are
// seed * 100000 + k for R2R paths and seed * 100000 + 50000 + k for RxR paths, so worlds with
// different seeds never share one. RxR instruction ids equal their path ids.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bridge/authoring/worldgen/episode_sampler.h"
#include "bridge/authoring/worldgen/graph_builder.h"
#include "bridge/authoring/worldgen/house.h"
#include "bridge/graph/nav_graph.h"

namespace navbridge::bridge::worldgen {

/// The generator's version, written to world.yaml's provenance.
constexpr const char* kWorldgenVersion = "navbridge worldgen 0.1.2";
/// Largest seed accepted (path ids stay below 2^53).
constexpr std::uint64_t kMaxSeed = 9999999999ULL;

struct WorldgenOptions {
  std::uint64_t seed = 1;  ///< 0..kMaxSeed.
  int floors = 1;          ///< 1 or 2.
  int min_rooms = 5;       ///< rooms over all storeys, 5..14.
  int max_rooms = 14;
  std::string name;     ///< world (scan) name; empty: defaultWorldName(seed).
  int r2r_paths = 60;   ///< R2R-style paths (3 instructions each), 0..50000.
  int rxr_paths = 30;   ///< RxR-style paths (1 instruction each), 0..50000.
  bool unseen = false;  ///< all episodes val_unseen (else train + val_seen).
};

/// "house" and the seed, zero-padded to 4 digits ("house0007").
std::string defaultWorldName(std::uint64_t seed);

/// Throws InputError naming `option` unless `name` is a usable world (scan) name: letters,
/// digits and '-' only. No '_': agent codebases key features by "<scan>_<viewpoint>" and split
/// the key at its first '_' (EnvDrop, Recurrent-VLN-BERT), as Matterport3D scan ids allow.
void checkWorldName(const std::string& name, const std::string& option);

/// A world name made from a file stem: every character checkWorldName refuses becomes '-'
/// ("aws_small_house" -> "aws-small-house"); "world" when nothing is left.
std::string worldNameFromStem(const std::string& stem);

/// Throws InputError naming the option for values outside the documented ranges.
void validateOptions(const WorldgenOptions& options);

struct GeneratedWorld {
  WorldgenOptions options;  ///< with the name filled in.
  House house;
  HouseGraph graph;
  std::unique_ptr<NavGraph> nav;    ///< the graph, scan id = options.name.
  std::vector<SampledEpisode> r2r;  ///< with splits set.
  std::vector<SampledEpisode> rxr;
  int plan_attempts = 0;  ///< floor plans drawn until one was accepted.
};

/// Generates a world. Throws InputError for invalid options, std::runtime_error (with the seed
/// and options) if no valid house is found within the attempt budget.
GeneratedWorld generateWorld(const WorldgenOptions& options);

/// The world's files as (relative path, bytes), in a fixed order: world.yaml, house.glb,
/// connectivity.json, objects.json, then the episode files.
std::vector<std::pair<std::string, std::string>> worldFiles(const GeneratedWorld& world);

/// Writes worldFiles into `dir` (created with episodes/ when missing; other files are left
/// alone). Throws InputError naming a file that cannot be written.
void writeWorld(const GeneratedWorld& world, const std::string& dir);

/// For `navbridge worldgen --out DIR` (generated or --from-scene): throws InputError naming
/// --out and `dir` when `dir` is a symbolic link, a file, or a folder that is not empty, so that
/// an existing world (or anything else) is never replaced. A missing or empty folder is fine.
void requireNewWorldFolder(const std::string& dir);

}  // namespace navbridge::bridge::worldgen
