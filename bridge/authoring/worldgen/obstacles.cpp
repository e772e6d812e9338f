#include "bridge/authoring/worldgen/obstacles.h"

#include <algorithm>
#include <limits>

namespace navbridge::bridge::worldgen {
namespace {

constexpr double kFar = 1e9;

Box2 footprintOf(const Eigen::AlignedBox3d& b) {
  return Box2::fromAligned(Eigen::AlignedBox2d(b.min().head<2>(), b.max().head<2>()));
}

}  // namespace

ObstacleMap::ObstacleMap(const House& house) {
  for (const StructureBox& s : house.structure) {
    const double floor_z = house.levels[static_cast<std::size_t>(s.floor)].floor_z;
    const double top = s.box.max().z() - floor_z;
    const double lo = s.box.min().z(), hi = s.box.max().z();
    switch (s.kind) {
      case StructureKind::kWall:
        obstacles_.push_back({footprintOf(s.box), ObstacleKind::kWall, s.floor, top, lo, hi});
        break;
      case StructureKind::kStairs:
        obstacles_.push_back({footprintOf(s.box), ObstacleKind::kStep, s.floor, top, lo, hi});
        break;
      case StructureKind::kRailing:
        obstacles_.push_back({footprintOf(s.box), ObstacleKind::kRailing, s.floor, top, lo, hi});
        break;
      case StructureKind::kFloor:
      case StructureKind::kCeiling:
      case StructureKind::kDoorFrame:
        break;
    }
  }
  for (const auto& [floor, box] : house.openings) {
    const double z = house.levels[static_cast<std::size_t>(floor)].floor_z;
    obstacles_.push_back({Box2::fromAligned(box), ObstacleKind::kOpening, floor, 0.0, z, z});
  }
  for (const HouseObject& o : house.objects) {
    const double floor_z = house.levels[static_cast<std::size_t>(o.floor)].floor_z;
    const Box2 box{o.info.center.head<2>(), o.info.size.head<2>() / 2.0, o.info.yaw};
    const double lo = o.info.center.z() - o.info.size.z() / 2.0;
    const double hi = o.info.center.z() + o.info.size.z() / 2.0;
    obstacles_.push_back({box, ObstacleKind::kObject, o.floor, hi - floor_z, lo, hi});
  }
  if (house.stairs) {
    stairs_ = house.stairs;
    stairs_z0_ = house.levels[0].floor_z;
  }
}

std::pair<double, double> ObstacleMap::levelSpan(double z_lo, double z_hi) const {
  constexpr double kUnbounded = 1e9;
  if (!stairs_) return {kUnbounded, -kUnbounded};
  const Staircase& st = *stairs_;
  // The body stands on tread k (0: the lower floor, risers: the upper floor) at height
  // z0 + k * rise and is level with [z_lo, z_hi] iff that height is in (z_lo - H, z_hi).
  int k_min = -1, k_max = -1;
  for (int k = 0; k <= st.risers; ++k) {
    const double f = stairs_z0_ + k * st.rise_m;
    if (f > z_lo - kBodyHeightM && f < z_hi) {
      if (k_min < 0) k_min = k;
      k_max = k;
    }
  }
  if (k_min < 0) return {kUnbounded, -kUnbounded};
  const double s0 = k_min == 0 ? -kUnbounded : (k_min - 1) * st.run_m;
  const double s1 = k_max >= st.risers ? kUnbounded : k_max * st.run_m;
  return {s0, s1};
}

double ObstacleMap::clearance(const Eigen::Vector2d& p, int floor) const {
  double best = kFar;
  for (const Obstacle& o : obstacles_) {
    if (o.floor == floor) best = std::min(best, pointBoxDistance(p, o.box));
  }
  return best;
}

double ObstacleMap::segmentClearance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                     int floor) const {
  double best = kFar;
  for (const Obstacle& o : obstacles_) {
    if (o.floor != floor) continue;
    best = std::min(best, segmentBoxDistance(a, b, o.box));
    if (best == 0.0) break;
  }
  return best;
}

double ObstacleMap::stairSegmentClearance(const Eigen::Vector2d& a,
                                          const Eigen::Vector2d& b) const {
  double best = kFar;
  if (!stairs_) return best;
  const Staircase& st = *stairs_;
  const double sa = (a - st.axis_start).dot(st.direction);
  const double sb = (b - st.axis_start).dot(st.direction);
  for (const Obstacle& o : obstacles_) {
    if (o.floor > 1 || o.kind == ObstacleKind::kStep || o.kind == ObstacleKind::kOpening) {
      continue;
    }
    // Clip the segment to the part of the flight level with the obstacle.
    const auto [s0, s1] = levelSpan(o.z_min, o.z_max);
    if (s0 > s1) continue;
    double t0 = 0.0, t1 = 1.0;
    if (sa != sb) {
      t0 = (s0 - sa) / (sb - sa);
      t1 = (s1 - sa) / (sb - sa);
      if (t0 > t1) std::swap(t0, t1);
      t0 = std::max(t0, 0.0);
      t1 = std::min(t1, 1.0);
      if (t0 > t1) continue;
    } else if (sa < s0 || sa > s1) {
      continue;
    }
    best = std::min(best, segmentBoxDistance(a + t0 * (b - a), a + t1 * (b - a), o.box));
  }
  return best;
}

bool ObstacleMap::lineOfSight(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int floor,
                              double eye_m) const {
  for (const Obstacle& o : obstacles_) {
    if (o.floor == floor && o.top_m > eye_m && segmentBoxDistance(a, b, o.box) == 0.0) {
      return false;
    }
  }
  return true;
}

}  // namespace navbridge::bridge::worldgen
