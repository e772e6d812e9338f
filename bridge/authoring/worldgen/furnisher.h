#pragma once

// Furnishing procedural houses: labelled, coloured objects for every room, by room type.
//
// Each room type has a recipe (a bedroom gets a bed against a wall, nightstands beside it, a
// wardrobe, maybe a lamp and a plant in the corners; a dining room a table in the middle with
// chairs around it; ...). Objects stand on the floor (a tv stands on its stand), inside the room's
// inner wall faces, apart from each other, and outside the house's keep-out areas (the space in
// front of every doorway and around the staircase), so that the rooms stay walkable.

#include "bridge/authoring/worldgen/house.h"
#include "sim/core/rng.h"

namespace navbridge::bridge::worldgen {

/// Replaces house.objects with a new furnishing. Object ids are 0, 1, ... in room order;
/// centres and sizes are whole millimetres.
void furnishHouse(House& house, Rng& rng);

/// Whether every room has at least one object.
bool everyRoomFurnished(const House& house);

}  // namespace navbridge::bridge::worldgen
