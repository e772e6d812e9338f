// Floor plans (bridge/authoring/worldgen/floor_plan.h) over many seeds: rooms tile the
// footprint within the side limits, doorways join rooms that share enough wall and always close
// a loop, and a two-storey plan stacks a hallway with a straight staircase under an opening.

#include "bridge/authoring/worldgen/floor_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

namespace navbridge::bridge::worldgen {
namespace {

constexpr double kEps = 1e-9;

// The first plan the generator accepts for `seed` (attempts that give none are retried with the
// same generator, as the world generator does).
House planFor(const HouseOptions& options, std::uint64_t seed, int* attempts = nullptr) {
  Rng rng(seed);
  for (int k = 1; k <= 500; ++k) {
    if (auto h = generateFloorPlan(options, rng)) {
      if (attempts) *attempts = k;
      return *h;
    }
  }
  ADD_FAILURE() << "no plan in 500 attempts for seed " << seed;
  return {};
}

double overlapArea(const Eigen::AlignedBox2d& a, const Eigen::AlignedBox2d& b) {
  const Eigen::AlignedBox2d i = a.intersection(b);
  return i.isEmpty() ? 0.0 : i.volume();
}

int findRoot(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)];
  return x;
}

class FloorPlans : public ::testing::TestWithParam<int> {
 protected:
  std::vector<House> plans() const {
    std::vector<House> out;
    HouseOptions o;
    o.floors = GetParam();
    o.min_rooms = 5;
    o.max_rooms = 12;
    for (std::uint64_t seed = 1; seed <= 12; ++seed) out.push_back(planFor(o, seed));
    return out;
  }
};

INSTANTIATE_TEST_SUITE_P(Storeys, FloorPlans, ::testing::Values(1, 2));

TEST_P(FloorPlans, RoomsTileTheFootprintWithinTheSideLimits) {
  for (const House& h : plans()) {
    ASSERT_EQ(static_cast<int>(h.levels.size()), GetParam());
    EXPECT_GE(h.rooms.size(), 5u);
    EXPECT_LE(h.rooms.size(), 12u);
    EXPECT_TRUE(h.objects.empty());
    std::set<std::string> ids;
    std::vector<double> area(h.levels.size(), 0.0);
    for (std::size_t i = 0; i < h.rooms.size(); ++i) {
      const PlanRoom& r = h.rooms[i];
      EXPECT_TRUE(ids.insert(r.id).second) << r.id;
      EXPECT_EQ(r.id, "r" + std::to_string(i));
      EXPECT_TRUE(h.footprint.contains(r.box)) << r.id;
      EXPECT_TRUE(r.box.contains(r.interior)) << r.id;
      for (int k = 0; k < 2; ++k) {
        EXPECT_GE(r.box.sizes()[k], 2.7 - kEps) << r.id;
        EXPECT_LE(r.box.sizes()[k], 6.0 + kEps) << r.id;
        EXPECT_GE(r.interior.sizes()[k], 2.5 - kEps) << r.id;
      }
      area[static_cast<std::size_t>(r.floor)] += r.box.volume();
      for (std::size_t j = i + 1; j < h.rooms.size(); ++j) {
        if (h.rooms[j].floor == r.floor) {
          EXPECT_LT(overlapArea(r.box, h.rooms[j].box), 1e-9) << r.id << " " << h.rooms[j].id;
        }
      }
    }
    for (double a : area) EXPECT_NEAR(a, h.footprint.volume(), 1e-6);
    // Walls 10-20 cm, storeys 2.6-3.0 m, one above the other.
    EXPECT_GE(h.interior_wall_m, 0.1 - kEps);
    EXPECT_LE(h.exterior_wall_m, 0.2 + kEps);
    for (std::size_t f = 1; f < h.levels.size(); ++f) {
      EXPECT_GT(h.levels[f].floor_z, h.levels[f - 1].floor_z + h.levels[f - 1].wall_height);
    }
  }
}

TEST_P(FloorPlans, DoorwaysJoinNeighboursAndCloseALoop) {
  for (const House& h : plans()) {
    std::vector<int> parent(h.rooms.size());
    std::iota(parent.begin(), parent.end(), 0);
    for (const Door& d : h.doors) {
      const PlanRoom& a = h.rooms[static_cast<std::size_t>(d.room_a)];
      const PlanRoom& b = h.rooms[static_cast<std::size_t>(d.room_b)];
      EXPECT_EQ(a.floor, d.floor);
      EXPECT_EQ(b.floor, d.floor);
      EXPECT_GE(d.width_m, 0.8 - kEps);
      EXPECT_LE(d.width_m, 1.1 + kEps);
      // On the wall the two rooms share, with 35 cm of wall left at each side of the opening.
      const int n = d.normal_axis;  // the wall's normal axis
      const int t = 1 - n;          // along the wall
      const bool a_below = std::abs(a.box.max()[n] - b.box.min()[n]) < kEps;
      EXPECT_TRUE(a_below || std::abs(a.box.min()[n] - b.box.max()[n]) < kEps);
      EXPECT_NEAR(d.center[n], a_below ? a.box.max()[n] : a.box.min()[n], kEps);
      const double lo = std::max(a.box.min()[t], b.box.min()[t]);
      const double hi = std::min(a.box.max()[t], b.box.max()[t]);
      EXPECT_GE(hi - lo, 1.8 - kEps);
      EXPECT_GE(d.center[t] - d.width_m / 2, lo + 0.35 - kEps);
      EXPECT_LE(d.center[t] + d.width_m / 2, hi - 0.35 + kEps);
      parent[static_cast<std::size_t>(findRoot(parent, d.room_a))] = findRoot(parent, d.room_b);
    }
    if (h.stairs) {
      parent[static_cast<std::size_t>(findRoot(parent, h.stairs->room_lower))] =
          findRoot(parent, h.stairs->room_upper);
    }
    const int root = findRoot(parent, 0);
    for (std::size_t r = 0; r < h.rooms.size(); ++r) {
      EXPECT_EQ(findRoot(parent, static_cast<int>(r)), root) << h.rooms[r].id << " unreachable";
    }
    // Connected with at least as many links as rooms: there is a loop.
    EXPECT_GE(h.doors.size() + (h.stairs ? 1 : 0), h.rooms.size());
    // Doorways keep the space in front of them free.
    EXPECT_GE(h.keep_out.size(), h.doors.size());
  }
}

TEST_P(FloorPlans, TwoStoreysShareAHallwayWithAStraightStaircase) {
  for (const House& h : plans()) {
    if (GetParam() == 1) {
      EXPECT_FALSE(h.stairs.has_value());
      EXPECT_TRUE(h.openings.empty());
      continue;
    }
    ASSERT_TRUE(h.stairs.has_value());
    const Staircase& s = *h.stairs;
    const PlanRoom& lower = h.rooms[static_cast<std::size_t>(s.room_lower)];
    const PlanRoom& upper = h.rooms[static_cast<std::size_t>(s.room_upper)];
    EXPECT_EQ(lower.type, RoomType::kHallway);
    EXPECT_EQ(upper.type, RoomType::kHallway);
    EXPECT_EQ(lower.floor, 0);
    EXPECT_EQ(upper.floor, 1);
    EXPECT_TRUE(lower.box.isApprox(upper.box));
    EXPECT_GE(std::max(lower.box.sizes().x(), lower.box.sizes().y()), 5.7 - kEps);
    EXPECT_LE(s.rise_m, 0.18 + kEps);
    EXPECT_GE(s.run_m, 0.27 - kEps);
    EXPECT_GE(s.width_m, 0.95 - kEps);
    EXPECT_NEAR(s.risers * s.rise_m, h.levels[1].floor_z - h.levels[0].floor_z, 1e-9);
    EXPECT_NEAR(s.direction.norm(), 1.0, kEps);
    EXPECT_TRUE(s.direction.x() == 0.0 || s.direction.y() == 0.0);
    // The flight lies in the hallway, under an opening of the upper slab, with railings and
    // one step box a tread.
    EXPECT_TRUE(lower.interior.contains(s.footprint));
    ASSERT_EQ(h.openings.size(), 1u);
    EXPECT_EQ(h.openings[0].first, 1);
    EXPECT_TRUE(h.openings[0].second.isApprox(s.footprint));
    int steps = 0, railings = 0;
    for (const StructureBox& b : h.structure) {
      steps += b.kind == StructureKind::kStairs;
      railings += b.kind == StructureKind::kRailing;
    }
    EXPECT_EQ(steps, s.risers - 1);
    EXPECT_GT(railings, 0);
  }
}

TEST(FloorPlan, TheSameGeneratorStateGivesTheSamePlan) {
  HouseOptions o;
  o.floors = 2;
  int attempts_a = 0, attempts_b = 0;
  const House a = planFor(o, 77, &attempts_a);
  const House b = planFor(o, 77, &attempts_b);
  EXPECT_EQ(attempts_a, attempts_b);
  ASSERT_EQ(a.rooms.size(), b.rooms.size());
  for (std::size_t i = 0; i < a.rooms.size(); ++i) {
    EXPECT_TRUE(a.rooms[i].box.isApprox(b.rooms[i].box));
    EXPECT_EQ(a.rooms[i].type, b.rooms[i].type);
  }
  ASSERT_EQ(a.doors.size(), b.doors.size());
  for (std::size_t i = 0; i < a.doors.size(); ++i) EXPECT_EQ(a.doors[i].center, b.doors[i].center);
  EXPECT_EQ(a.structure.size(), b.structure.size());
  // Another seed, another house.
  const House c = planFor(o, 78);
  EXPECT_FALSE(c.rooms.size() == a.rooms.size() && c.footprint.isApprox(a.footprint));
}

TEST(FloorPlan, TheRoomCountFollowsTheOptions) {
  for (int n : {5, 9, 14}) {
    HouseOptions o;
    o.min_rooms = n;
    o.max_rooms = n;
    o.floors = n >= 9 ? 2 : 1;
    EXPECT_EQ(static_cast<int>(planFor(o, 5).rooms.size()), n);
  }
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
