#include "bridge/authoring/worldgen/house.h"

#include <cmath>

namespace navbridge::bridge::worldgen {

const char* roomTypeName(RoomType type) {
  switch (type) {
    case RoomType::kBedroom:
      return "bedroom";
    case RoomType::kBathroom:
      return "bathroom";
    case RoomType::kKitchen:
      return "kitchen";
    case RoomType::kLivingRoom:
      return "living_room";
    case RoomType::kDiningRoom:
      return "dining_room";
    case RoomType::kOffice:
      return "office";
    case RoomType::kHallway:
      return "hallway";
  }
  return "room";
}

const char* structureKindName(StructureKind kind) {
  switch (kind) {
    case StructureKind::kFloor:
      return "floor";
    case StructureKind::kCeiling:
      return "ceiling";
    case StructureKind::kWall:
      return "wall";
    case StructureKind::kStairs:
    case StructureKind::kRailing:
      return "stairs";
    case StructureKind::kDoorFrame:
      return "door_frame";
  }
  return "wall";
}

double Staircase::treadHeight(double s) const {
  if (s < 0.0) return 0.0;
  const int k = static_cast<int>(std::floor(s / run_m)) + 1;
  if (k >= risers) return risers * rise_m;
  return k * rise_m;
}

}  // namespace navbridge::bridge::worldgen
