#pragma once

// Meshing a procedural house for GLB export (docs/worlds.md mesh conventions).
//
// Every structure kind is one mesh named `structure:<kind>` (floor, ceiling, wall, stairs --
// steps and railings --, door_frame) and every object one mesh named `object:<id>`, built from
// its class's parts (catalogue.h). Materials: one per structure kind, and one per object class
// and colour, named "<label>/<colour>", in order of first use. Boxes have flat normals and
// counter-clockwise outward faces. Coordinates are W, z up, metres (float32, as glTF stores
// them).

#include "bridge/authoring/worldgen/house.h"
#include "sim/mesh_export.h"

namespace navbridge::bridge::worldgen {

sim::MeshModel meshHouse(const House& house);

}  // namespace navbridge::bridge::worldgen
