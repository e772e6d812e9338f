#pragma once

// MARVAL's direction bins. MARVAL embeds the absolute and the agent-relative direction of every
// view and candidate with one of 37 learned embeddings, snapping each to the closest: the 36
// directions of the discretised panorama (12 headings 30 degrees apart x 3 elevations -30, 0,
// +30 degrees) and one more for STOP. navbridge defines "closest" as Matterport3D's discretisation
// (spec/VLN-FORMATS.md §2.5): heading step = round(heading / 30 deg) mod 12, elevation level 0
// below -15 deg, 2 above +15 deg, else 1; bin = 12 * level + step, the view index of that
// direction. Bin 36 is STOP. For relative directions the heading is taken relative to the agent's
// heading (so bin 12 is straight ahead at the horizon) and the elevation relative to its camera
// elevation.

#include <cmath>

namespace navbridge::agent {

constexpr int kDirectionBins = 37;
constexpr int kStopDirectionBin = 36;

/// The bin of a direction (absolute or relative), in 0..35.
inline int directionBin(double heading_rad, double elevation_rad) {
  constexpr double kStep = 3.14159265358979323846 / 6.0;
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  double h = std::fmod(heading_rad, kTwoPi);
  if (h < 0.0) h += kTwoPi;
  const int step = static_cast<int>(std::lround(h / kStep)) % 12;
  const double limit = kStep / 2.0;  // 15 degrees
  const int level = elevation_rad < -limit ? 0 : (elevation_rad > limit ? 2 : 1);
  return 12 * level + step;
}

}  // namespace navbridge::agent
