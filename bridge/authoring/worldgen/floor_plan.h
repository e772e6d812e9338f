#pragma once

// Floor plans of procedural houses: storeys, rooms, doorways, walls, slabs and the staircase.
//
// The footprint (a rectangle) is cut recursively into rooms (a guillotine subdivision, room
// sides 2.7-6.0 m between wall centre lines, so 2.5-5.9 m between the inner faces). Doorways
// (0.8-1.1 m) join rooms that share at least 1.8 m of wall: first a random spanning tree, then
// extra doorways that close loops (every house has at least one). A two-storey house repeats the
// cuts that isolate one 5.7-6.0 m long ground-floor hallway on the upper storey, so that the
// hallway has the same footprint on both, and puts a straight staircase (rise <= 0.18 m, run
// >= 0.27 m, width >= 0.95 m) against one of its long walls, under an opening in the upper slab
// guarded by railings.

#include <optional>

#include "bridge/authoring/worldgen/house.h"
#include "sim/core/rng.h"

namespace navbridge::bridge::worldgen {

struct HouseOptions {
  int floors = 1;      ///< storeys, 1 or 2.
  int min_rooms = 5;   ///< rooms over all storeys (staircase hallways included), 5..14.
  int max_rooms = 14;  ///< >= min_rooms, <= 14.
};

/// One attempt at a floor plan (no objects yet). Returns nullopt when this attempt's draws give
/// no valid plan (a room too long, no loop possible, no room for the staircase); the caller
/// simply tries again with the same generator, which has moved on.
std::optional<House> generateFloorPlan(const HouseOptions& options, Rng& rng);

}  // namespace navbridge::bridge::worldgen
