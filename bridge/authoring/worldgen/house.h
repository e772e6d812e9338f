#pragma once

// The procedural house: the plain data that the floor-plan generator, the furnisher, the mesher
// and the graph builder pass along (docs/worldgen.md).
//
// Frame W: x, y, z in metres, z up; the footprint's lower-left corner is the origin and the
// ground floor's surface is z = 0. All boxes are axis-aligned in W except objects, which are
// oriented boxes (yaw about +z, counter-clockwise, as in objects.json).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "bridge/world/world.h"

namespace navbridge::bridge::worldgen {

enum class RoomType { kBedroom, kBathroom, kKitchen, kLivingRoom, kDiningRoom, kOffice, kHallway };

/// The objects.json name of a room type: "bedroom", "bathroom", "kitchen", "living_room",
/// "dining_room", "office", "hallway".
const char* roomTypeName(RoomType type);

/// One storey.
struct Level {
  double floor_z = 0.0;      ///< height of the floor surface in W, m.
  double wall_height = 2.8;  ///< floor to ceiling, m.
};

struct PlanRoom {
  std::string id;  ///< "r0", "r1", ... unique in the house.
  RoomType type = RoomType::kBedroom;
  int floor = 0;                 ///< storey index.
  Eigen::AlignedBox2d box;       ///< between the wall centre lines, m (rooms tile the footprint).
  Eigen::AlignedBox2d interior;  ///< between the inner wall faces, m.
};

/// A doorway: an opening of `width_m` in the wall between two rooms of one storey.
struct Door {
  int floor = 0;
  int room_a = -1;  ///< indices into House::rooms.
  int room_b = -1;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< on the wall centre line, m.
  int normal_axis = 0;     ///< 0: the wall runs along y (normal +-x); 1: along x.
  double width_m = 0.9;    ///< clear opening width.
  double height_m = 2.05;  ///< clear opening height above the floor.
  double wall_thickness_m = 0.12;
};

enum class StructureKind { kFloor, kCeiling, kWall, kStairs, kDoorFrame, kRailing };

/// The mesh name suffix of a kind (`structure:<kind>`): railings are part of "stairs".
const char* structureKindName(StructureKind kind);

/// A solid, axis-aligned box of the building.
struct StructureBox {
  StructureKind kind = StructureKind::kWall;
  int floor = 0;  ///< the storey it belongs to (steps: the lower storey; railings: the upper).
  Eigen::AlignedBox3d box;
};

/// A straight staircase from storey 0 to storey 1, against one wall of a hallway that has the
/// same footprint on both storeys.
struct Staircase {
  int room_lower = -1;                                   ///< index of the hallway on storey 0.
  int room_upper = -1;                                   ///< index of the hallway on storey 1.
  Eigen::Vector2d axis_start = Eigen::Vector2d::Zero();  ///< first riser, on the centre line.
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  ///< unit, axis-aligned, going up.
  double width_m = 1.0;
  double run_m = 0.27;  ///< tread depth.
  double rise_m = 0.17;
  int risers = 16;                ///< the last riser reaches the upper floor; treads = risers - 1.
  Eigen::AlignedBox2d footprint;  ///< of the flight; the upper floor slab is open above it.

  double lengthM() const { return (risers - 1) * run_m; }
  /// Height above the lower floor of the tread under the point `s` metres along the centre line
  /// from the first riser (0 before it, the full rise after the last tread).
  double treadHeight(double s) const;
  /// The point `s` metres along the centre line from the first riser.
  Eigen::Vector2d pointAt(double s) const { return axis_start + s * direction; }
};

/// An object with the floor index and the room it stands in.
struct HouseObject {
  SceneObjectInfo info;  ///< as written to objects.json.
  int room = -1;         ///< index into House::rooms.
  int floor = 0;
};

struct House {
  std::vector<Level> levels;
  Eigen::AlignedBox2d footprint;  ///< wall centre lines of the outer walls, m.
  double exterior_wall_m = 0.18;  ///< thickness of outer walls.
  double interior_wall_m = 0.12;  ///< thickness of inner walls.
  std::vector<PlanRoom> rooms;
  std::vector<Door> doors;
  std::vector<StructureBox> structure;
  std::optional<Staircase> stairs;
  /// Holes in the floor slabs, with the storey whose floor they open.
  std::vector<std::pair<int, Eigen::AlignedBox2d>> openings;
  /// Areas that must stay free of furniture and doorways: (storey, rectangle).
  std::vector<std::pair<int, Eigen::AlignedBox2d>> keep_out;
  std::vector<HouseObject> objects;
};

}  // namespace navbridge::bridge::worldgen
