#pragma once

// A world folder around a real scene mesh and a built navigation graph
// (`navbridge worldgen --from-scene`, docs/build-graph.md).
//
// The folder gets: the mesh file, copied byte for byte under its own name, with the files it
// needs beside it — the texture files its materials name, an OBJ's mtllib files, a .gltf's
// buffers and images — where they lie inside the mesh's folder (same relative paths);
// connectivity.json (the graph's records, unchanged); world.yaml (the mesh's up axis, no
// objects.json, provenance naming the scene and the graph); and R2R-style and RxR-style
// episodes sampled on the graph (episode_sampler.h, all val_unseen). A scene has no objects or
// rooms, so no landmark can be named: every instruction is a generic one written from the
// path's geometry alone (turns and distances, "Walk forward about 3 metres, turn left, ...,
// then stop."), and world.yaml's provenance says `instructions: generic (no objects)`.
//
// Determinism: the same inputs and seed give the same bytes.

#include <cstdint>
#include <string>
#include <vector>

#include "bridge/authoring/worldgen/episode_sampler.h"
#include "bridge/graph/nav_graph.h"
#include "sim/scene.h"

namespace navbridge::bridge::worldgen {

struct SceneWorldOptions {
  std::string scene;  ///< the mesh file.
  sim::UpAxis up_axis = sim::UpAxis::kZ;
  std::string graph;  ///< a connectivity JSON for the scene (e.g. from build-graph).
  std::string name;   ///< world (scan) name; empty: worldNameFromStem(the mesh file's stem).
  std::uint64_t seed = 1;
  int r2r_paths = 60;
  int rxr_paths = 30;
};

/// What writeSceneWorld wrote.
struct SceneWorldSummary {
  std::string name;
  int nodes = 0;
  int edges = 0;
  int r2r = 0;  ///< R2R-style paths sampled (may be fewer than asked on a small graph).
  int rxr = 0;
  int textures = 0;  ///< files copied beside the mesh (textures, mtllib files, glTF buffers).
};

/// Generic instructions for a path from its geometry (turns relative to the start heading,
/// leg lengths rounded to whole metres), `count` of them in different wordings.
std::vector<Instruction> genericInstructions(const NavGraph& graph, const std::vector<int>& path,
                                             double heading_rad, int count, std::uint64_t seed);

/// Writes the world folder `dir` (created when missing). Throws InputError naming the file or
/// option (a missing mesh or graph, a graph that does not parse, a file that cannot be written).
SceneWorldSummary writeSceneWorld(const SceneWorldOptions& options, const std::string& dir);

}  // namespace navbridge::bridge::worldgen
