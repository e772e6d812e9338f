#pragma once

// Sampling episodes (trajectories with templated instructions) on a navigation graph.
//
// R2R style: a start node drawn uniformly, a goal drawn uniformly among the nodes whose shortest
// path from the start has `r2r_min_edges`..`r2r_max_edges` edges and is `r2r_min_m`..`r2r_max_m`
// long; the path is that shortest path; three instructions (InstructionWriter::writeSet).
//
// RxR style, as the MARVAL paper samples Gibson: three distinct nodes drawn uniformly, visited
// in the order of the shortest open tour through them (the best of the three middle nodes, the
// tour's direction drawn at random), joined by shortest paths; tours over `rxr_max_m` metres or
// `rxr_max_steps` edges are discarded; one long instruction (the narrative style).
//
// Both: the start heading is uniform in [0, 2*pi), rounded to 3 decimals; a path (node sequence)
// is never sampled twice; episodes get path ids first_path_id, first_path_id + 1, ... in order.
// Instructions are empty strings when the world has no objects. Every draw comes from `seed`
// (the sampling) and from (seed, path id) (the wording), so equal inputs give equal episodes.
//
// Only included nodes are used. Lengths are sums of the graph's 3-D edge weights, in metres.

#include <cstdint>
#include <string>
#include <vector>

#include "bridge/authoring/worldgen/instruction_writer.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/world/world.h"

namespace navbridge::bridge::worldgen {

enum class EpisodeStyle { kR2r, kRxr };

struct SamplerConfig {
  EpisodeStyle style = EpisodeStyle::kR2r;
  int count = 100;  ///< episodes (paths) wanted.
  std::int64_t first_path_id = 0;
  int r2r_min_edges = 4;
  int r2r_max_edges = 7;
  double r2r_min_m = 5.0;
  double r2r_max_m = 20.0;
  int rxr_waypoints = 3;
  double rxr_max_m = 40.0;
  int rxr_max_steps = 16;
  int attempts_per_episode = 200;  ///< draws allowed per wanted episode before giving up.
};

struct SampledEpisode {
  std::int64_t path_id = 0;
  std::vector<int> nodes;                 ///< node indices, start to goal.
  double heading_rad = 0.0;               ///< rounded to 3 decimals.
  double length_m = 0.0;                  ///< sum of edge weights.
  std::vector<Instruction> instructions;  ///< 3 (R2R) or 1 (RxR).
  std::string split;                      ///< set by the caller ("train", ...), may be empty.
};

/// Samples up to config.count episodes (fewer when the graph has too few distinct paths that
/// satisfy the rules; the caller reports the shortfall).
std::vector<SampledEpisode> sampleEpisodes(const NavGraph& graph,
                                           const std::vector<RoomInfo>& rooms,
                                           const std::vector<SceneObjectInfo>& objects,
                                           const SamplerConfig& config, std::uint64_t seed);

/// R2R JSON (spec/VLN-FORMATS.md §3.1): an array with one record per line, fields distance
/// (round(length, 2)), scan, path_id, path, heading, instructions.
std::string r2rJsonText(const std::vector<SampledEpisode>& episodes, const NavGraph& graph);

/// RxR guide JSON (§6): an array with one record per episode, one a line, fields split,
/// instruction_id (= path_id), language, path_id, scan, path, heading, instruction (the
/// episode's first instruction).
std::string rxrJsonText(const std::vector<SampledEpisode>& episodes, const NavGraph& graph,
                        const std::string& language = "en-US");

}  // namespace navbridge::bridge::worldgen
