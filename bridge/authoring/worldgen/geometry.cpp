#include "bridge/authoring/worldgen/geometry.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace navbridge::bridge::worldgen {
namespace {

Eigen::Vector2d axisOf(const Box2& b, int k) {
  const double c = std::cos(b.yaw_rad);
  const double s = std::sin(b.yaw_rad);
  return k == 0 ? Eigen::Vector2d(c, s) : Eigen::Vector2d(-s, c);
}

std::array<Eigen::Vector2d, 4> cornersOf(const Box2& b) {
  const Eigen::Vector2d u = axisOf(b, 0) * b.half.x();
  const Eigen::Vector2d v = axisOf(b, 1) * b.half.y();
  return {b.center - u - v, b.center + u - v, b.center + u + v, b.center - u + v};
}

// Distance from a point in box coordinates to the box [-half, half].
double localPointDistance(const Eigen::Vector2d& q, const Eigen::Vector2d& half) {
  const double dx = std::max(std::abs(q.x()) - half.x(), 0.0);
  const double dy = std::max(std::abs(q.y()) - half.y(), 0.0);
  return std::hypot(dx, dy);
}

// Liang-Barsky: whether the segment [a, b] (box coordinates) meets the box [-half, half].
bool localSegmentHits(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      const Eigen::Vector2d& half) {
  double t0 = 0.0;
  double t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  for (int k = 0; k < 2; ++k) {
    const double lo = -half[k];
    const double hi = half[k];
    if (d[k] == 0.0) {
      if (a[k] < lo || a[k] > hi) return false;
      continue;
    }
    double ta = (lo - a[k]) / d[k];
    double tb = (hi - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

Box2 Box2::fromAligned(const Eigen::AlignedBox2d& box) {
  Box2 b;
  b.center = box.center();
  b.half = box.sizes() / 2.0;
  return b;
}

Eigen::Vector2d Box2::toLocal(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d d = p - center;
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
}

Box2 Box2::inflated(double margin) const {
  Box2 b = *this;
  b.half += Eigen::Vector2d::Constant(margin);
  return b;
}

Eigen::AlignedBox2d Box2::bounds() const {
  Eigen::AlignedBox2d out;
  for (const auto& c : cornersOf(*this)) out.extend(c);
  return out;
}

double pointBoxDistance(const Eigen::Vector2d& p, const Box2& box) {
  return localPointDistance(box.toLocal(p), box.half);
}

double pointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                            const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(d) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * d - p).norm();
}

double segmentBoxDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Box2& box) {
  const Eigen::Vector2d la = box.toLocal(a);
  const Eigen::Vector2d lb = box.toLocal(b);
  if (localSegmentHits(la, lb, box.half)) return 0.0;
  // Between a segment and a convex polygon that it misses, the nearest points include an end of
  // the segment or a corner of the polygon.
  double best = std::min(localPointDistance(la, box.half), localPointDistance(lb, box.half));
  const Eigen::Vector2d h = box.half;
  const std::array<Eigen::Vector2d, 4> corners = {
      Eigen::Vector2d(-h.x(), -h.y()), Eigen::Vector2d(h.x(), -h.y()),
      Eigen::Vector2d(h.x(), h.y()), Eigen::Vector2d(-h.x(), h.y())};
  for (const auto& c : corners) best = std::min(best, pointSegmentDistance(c, la, lb));
  return best;
}

bool boxesOverlap(const Box2& a, const Box2& b) {
  const auto ca = cornersOf(a);
  const auto cb = cornersOf(b);
  for (const Box2* box : {&a, &b}) {
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d axis = axisOf(*box, k);
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (const auto& c : ca) {
        amin = std::min(amin, axis.dot(c));
        amax = std::max(amax, axis.dot(c));
      }
      for (const auto& c : cb) {
        bmin = std::min(bmin, axis.dot(c));
        bmax = std::max(bmax, axis.dot(c));
      }
      if (amax < bmin || bmax < amin) return false;
    }
  }
  return true;
}

}  // namespace navbridge::bridge::worldgen
