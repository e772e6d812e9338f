#pragma once

// Angle conventions shared by every part of navbridge.
//
// World frame W: x, y, z in metres, z up (Matterport3D). A heading is measured in the x-y plane
// from +y, increasing clockwise seen from above (towards +x): heading 0 faces +y, heading pi/2
// faces +x. The unit direction of heading h is (sin h, cos h, 0). Elevation is the angle above
// the x-y plane, positive up. These are Matterport3D's conventions (spec/VLN-FORMATS.md §1.3).

#include <cmath>

namespace navbridge {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

/// Degrees to radians.
constexpr double degToRad(double deg) { return deg * kPi / 180.0; }
/// Radians to degrees.
constexpr double radToDeg(double rad) { return rad * 180.0 / kPi; }

/// Wraps an angle into [0, 2*pi) the way MatterSim does: fmod, then add 2*pi while negative.
inline double wrapTwoPi(double rad) {
  double h = std::fmod(rad, kTwoPi);
  while (h < 0.0) h += kTwoPi;
  // fmod of a tiny negative number plus 2*pi can round to exactly 2*pi.
  if (h >= kTwoPi) h -= kTwoPi;
  return h;
}

/// Wraps an angle into (-pi, pi].
inline double wrapPi(double rad) {
  double a = std::fmod(rad + kPi, kTwoPi);
  if (a <= 0.0) a += kTwoPi;
  return a - kPi;
}

/// Heading (Matterport3D convention, in [0, 2*pi)) of the horizontal vector (dx, dy).
/// Returns 0 for the zero vector.
inline double headingOf(double dx, double dy) {
  if (dx == 0.0 && dy == 0.0) return 0.0;
  return wrapTwoPi(kPi / 2.0 - std::atan2(dy, dx));
}

/// Elevation of the vector (dx, dy, dz) above the x-y plane, in [-pi/2, pi/2].
inline double elevationOf(double dx, double dy, double dz) {
  return std::atan2(dz, std::hypot(dx, dy));
}

}  // namespace navbridge
