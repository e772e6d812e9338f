#include "bridge/authoring/worldgen/floor_plan.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>
#include <utility>

#include "sim/core/error.h"

namespace navbridge::bridge::worldgen {
namespace {

// Plan coordinates are whole centimetres, so that shared walls compare exactly.
constexpr int kMinSideCm = 270;
constexpr int kMaxSideCm = 600;
constexpr int kStairRoomMinCm = 570;
constexpr int kSplitStepCm = 10;
constexpr int kDoorMinCm = 80;
constexpr int kDoorMaxCm = 110;
constexpr int kDoorEndMarginCm = 35;  // from the wall's ends to the doorway's edge
constexpr int kDoorMinOverlapCm = kDoorMaxCm + 2 * kDoorEndMarginCm;
constexpr double kDoorZoneDepthM = 1.1;  // kept free on both sides of a doorway
constexpr double kDoorZoneSideM = 0.15;
constexpr double kSlabM = 0.15;
constexpr double kCeilingM = 0.05;  // the part of a slab meshed as the ceiling below it
constexpr double kRoofM = 0.10;
constexpr double kMaxRiseM = 0.18;
constexpr double kLandingM = 0.7;
constexpr double kRailingM = 0.05;
constexpr double kRailingHeightM = 1.0;

double metres(int cm) { return cm / 100.0; }

struct RectCm {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int w() const { return x1 - x0; }
  int h() const { return y1 - y0; }
  int side(int axis) const { return axis == 0 ? w() : h(); }
  long long area() const { return static_cast<long long>(w()) * h(); }
  bool operator==(const RectCm& o) const {
    return x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1;
  }
};

Eigen::AlignedBox2d toBox(const RectCm& r) {
  return {Eigen::Vector2d(metres(r.x0), metres(r.y0)), Eigen::Vector2d(metres(r.x1), metres(r.y1))};
}

// A guillotine subdivision: node 0 is the footprint; a split node cuts its rectangle at `cut`
// across `axis` (0: a line x = cut, 1: a line y = cut) into child[0] (below) and child[1].
struct TreeNode {
  RectCm rect;
  int axis = -1;
  int cut = 0;
  int child[2] = {-1, -1};
  bool frozen = false;  // a leaf that must stay whole
  bool leaf() const { return axis < 0; }
};
using Tree = std::vector<TreeNode>;

void splitNode(Tree& tree, int ix, int axis, int cut) {
  RectCm a = tree[static_cast<std::size_t>(ix)].rect;
  RectCm b = a;
  if (axis == 0) {
    a.x1 = cut;
    b.x0 = cut;
  } else {
    a.y1 = cut;
    b.y0 = cut;
  }
  const int ia = static_cast<int>(tree.size());
  tree.push_back({a});
  tree.push_back({b});
  TreeNode& n = tree[static_cast<std::size_t>(ix)];
  n.axis = axis;
  n.cut = cut;
  n.child[0] = ia;
  n.child[1] = ia + 1;
}

// Leaves in depth-first order (child 0 first): the room order.
void collectLeaves(const Tree& tree, int ix, std::vector<int>& out) {
  const TreeNode& n = tree[static_cast<std::size_t>(ix)];
  if (n.leaf()) {
    out.push_back(ix);
    return;
  }
  collectLeaves(tree, n.child[0], out);
  collectLeaves(tree, n.child[1], out);
}

std::vector<int> leavesOf(const Tree& tree) {
  std::vector<int> out;
  collectLeaves(tree, 0, out);
  return out;
}

// Splits leaves (mostly the largest) until there are `target`; false when no leaf can be split.
bool splitUntil(Tree& tree, int target, Rng& rng) {
  for (;;) {
    const std::vector<int> leaves = leavesOf(tree);
    if (static_cast<int>(leaves.size()) >= target) return true;
    std::vector<int> splittable;
    for (int ix : leaves) {
      const TreeNode& n = tree[static_cast<std::size_t>(ix)];
      if (!n.frozen && std::max(n.rect.w(), n.rect.h()) >= 2 * kMinSideCm) splittable.push_back(ix);
    }
    if (splittable.empty()) return false;
    int chosen = splittable.front();
    if (rng.chance(0.7)) {
      for (int ix : splittable) {
        if (tree[static_cast<std::size_t>(ix)].rect.area() >
            tree[static_cast<std::size_t>(chosen)].rect.area()) {
          chosen = ix;
        }
      }
    } else {
      chosen = rng.pick(splittable);
    }
    const RectCm r = tree[static_cast<std::size_t>(chosen)].rect;
    const bool can_x = r.w() >= 2 * kMinSideCm;
    const bool can_y = r.h() >= 2 * kMinSideCm;
    int axis = can_x ? 0 : 1;
    if (can_x && can_y) axis = (r.w() >= r.h()) == rng.chance(0.8) ? 0 : 1;
    const int lo = (axis == 0 ? r.x0 : r.y0) + kMinSideCm;
    const int hi = (axis == 0 ? r.x1 : r.y1) - kMinSideCm;
    const int cut =
        lo + kSplitStepCm * static_cast<int>(rng.uniformInt(0, (hi - lo) / kSplitStepCm));
    splitNode(tree, chosen, axis, cut);
  }
}

bool roomsFit(const Tree& tree) {
  for (int ix : leavesOf(tree)) {
    const RectCm& r = tree[static_cast<std::size_t>(ix)].rect;
    if (r.w() < kMinSideCm || r.h() < kMinSideCm) return false;
    if (r.w() > kMaxSideCm || r.h() > kMaxSideCm) return false;
  }
  return true;
}

// The path of node indices from the root to `leaf`.
bool pathTo(const Tree& tree, int ix, int leaf, std::vector<int>& path) {
  path.push_back(ix);
  if (ix == leaf) return true;
  const TreeNode& n = tree[static_cast<std::size_t>(ix)];
  if (!n.leaf()) {
    if (pathTo(tree, n.child[0], leaf, path) || pathTo(tree, n.child[1], leaf, path)) return true;
  }
  path.pop_back();
  return false;
}

// The upper storey: the cuts that isolate `stair_leaf` of `lower`, that leaf frozen.
Tree upperTree(const Tree& lower, int stair_leaf, int* upper_stair_leaf) {
  std::vector<int> path;
  pathTo(lower, 0, stair_leaf, path);
  Tree tree{{lower[0].rect}};
  int cur = 0;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const TreeNode& n = lower[static_cast<std::size_t>(path[k])];
    splitNode(tree, cur, n.axis, n.cut);
    const int side = n.child[0] == path[k + 1] ? 0 : 1;
    cur = tree[static_cast<std::size_t>(cur)].child[side];
  }
  tree[static_cast<std::size_t>(cur)].frozen = true;
  *upper_stair_leaf = cur;
  return tree;
}

// Room types of one storey's rooms (indices into `rects`); `hallway` is pre-set or -1.
std::vector<RoomType> assignTypes(const std::vector<RectCm>& rects, int hallway, bool upper,
                                  bool two_storeys, Rng& rng) {
  const int n = static_cast<int>(rects.size());
  std::vector<RoomType> types(static_cast<std::size_t>(n), RoomType::kBedroom);
  std::vector<int> rest;
  for (int i = 0; i < n; ++i) {
    if (i != hallway) rest.push_back(i);
  }
  if (hallway < 0 && !two_storeys && n >= 6) {
    // A single-storey house makes its most elongated narrow room a hallway.
    double best = 1.8;
    for (int i : rest) {
      const RectCm& r = rects[static_cast<std::size_t>(i)];
      const double aspect = static_cast<double>(std::max(r.w(), r.h())) / std::min(r.w(), r.h());
      if (std::min(r.w(), r.h()) <= 320 && aspect >= best) {
        best = aspect;
        hallway = i;
      }
    }
    rest.erase(std::remove(rest.begin(), rest.end(), hallway), rest.end());
  }
  if (hallway >= 0) types[static_cast<std::size_t>(hallway)] = RoomType::kHallway;

  std::vector<RoomType> wanted;
  if (!two_storeys) {
    wanted = {RoomType::kLivingRoom, RoomType::kKitchen, RoomType::kBedroom, RoomType::kBathroom,
              RoomType::kDiningRoom, RoomType::kOffice,  RoomType::kBedroom, RoomType::kBathroom,
              RoomType::kBedroom,    RoomType::kOffice,  RoomType::kBedroom, RoomType::kDiningRoom,
              RoomType::kBedroom,    RoomType::kOffice};
  } else if (!upper) {
    wanted = {RoomType::kLivingRoom, RoomType::kKitchen, RoomType::kDiningRoom, RoomType::kBathroom,
              RoomType::kOffice,     RoomType::kBedroom, RoomType::kOffice};
  } else {
    wanted = {RoomType::kBedroom, RoomType::kBathroom, RoomType::kBedroom, RoomType::kOffice,
              RoomType::kBedroom, RoomType::kBathroom, RoomType::kBedroom};
  }
  wanted.resize(rest.size(), RoomType::kBedroom);
  // Large types go to large rooms and bathrooms to small ones; ties are broken at random.
  auto rank = [](RoomType t) {
    switch (t) {
      case RoomType::kLivingRoom:
        return 0;
      case RoomType::kDiningRoom:
        return 1;
      case RoomType::kKitchen:
      case RoomType::kBedroom:
        return 2;
      case RoomType::kOffice:
        return 3;
      default:
        return 4;
    }
  };
  std::vector<std::pair<int, std::uint64_t>> order;  // (rank, tie-break) per wanted type
  for (RoomType t : wanted) order.emplace_back(rank(t), rng.next());
  std::vector<std::size_t> type_ix(wanted.size());
  std::iota(type_ix.begin(), type_ix.end(), 0);
  std::sort(type_ix.begin(), type_ix.end(),
            [&](std::size_t a, std::size_t b) { return order[a] < order[b]; });
  std::vector<int> by_area = rest;
  std::stable_sort(by_area.begin(), by_area.end(), [&](int a, int b) {
    return rects[static_cast<std::size_t>(a)].area() > rects[static_cast<std::size_t>(b)].area();
  });
  for (std::size_t k = 0; k < by_area.size(); ++k) {
    types[static_cast<std::size_t>(by_area[k])] = wanted[type_ix[k]];
  }
  return types;
}

struct DoorCandidate {
  int a = -1, b = -1;
  int floor = 0;
  int axis = 0;  // normal axis
  int line = 0;  // cm
  int lo = 0, hi = 0;
};

struct PlacedDoor {
  DoorCandidate cand;
  int center_cm = 0;
  int width_cm = 0;
};

bool overlapsKeepOut(const House& house, int floor, const Eigen::AlignedBox2d& zone) {
  for (const auto& [f, box] : house.keep_out) {
    if (f == floor && box.intersects(zone)) return true;
  }
  return false;
}

Eigen::AlignedBox2d doorZone(int axis, double line_m, double center_m, double width_m) {
  const double d = kDoorZoneDepthM;
  const double s = width_m / 2.0 + kDoorZoneSideM;
  if (axis == 0) {
    return {Eigen::Vector2d(line_m - d, center_m - s), Eigen::Vector2d(line_m + d, center_m + s)};
  }
  return {Eigen::Vector2d(center_m - s, line_m - d), Eigen::Vector2d(center_m + s, line_m + d)};
}

std::optional<PlacedDoor> placeDoor(const DoorCandidate& c, const House& house, Rng& rng) {
  for (int attempt = 0; attempt < 12; ++attempt) {
    const int width = static_cast<int>(rng.uniformInt(kDoorMinCm, kDoorMaxCm));
    const int lo = c.lo + kDoorEndMarginCm + (width + 1) / 2;
    const int hi = c.hi - kDoorEndMarginCm - (width + 1) / 2;
    if (lo > hi) continue;
    const int center = static_cast<int>(rng.uniformInt(lo, hi));
    const Eigen::AlignedBox2d zone =
        doorZone(c.axis, metres(c.line), metres(center), metres(width));
    if (overlapsKeepOut(house, c.floor, zone)) continue;
    return PlacedDoor{c, center, width};
  }
  return std::nullopt;
}

int findRoot(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}

Eigen::AlignedBox3d box3(double x0, double y0, double z0, double x1, double y1, double z1) {
  return {Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)};
}

// Axis-aligned box from a rectangle in the (along, lateral) coordinates of `along_axis`.
Eigen::AlignedBox2d alongBox(int along_axis, double a0, double a1, double l0, double l1) {
  const double amin = std::min(a0, a1), amax = std::max(a0, a1);
  const double lmin = std::min(l0, l1), lmax = std::max(l0, l1);
  if (along_axis == 0) return {Eigen::Vector2d(amin, lmin), Eigen::Vector2d(amax, lmax)};
  return {Eigen::Vector2d(lmin, amin), Eigen::Vector2d(lmax, amax)};
}

// Slab boxes covering `area` minus the holes of `floor` (at most one hole per storey).
void addSlab(House& house, StructureKind kind, int floor, const Eigen::AlignedBox2d& area,
             double z0, double z1, const std::optional<Eigen::AlignedBox2d>& hole) {
  auto add = [&](double x0, double y0, double x1, double y1) {
    if (x1 - x0 > 1e-9 && y1 - y0 > 1e-9) {
      house.structure.push_back({kind, floor, box3(x0, y0, z0, x1, y1, z1)});
    }
  };
  const Eigen::Vector2d lo = area.min(), hi = area.max();
  if (!hole) {
    add(lo.x(), lo.y(), hi.x(), hi.y());
    return;
  }
  const Eigen::Vector2d hl = hole->min(), hh = hole->max();
  add(lo.x(), lo.y(), hl.x(), hi.y());
  add(hh.x(), lo.y(), hi.x(), hi.y());
  add(hl.x(), lo.y(), hh.x(), hl.y());
  add(hl.x(), hh.y(), hh.x(), hi.y());
}

// Places the staircase in the hallway pair; false when it does not fit.
bool placeStairs(House& house, int lower, int upper, Rng& rng) {
  const PlanRoom& room = house.rooms[static_cast<std::size_t>(lower)];
  const Eigen::AlignedBox2d& in = room.interior;
  const int a = room.box.sizes().x() >= room.box.sizes().y() ? 0 : 1;
  const int l = 1 - a;
  const double length = in.sizes()[a];
  const double storey = house.levels[1].floor_z - house.levels[0].floor_z;
  Staircase st;
  st.room_lower = lower;
  st.room_upper = upper;
  st.risers = static_cast<int>(std::ceil(storey / kMaxRiseM - 1e-9));
  st.rise_m = storey / st.risers;
  const int max_run_cm =
      static_cast<int>(std::floor((length - 2.0 * kLandingM) * 100.0 / (st.risers - 1) + 1e-9));
  if (max_run_cm < 27) return false;
  st.run_m = metres(static_cast<int>(rng.uniformInt(27, std::min(30, max_run_cm))));
  st.width_m = metres(static_cast<int>(rng.uniformInt(95, 110)));
  const double flight = st.lengthM();
  const double slack = std::max(0.0, length - flight - 2.0 * kLandingM);
  const double bottom = kLandingM + metres(static_cast<int>(rng.uniformInt(
                                        0, static_cast<std::int64_t>(std::floor(slack * 100.0)))));

  // Prefer the outer long wall, where the flight blocks no doorway.
  const bool low_outer = room.box.min()[l] == house.footprint.min()[l];
  const bool high_outer = room.box.max()[l] == house.footprint.max()[l];
  bool at_low = rng.chance(0.5);
  if (low_outer != high_outer && rng.chance(0.8)) at_low = low_outer;
  const double lat0 = at_low ? in.min()[l] : in.max()[l] - st.width_m;
  const double lat1 = lat0 + st.width_m;
  const double open_edge = at_low ? lat1 : lat0;  // the flight's side away from the wall
  const double out = at_low ? 1.0 : -1.0;         // lateral direction away from the wall
  const double sign = rng.chance(0.5) ? 1.0 : -1.0;
  const double s0 = sign > 0 ? in.min()[a] + bottom : in.max()[a] - bottom;
  const double s1 = s0 + sign * flight;

  Eigen::Vector2d start;
  start[a] = s0;
  start[l] = (lat0 + lat1) / 2.0;
  st.axis_start = start;
  st.direction = Eigen::Vector2d::Zero();
  st.direction[a] = sign;
  st.footprint = alongBox(a, s0, s1, lat0, lat1);

  const double z0 = house.levels[0].floor_z;
  const double z1 = house.levels[1].floor_z;
  for (int k = 1; k < st.risers; ++k) {
    const Eigen::AlignedBox2d tread =
        alongBox(a, s0 + sign * (k - 1) * st.run_m, s0 + sign * k * st.run_m, lat0, lat1);
    house.structure.push_back({StructureKind::kStairs, 0,
                               box3(tread.min().x(), tread.min().y(), z0, tread.max().x(),
                                    tread.max().y(), z0 + k * st.rise_m)});
  }
  house.openings.emplace_back(1, st.footprint);
  // Railings on the upper floor along the open side and across the bottom end of the opening.
  const Eigen::AlignedBox2d side = alongBox(a, s0, s1, open_edge, open_edge + out * kRailingM);
  const Eigen::AlignedBox2d end =
      alongBox(a, s0 - sign * kRailingM, s0, at_low ? lat0 : lat0 - kRailingM,
               at_low ? lat1 + kRailingM : lat1);
  for (const auto& r : {side, end}) {
    house.structure.push_back(
        {StructureKind::kRailing, 1,
         box3(r.min().x(), r.min().y(), z1, r.max().x(), r.max().y(), z1 + kRailingHeightM)});
  }
  // Kept free: the flight with its foot on the lower floor; the opening, its railings and the
  // landing at the top on the upper floor.
  auto clip = [&](Eigen::AlignedBox2d b) { return b.intersection(in); };
  house.keep_out.emplace_back(0, clip(alongBox(a, s0 - sign * 0.9, s1, lat0 - (at_low ? 0.0 : 0.3),
                                               lat1 + (at_low ? 0.3 : 0.0))));
  house.keep_out.emplace_back(
      1, clip(alongBox(a, s0 - sign * 0.35, s1 + sign * 0.8, lat0 - (at_low ? 0.0 : 0.35),
                       lat1 + (at_low ? 0.35 : 0.0))));
  house.stairs = st;
  return true;
}

// Walls of one storey: the union of the room sides on every wall line, minus the doorways.
void addWalls(House& house, int floor, const std::vector<RectCm>& rects,
              const std::vector<PlacedDoor>& doors, const RectCm& fp, double door_h) {
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> spans;  // (axis, line)
  for (const RectCm& r : rects) {
    spans[{0, r.x0}].emplace_back(r.y0, r.y1);
    spans[{0, r.x1}].emplace_back(r.y0, r.y1);
    spans[{1, r.y0}].emplace_back(r.x0, r.x1);
    spans[{1, r.y1}].emplace_back(r.x0, r.x1);
  }
  const Level& level = house.levels[static_cast<std::size_t>(floor)];
  const double z0 = level.floor_z;
  const double z1 = level.floor_z + level.wall_height;
  for (auto& [key, list] : spans) {
    // Plain copies, not a structured binding: lambdas below use them (C++17 forbids capturing
    // a binding, and clang rejects it).
    const auto axis = key.first;
    const auto line = key.second;
    std::sort(list.begin(), list.end());
    std::vector<std::pair<int, int>> merged;
    for (const auto& s : list) {
      if (!merged.empty() && s.first <= merged.back().second) {
        merged.back().second = std::max(merged.back().second, s.second);
      } else {
        merged.push_back(s);
      }
    }
    const bool outer =
        axis == 0 ? (line == fp.x0 || line == fp.x1) : (line == fp.y0 || line == fp.y1);
    const double t = outer ? house.exterior_wall_m : house.interior_wall_m;
    const double c = metres(line);
    std::vector<std::pair<double, double>> cuts;  // doorway openings on this line, m
    for (const PlacedDoor& d : doors) {
      if (d.cand.axis == axis && d.cand.line == line) {
        cuts.emplace_back(metres(d.center_cm) - metres(d.width_cm) / 2.0,
                          metres(d.center_cm) + metres(d.width_cm) / 2.0);
      }
    }
    std::sort(cuts.begin(), cuts.end());
    auto addPiece = [&](double s, double e) {
      if (e - s < 1e-9) return;
      const Eigen::AlignedBox3d b = axis == 0 ? box3(c - t / 2.0, s, z0, c + t / 2.0, e, z1)
                                              : box3(s, c - t / 2.0, z0, e, c + t / 2.0, z1);
      house.structure.push_back({StructureKind::kWall, floor, b});
    };
    for (const auto& [s_cm, e_cm] : merged) {
      // Wall ends are extended by half a thickness to close corners; doorway edges are not.
      double s = metres(s_cm) - t / 2.0;
      const double e = metres(e_cm) + t / 2.0;
      for (const auto& [c0, c1] : cuts) {
        if (c1 <= metres(s_cm) || c0 >= metres(e_cm)) continue;
        addPiece(s, c0);
        s = c1;
      }
      addPiece(s, e);
    }
  }
  for (const PlacedDoor& d : doors) {
    const double c = metres(d.cand.line);
    const double t = house.interior_wall_m;
    const double w0 = metres(d.center_cm) - metres(d.width_cm) / 2.0;
    const double w1 = metres(d.center_cm) + metres(d.width_cm) / 2.0;
    const double zd = z0 + door_h;
    const Eigen::AlignedBox3d b = d.cand.axis == 0 ? box3(c - t / 2.0, w0, zd, c + t / 2.0, w1, z1)
                                                   : box3(w0, c - t / 2.0, zd, w1, c + t / 2.0, z1);
    house.structure.push_back({StructureKind::kDoorFrame, floor, b});
  }
}

}  // namespace

std::optional<House> generateFloorPlan(const HouseOptions& options, Rng& rng) {
  NAVBRIDGE_CHECK(options.floors == 1 || options.floors == 2, "generateFloorPlan: floors");
  NAVBRIDGE_CHECK(
      options.min_rooms >= 5 && options.min_rooms <= options.max_rooms && options.max_rooms <= 14,
      "generateFloorPlan: rooms");
  const bool two = options.floors == 2;
  const int total = static_cast<int>(rng.uniformInt(options.min_rooms, options.max_rooms));
  const int n0 = two ? (total + 1) / 2 : total;
  const int n1 = total - n0;

  // Footprint: about 12-19 m^2 a room, aspect 1-1.7, whole decimetres.
  const double area = n0 * rng.uniform(12.0, 19.0);
  const double aspect = rng.uniform(1.0, 1.7);
  int w = 10 * static_cast<int>(std::lround(std::sqrt(area * aspect) * 10.0));
  int h = 10 * static_cast<int>(std::lround(area / (w / 100.0) * 10.0));
  w = std::max(w, kMinSideCm);
  h = std::max(h, kMinSideCm);
  if (rng.chance(0.5)) std::swap(w, h);
  const RectCm fp{0, 0, w, h};

  Tree lower{{fp}};
  if (!splitUntil(lower, n0, rng) || !roomsFit(lower)) return std::nullopt;
  std::vector<Tree> trees{lower};
  int stair_leaf[2] = {-1, -1};
  if (two) {
    std::vector<int> candidates;
    for (int ix : leavesOf(lower)) {
      const RectCm& r = lower[static_cast<std::size_t>(ix)].rect;
      if (std::max(r.w(), r.h()) >= kStairRoomMinCm) candidates.push_back(ix);
    }
    if (candidates.empty()) return std::nullopt;
    stair_leaf[0] = rng.pick(candidates);
    Tree upper = upperTree(lower, stair_leaf[0], &stair_leaf[1]);
    if (static_cast<int>(leavesOf(upper).size()) > n1) return std::nullopt;
    if (!splitUntil(upper, n1, rng) || !roomsFit(upper)) return std::nullopt;
    trees.push_back(upper);
  }

  House house;
  house.footprint = toBox(fp);
  house.exterior_wall_m = metres(static_cast<int>(rng.uniformInt(15, 20)));
  house.interior_wall_m = metres(static_cast<int>(rng.uniformInt(10, 15)));
  const double wall_h =
      metres(static_cast<int>(two ? rng.uniformInt(260, 270) : rng.uniformInt(260, 300)));
  for (int f = 0; f < options.floors; ++f) {
    house.levels.push_back({std::round(f * (wall_h + kSlabM) * 1000.0) / 1000.0, wall_h});
  }
  const double door_h = metres(static_cast<int>(rng.uniformInt(200, 210)));

  // Rooms, storey by storey, in depth-first leaf order.
  std::vector<std::vector<RectCm>> rects(trees.size());
  std::vector<std::vector<int>> room_ix(trees.size());
  int stair_room[2] = {-1, -1};
  for (std::size_t f = 0; f < trees.size(); ++f) {
    int hall = -1;
    for (int ix : leavesOf(trees[f])) {
      if (ix == stair_leaf[f]) hall = static_cast<int>(rects[f].size());
      rects[f].push_back(trees[f][static_cast<std::size_t>(ix)].rect);
    }
    const std::vector<RoomType> types = assignTypes(rects[f], hall, f == 1, two, rng);
    for (std::size_t k = 0; k < rects[f].size(); ++k) {
      const RectCm& r = rects[f][k];
      PlanRoom room;
      room.id = "r" + std::to_string(house.rooms.size());
      room.type = types[k];
      room.floor = static_cast<int>(f);
      room.box = toBox(r);
      auto half = [&](bool outer) {
        return (outer ? house.exterior_wall_m : house.interior_wall_m) / 2.0;
      };
      room.interior = Eigen::AlignedBox2d(
          Eigen::Vector2d(metres(r.x0) + half(r.x0 == fp.x0), metres(r.y0) + half(r.y0 == fp.y0)),
          Eigen::Vector2d(metres(r.x1) - half(r.x1 == fp.x1), metres(r.y1) - half(r.y1 == fp.y1)));
      if (static_cast<int>(k) == hall) stair_room[f] = static_cast<int>(house.rooms.size());
      room_ix[f].push_back(static_cast<int>(house.rooms.size()));
      house.rooms.push_back(room);
    }
  }
  if (two && !placeStairs(house, stair_room[0], stair_room[1], rng)) return std::nullopt;

  // Doorways: a random spanning tree over the candidate walls, then extra doorways for loops.
  std::vector<DoorCandidate> candidates;
  for (std::size_t f = 0; f < trees.size(); ++f) {
    const auto& rs = rects[f];
    for (std::size_t i = 0; i < rs.size(); ++i) {
      for (std::size_t j = i + 1; j < rs.size(); ++j) {
        const RectCm& a = rs[i];
        const RectCm& b = rs[j];
        DoorCandidate c;
        c.a = room_ix[f][i];
        c.b = room_ix[f][j];
        c.floor = static_cast<int>(f);
        if (a.x1 == b.x0 || a.x0 == b.x1) {
          c.axis = 0;
          c.line = a.x1 == b.x0 ? a.x1 : a.x0;
          c.lo = std::max(a.y0, b.y0);
          c.hi = std::min(a.y1, b.y1);
        } else if (a.y1 == b.y0 || a.y0 == b.y1) {
          c.axis = 1;
          c.line = a.y1 == b.y0 ? a.y1 : a.y0;
          c.lo = std::max(a.x0, b.x0);
          c.hi = std::min(a.x1, b.x1);
        } else {
          continue;
        }
        if (c.hi - c.lo >= kDoorMinOverlapCm) candidates.push_back(c);
      }
    }
  }
  std::vector<PlacedDoor> placed;
  for (const DoorCandidate& c : candidates) {
    if (auto d = placeDoor(c, house, rng)) placed.push_back(*d);
  }
  rng.shuffle(placed);
  std::vector<int> parent(house.rooms.size());
  std::iota(parent.begin(), parent.end(), 0);
  if (two) parent[static_cast<std::size_t>(stair_room[1])] = stair_room[0];
  std::vector<PlacedDoor> chosen;
  std::vector<PlacedDoor> extra;
  for (const PlacedDoor& d : placed) {
    const int ra = findRoot(parent, d.cand.a);
    const int rb = findRoot(parent, d.cand.b);
    if (ra != rb) {
      parent[static_cast<std::size_t>(ra)] = rb;
      chosen.push_back(d);
    } else {
      extra.push_back(d);
    }
  }
  const int root = findRoot(parent, 0);
  for (std::size_t r = 0; r < house.rooms.size(); ++r) {
    if (findRoot(parent, static_cast<int>(r)) != root) return std::nullopt;
  }
  if (extra.empty()) return std::nullopt;  // every house has a loop
  for (std::size_t k = 0; k < extra.size(); ++k) {
    if (k == 0 || rng.chance(0.4)) chosen.push_back(extra[k]);
  }
  // Doorways in a fixed order (storey, rooms), whatever the tree drew.
  std::sort(chosen.begin(), chosen.end(), [](const PlacedDoor& x, const PlacedDoor& y) {
    return std::make_tuple(x.cand.floor, x.cand.a, x.cand.b) <
           std::make_tuple(y.cand.floor, y.cand.a, y.cand.b);
  });
  for (const PlacedDoor& d : chosen) {
    Door door;
    door.floor = d.cand.floor;
    door.room_a = d.cand.a;
    door.room_b = d.cand.b;
    door.normal_axis = d.cand.axis;
    door.width_m = metres(d.width_cm);
    door.height_m = door_h;
    door.wall_thickness_m = house.interior_wall_m;
    door.center = d.cand.axis == 0 ? Eigen::Vector2d(metres(d.cand.line), metres(d.center_cm))
                                   : Eigen::Vector2d(metres(d.center_cm), metres(d.cand.line));
    house.doors.push_back(door);
    house.keep_out.emplace_back(door.floor, doorZone(door.normal_axis, metres(d.cand.line),
                                                     metres(d.center_cm), door.width_m));
  }

  // Walls, door frames and slabs.
  for (std::size_t f = 0; f < trees.size(); ++f) {
    std::vector<PlacedDoor> on_floor;
    for (const PlacedDoor& d : chosen) {
      if (d.cand.floor == static_cast<int>(f)) on_floor.push_back(d);
    }
    addWalls(house, static_cast<int>(f), rects[f], on_floor, fp, door_h);
  }
  const double e = house.exterior_wall_m / 2.0;
  const Eigen::AlignedBox2d slab(house.footprint.min() - Eigen::Vector2d(e, e),
                                 house.footprint.max() + Eigen::Vector2d(e, e));
  addSlab(house, StructureKind::kFloor, 0, slab, -kSlabM, 0.0, std::nullopt);
  for (std::size_t f = 0; f < house.levels.size(); ++f) {
    const Level& lv = house.levels[f];
    const double top = lv.floor_z + lv.wall_height;
    if (f + 1 < house.levels.size()) {
      const std::optional<Eigen::AlignedBox2d> hole = house.stairs->footprint;
      addSlab(house, StructureKind::kCeiling, static_cast<int>(f), slab, top, top + kCeilingM,
              hole);
      addSlab(house, StructureKind::kFloor, static_cast<int>(f + 1), slab, top + kCeilingM,
              house.levels[f + 1].floor_z, hole);
    } else {
      addSlab(house, StructureKind::kCeiling, static_cast<int>(f), slab, top, top + kRoofM,
              std::nullopt);
    }
  }
  return house;
}

}  // namespace navbridge::bridge::worldgen
