#include "bridge/authoring/worldgen/furnisher.h"

#include <algorithm>
#include <cmath>

#include "bridge/authoring/worldgen/geometry.h"
#include "sim/core/angles.h"

namespace navbridge::bridge::worldgen {
namespace {

constexpr double kWallGapM = 0.02;
constexpr double kObjectGapM = 0.05;
// Yaw of an object whose back is against wall side k: 0 south (y min), 1 east (x max),
// 2 north (y max), 3 west (x min); its front then faces into the room.
constexpr double kSideYaw[4] = {0.0, kPi / 2.0, kPi, 3.0 * kPi / 2.0};

double roundMm(double v) { return std::round(v * 1000.0) / 1000.0; }

// Size ranges in centimetres.
struct SizeCm {
  int w0, w1;  // width (local x)
  int d0, d1;  // depth (local y)
  int h0, h1;  // height
};

struct Spec {
  const char* label;
  SizeCm size;
  std::vector<const char*> colours;
};

const std::vector<const char*> kWood = {"brown", "white", "black", "grey"};
const std::vector<const char*> kFabric = {"blue",  "grey",  "red",   "green",
                                          "brown", "beige", "black", "yellow"};

const Spec kBedDouble{"bed",
                      {140, 180, 200, 210, 95, 110},
                      {"white", "blue", "grey", "beige", "green", "pink", "purple"}};
const Spec kBedSingle{"bed", {90, 100, 195, 205, 85, 100}, {"white", "blue", "grey", "green"}};
const Spec kNightstand{"nightstand", {40, 50, 35, 45, 50, 60}, kWood};
const Spec kWardrobe{"wardrobe", {100, 160, 55, 62, 190, 215}, kWood};
const Spec kDesk{"desk", {100, 160, 60, 75, 72, 78}, kWood};
const Spec kOfficeChair{
    "office chair", {55, 65, 55, 62, 95, 115}, {"black", "grey", "blue", "red"}};
const Spec kLamp{"lamp", {30, 40, 30, 40, 140, 170}, {"black", "white", "gold", "silver"}};
const Spec kPlant{"plant", {35, 50, 35, 50, 70, 130}, {"green"}};
const Spec kSmallPlant{"plant", {25, 35, 25, 35, 40, 70}, {"green"}};
const Spec kShelf{"shelf", {60, 110, 25, 32, 80, 180}, kWood};
const Spec kBookshelf{"bookshelf", {80, 120, 30, 36, 170, 200}, kWood};
const Spec kToilet{"toilet", {38, 42, 65, 72, 75, 82}, {"white"}};
const Spec kSink{"sink", {55, 80, 45, 55, 85, 92}, {"white", "grey", "black"}};
const Spec kBathtub{"bathtub", {160, 175, 70, 80, 55, 62}, {"white"}};
const Spec kCabinet{"cabinet", {40, 100, 30, 45, 70, 100}, kWood};
const Spec kBin{"bin", {25, 32, 25, 32, 35, 50}, {"white", "grey", "black"}};
const Spec kFridge{"fridge", {65, 80, 65, 75, 175, 195}, {"white", "silver", "black", "grey"}};
const Spec kCounter{
    "counter", {120, 220, 60, 65, 88, 92}, {"white", "grey", "brown", "black", "beige"}};
const Spec kStove{"stove", {60, 75, 60, 65, 88, 92}, {"black", "white", "silver"}};
const Spec kKitchenTable{"table", {80, 120, 70, 80, 73, 77}, kWood};
const Spec kChair{"chair", {42, 48, 45, 50, 85, 100}, {"brown", "black", "white", "red", "green"}};
const Spec kSofa{"sofa", {180, 240, 85, 95, 80, 90}, kFabric};
const Spec kCoffeeTable{"coffee table", {80, 120, 45, 60, 40, 48}, kWood};
const Spec kTvStand{"tv stand", {120, 180, 40, 48, 45, 55}, {"black", "brown", "white"}};
const Spec kTv{"tv", {100, 118, 8, 12, 60, 75}, {"black"}};
const Spec kArmchair{"armchair", {75, 90, 75, 90, 80, 95}, kFabric};
const Spec kDiningTable{"dining table", {140, 200, 85, 100, 73, 77}, kWood};
const Spec kSmallDiningTable{"dining table", {110, 130, 75, 85, 73, 77}, kWood};
const Spec kBench{"bench", {90, 140, 35, 42, 42, 48}, {"brown", "white", "black"}};

class RoomFurnisher {
 public:
  RoomFurnisher(House& house, int room, Rng& rng) : house_(house), room_(room), rng_(rng) {
    const PlanRoom& r = house.rooms[static_cast<std::size_t>(room)];
    interior_ = r.interior;
    floor_ = r.floor;
    for (const auto& [f, box] : house.keep_out) {
      if (f == floor_ && box.intersects(interior_)) keep_out_.push_back(Box2::fromAligned(box));
    }
  }

  double minSide() const { return interior_.sizes().minCoeff(); }

  int againstWall(const Spec& spec, int side = -1) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const int k = side >= 0 ? side : static_cast<int>(rng_.uniformInt(0, 3));
      const Eigen::Vector3d s = drawSize(spec);
      const double w = s.x(), d = s.y();
      const Eigen::Vector2d lo = interior_.min(), hi = interior_.max();
      const int along = k % 2 == 0 ? 0 : 1;
      const double u0 = lo[along] + w / 2.0 + kWallGapM;
      const double u1 = hi[along] - w / 2.0 - kWallGapM;
      if (u0 > u1) continue;
      const double u = rng_.uniform(u0, u1);
      Eigen::Vector2d c;
      c[along] = u;
      const int across = 1 - along;
      c[across] =
          (k == 0 || k == 3) ? lo[across] + d / 2.0 + kWallGapM : hi[across] - d / 2.0 - kWallGapM;
      const int ix = tryPlace(spec, c, s, kSideYaw[k], 0.0);
      if (ix >= 0) {
        side_.emplace_back(ix, k);
        return ix;
      }
    }
    return -1;
  }

  int inCorner(const Spec& spec) {
    for (int attempt = 0; attempt < 12; ++attempt) {
      const Eigen::Vector3d s = drawSize(spec);
      const double yaw = std::round(rng_.uniform(0.0, kPi / 2.0) * 1000.0) / 1000.0;
      const double r = s.x() / 2.0 * (std::abs(std::cos(yaw)) + std::abs(std::sin(yaw)));
      const int k = static_cast<int>(rng_.uniformInt(0, 3));
      const Eigen::Vector2d lo = interior_.min(), hi = interior_.max();
      const double off = r + kWallGapM + 0.03;
      const Eigen::Vector2d c((k == 0 || k == 3) ? lo.x() + off : hi.x() - off,
                              k < 2 ? lo.y() + off : hi.y() - off);
      const int ix = tryPlace(spec, c, Eigen::Vector3d(s.x(), s.x(), s.z()), yaw, 0.0);
      if (ix >= 0) return ix;
    }
    return -1;
  }

  // In the middle of the room, long side along the room's long side, with `clearance` metres
  // free all round (for chairs and a walkway).
  int inCentre(const Spec& spec, double clearance) {
    for (int attempt = 0; attempt < 12; ++attempt) {
      const Eigen::Vector3d s = drawSize(spec);
      const Eigen::Vector2d jitter(rng_.uniform(-0.3, 0.3), rng_.uniform(-0.3, 0.3));
      const Eigen::Vector2d c = interior_.center() + jitter;
      const double yaw = interior_.sizes().x() >= interior_.sizes().y() ? 0.0 : kPi / 2.0;
      Box2 zone{c, Eigen::Vector2d(s.x() / 2.0, s.y() / 2.0), yaw};
      zone = zone.inflated(clearance);
      if (!insideInterior(zone, 0.0) || hitsKeepOut(zone)) continue;
      const int ix = tryPlace(spec, c, s, yaw, 0.0);
      if (ix >= 0) return ix;
    }
    return -1;
  }

  // Beside `anchor`, back edges aligned, on its local -x (sign < 0) or +x side.
  int beside(int anchor, const Spec& spec, double sign) {
    const SceneObjectInfo& a = info(anchor);
    const Eigen::Vector3d s = drawSize(spec);
    const Eigen::Vector2d local(sign * (a.size.x() / 2.0 + kObjectGapM + 0.01 + s.x() / 2.0),
                                -a.size.y() / 2.0 + s.y() / 2.0);
    return tryPlace(spec, toWorld(a, local), s, a.yaw, 0.0);
  }

  // In front of `anchor` (its +y side) at `gap` metres; facing it when `facing`.
  int inFront(int anchor, const Spec& spec, double gap, bool facing) {
    const SceneObjectInfo& a = info(anchor);
    const Eigen::Vector3d s = drawSize(spec);
    const Eigen::Vector2d local(0.0, a.size.y() / 2.0 + gap + s.y() / 2.0);
    return tryPlace(spec, toWorld(a, local), s, facing ? wrapTwoPi(a.yaw + kPi) : a.yaw, 0.0);
  }

  // On top of `anchor`, at the back.
  int onTop(int anchor, const Spec& spec) {
    const SceneObjectInfo& a = info(anchor);
    Eigen::Vector3d s = drawSize(spec);
    s.x() = std::min(s.x(), a.size.x());
    s.y() = std::min(s.y(), a.size.y());
    const Eigen::Vector2d local(0.0, -a.size.y() / 2.0 + s.y() / 2.0 + 0.02);
    return add(spec, toWorld(a, local), s, a.yaw, a.size.z());
  }

  // `count` chairs facing the table: along both long sides, one at an end when odd.
  void chairsAround(int table, const Spec& spec, int count) {
    const SceneObjectInfo& t = info(table);
    const int per_side = count / 2;
    const Eigen::Vector3d s = drawSize(spec);
    const std::string colour = rng_.pick(spec.colours);
    for (int side = 0; side < 2; ++side) {
      for (int k = 0; k < per_side; ++k) {
        const double x = (k + 0.5) / per_side * t.size.x() - t.size.x() / 2.0;
        const double y =
            (side == 0 ? 1.0 : -1.0) * (t.size.y() / 2.0 + kObjectGapM + 0.01 + s.y() / 2.0);
        const double yaw = side == 0 ? wrapTwoPi(t.yaw + kPi) : t.yaw;
        tryPlace(spec, toWorld(t, Eigen::Vector2d(x, y)), s, yaw, 0.0, colour);
      }
    }
    if (count % 2 == 1) {
      const double x = t.size.x() / 2.0 + kObjectGapM + 0.01 + s.y() / 2.0;
      tryPlace(spec, toWorld(t, Eigen::Vector2d(x, 0.0)), s, wrapTwoPi(t.yaw + kPi / 2.0), 0.0,
               colour);
    }
  }

  int sideOf(int ix) const {
    const auto it =
        std::find_if(side_.begin(), side_.end(), [&](const auto& p) { return p.first == ix; });
    return it == side_.end() ? -1 : it->second;
  }

 private:
  const SceneObjectInfo& info(int ix) const {
    return house_.objects[static_cast<std::size_t>(ix)].info;
  }

  static Eigen::Vector2d toWorld(const SceneObjectInfo& a, const Eigen::Vector2d& local) {
    const double c = std::cos(a.yaw), s = std::sin(a.yaw);
    return Eigen::Vector2d(a.center.x() + c * local.x() - s * local.y(),
                           a.center.y() + s * local.x() + c * local.y());
  }

  Eigen::Vector3d drawSize(const Spec& spec) {
    const SizeCm& z = spec.size;
    const double w = static_cast<double>(rng_.uniformInt(z.w0, z.w1));
    const double d = static_cast<double>(rng_.uniformInt(z.d0, z.d1));
    const double h = static_cast<double>(rng_.uniformInt(z.h0, z.h1));
    return Eigen::Vector3d(w, d, h) / 100.0;
  }

  bool insideInterior(const Box2& box, double gap) const {
    const Eigen::AlignedBox2d b = box.bounds();
    const Eigen::Vector2d g(gap, gap);
    return (b.min().array() >= (interior_.min() + g).array() - 1e-9).all() &&
           (b.max().array() <= (interior_.max() - g).array() + 1e-9).all();
  }

  bool hitsKeepOut(const Box2& box) const {
    for (const Box2& k : keep_out_) {
      if (boxesOverlap(box, k)) return true;
    }
    return false;
  }

  int tryPlace(const Spec& spec, const Eigen::Vector2d& c, const Eigen::Vector3d& s, double yaw,
               double base, const std::string& colour = "") {
    const Box2 fp{Eigen::Vector2d(roundMm(c.x()), roundMm(c.y())),
                  Eigen::Vector2d(s.x() / 2.0, s.y() / 2.0), yaw};
    if (!insideInterior(fp, kWallGapM - 1e-3) || hitsKeepOut(fp)) return -1;
    for (const HouseObject& o : house_.objects) {
      if (o.room != room_) continue;
      const Box2 other{o.info.center.head<2>(), o.info.size.head<2>() / 2.0, o.info.yaw};
      if (boxesOverlap(fp.inflated(kObjectGapM / 2.0), other.inflated(kObjectGapM / 2.0))) {
        return -1;
      }
    }
    return add(spec, c, s, yaw, base, colour);
  }

  int add(const Spec& spec, const Eigen::Vector2d& c, const Eigen::Vector3d& s, double yaw,
          double base, const std::string& colour = "") {
    HouseObject o;
    o.room = room_;
    o.floor = floor_;
    o.info.id = static_cast<int>(house_.objects.size());
    o.info.label = spec.label;
    o.info.colour = colour.empty() ? std::string(rng_.pick(spec.colours)) : colour;
    o.info.room = house_.rooms[static_cast<std::size_t>(room_)].id;
    const double z0 = house_.levels[static_cast<std::size_t>(floor_)].floor_z + base;
    o.info.center = Eigen::Vector3d(roundMm(c.x()), roundMm(c.y()), roundMm(z0 + s.z() / 2.0));
    o.info.size = Eigen::Vector3d(roundMm(s.x()), roundMm(s.y()), roundMm(s.z()));
    o.info.yaw = yaw;
    house_.objects.push_back(o);
    return o.info.id;
  }

  House& house_;
  int room_;
  Rng& rng_;
  int floor_ = 0;
  Eigen::AlignedBox2d interior_;
  std::vector<Box2> keep_out_;
  std::vector<std::pair<int, int>> side_;  // (object, wall side) of wall-placed objects
};

void furnishBedroom(RoomFurnisher& f, Rng& rng) {
  const int bed = f.againstWall(f.minSide() < 3.0 ? kBedSingle : kBedDouble);
  if (bed >= 0) {
    f.beside(bed, kNightstand, 1.0);
    if (rng.chance(0.7)) f.beside(bed, kNightstand, -1.0);
  }
  if (rng.chance(0.8)) f.againstWall(kWardrobe);
  if (rng.chance(0.35)) {
    const int desk = f.againstWall(kDesk);
    if (desk >= 0) f.inFront(desk, kOfficeChair, 0.05, true);
  }
  if (rng.chance(0.3)) f.againstWall(kShelf);
  if (rng.chance(0.6)) f.inCorner(kLamp);
  if (rng.chance(0.5)) f.inCorner(kPlant);
}

void furnishBathroom(RoomFurnisher& f, Rng& rng) {
  f.againstWall(kToilet);
  f.againstWall(kSink);
  if (rng.chance(0.6)) f.againstWall(kBathtub);
  if (rng.chance(0.5)) f.againstWall(kCabinet);
  if (rng.chance(0.4)) f.inCorner(kBin);
  if (rng.chance(0.3)) f.inCorner(kSmallPlant);
}

void furnishKitchen(RoomFurnisher& f, Rng& rng) {
  f.againstWall(kFridge);
  f.againstWall(kCounter);
  f.againstWall(kStove);
  if (rng.chance(0.6)) f.againstWall(kCounter);
  if (f.minSide() >= 3.3 && rng.chance(0.6)) {
    const int table = f.inCentre(kKitchenTable, 0.95);
    if (table >= 0) f.chairsAround(table, kChair, 2);
  }
  if (rng.chance(0.5)) f.inCorner(kBin);
  if (rng.chance(0.4)) f.inCorner(kPlant);
}

void furnishLivingRoom(RoomFurnisher& f, Rng& rng) {
  const int sofa = f.againstWall(kSofa);
  if (sofa >= 0) {
    f.inFront(sofa, kCoffeeTable, 0.4, false);
    const int stand = f.againstWall(kTvStand, (f.sideOf(sofa) + 2) % 4);
    if (stand >= 0) f.onTop(stand, kTv);
  }
  if (rng.chance(0.6)) f.againstWall(kArmchair);
  if (rng.chance(0.6)) f.againstWall(kBookshelf);
  if (rng.chance(0.7)) f.inCorner(kPlant);
  if (rng.chance(0.5)) f.inCorner(kLamp);
}

void furnishDiningRoom(RoomFurnisher& f, Rng& rng) {
  int table = f.inCentre(kDiningTable, 1.15);
  int chairs = rng.chance(0.5) ? 6 : 4;
  if (table < 0) {
    table = f.inCentre(kSmallDiningTable, 1.1);
    chairs = 4;
  }
  if (table >= 0) f.chairsAround(table, kChair, chairs);
  if (rng.chance(0.7)) f.againstWall(kCabinet);
  if (rng.chance(0.6)) f.inCorner(kPlant);
  if (rng.chance(0.3)) f.inCorner(kLamp);
}

void furnishOffice(RoomFurnisher& f, Rng& rng) {
  const int desk = f.againstWall(kDesk);
  if (desk >= 0) f.inFront(desk, kOfficeChair, 0.05, true);
  if (rng.chance(0.8)) f.againstWall(kBookshelf);
  if (rng.chance(0.4)) f.againstWall(kCabinet);
  if (rng.chance(0.3)) f.againstWall(kArmchair);
  if (rng.chance(0.6)) f.inCorner(kPlant);
  if (rng.chance(0.5)) f.inCorner(kLamp);
}

void furnishHallway(RoomFurnisher& f, Rng& rng) {
  if (rng.chance(0.6)) f.againstWall(kShelf);
  if (rng.chance(0.4)) f.againstWall(kBench);
  if (rng.chance(0.3)) f.againstWall(kCabinet);
  if (rng.chance(0.7)) f.inCorner(kPlant);
  if (rng.chance(0.3)) f.inCorner(kLamp);
}

}  // namespace

void furnishHouse(House& house, Rng& rng) {
  house.objects.clear();
  for (std::size_t r = 0; r < house.rooms.size(); ++r) {
    RoomFurnisher f(house, static_cast<int>(r), rng);
    switch (house.rooms[r].type) {
      case RoomType::kBedroom:
        furnishBedroom(f, rng);
        break;
      case RoomType::kBathroom:
        furnishBathroom(f, rng);
        break;
      case RoomType::kKitchen:
        furnishKitchen(f, rng);
        break;
      case RoomType::kLivingRoom:
        furnishLivingRoom(f, rng);
        break;
      case RoomType::kDiningRoom:
        furnishDiningRoom(f, rng);
        break;
      case RoomType::kOffice:
        furnishOffice(f, rng);
        break;
      case RoomType::kHallway:
        furnishHallway(f, rng);
        break;
    }
    // No room stays empty: a small plant, else a shelf, when the recipe placed nothing.
    const auto in_room = [&] {
      return std::any_of(house.objects.begin(), house.objects.end(),
                         [&](const HouseObject& o) { return o.room == static_cast<int>(r); });
    };
    if (!in_room() && f.inCorner(kSmallPlant) < 0) f.againstWall(kShelf);
  }
}

bool everyRoomFurnished(const House& house) {
  std::vector<char> has(house.rooms.size(), 0);
  for (const HouseObject& o : house.objects) has[static_cast<std::size_t>(o.room)] = 1;
  return std::find(has.begin(), has.end(), 0) == has.end();
}

}  // namespace navbridge::bridge::worldgen
