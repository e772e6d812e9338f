#pragma once

// Robot body specifications: the size, mass, mobility limits and camera height of the body that
// executes an agent's motions (configs/robots/*.yaml).
//
// The body is an upright cylinder of radius_m and height_m standing on the floor (body frame B:
// see sim/pose.h). Physics (sim/physics.h) and collision queries (sim/collision.h) both use it.
//
// YAML format (every key required, no others; angles in degrees in the file, radians here):
//
//   name: vlnce
//   radius_m: 0.1
//   height_m: 1.5
//   mass_kg: 20.0
//   max_step_height_m: 0.2
//   max_slope_deg: 45
//   max_linear_velocity_m_per_s: 1.0
//   max_angular_velocity_deg_per_s: 90
//   max_linear_acceleration_m_per_s2: 1.0
//   max_angular_acceleration_deg_per_s2: 180
//   drive: differential        # or holonomic
//   camera_height_m: 1.25
//   forward_step_m: 0.25       # optional: low-level agents' FORWARD (VLN-CE default 0.25)
//   turn_angle_deg: 15         # optional: their TURN_LEFT / TURN_RIGHT (VLN-CE default 15)

#include <string>

#include "sim/core/angles.h"

namespace navbridge::sim {

/// How the body can move: a differential drive goes forward/backward and turns; a holonomic
/// drive can also move sideways.
enum class DriveType { kDifferential, kHolonomic };

/// "differential" or "holonomic".
const char* driveTypeName(DriveType drive);

struct BodySpec {
  std::string name = "default";
  double radius_m = 0.1;  ///< of the body's cylinder, > 0.
  double height_m = 1.5;  ///< from the floor to the top of the body, > 0.
  double mass_kg = 20.0;  ///< > 0.
  /// The highest ledge (step, threshold) the body climbs, in [0, height_m). Geometry lower than
  /// this above the floor under the body never blocks it.
  double max_step_height_m = 0.2;
  /// The steepest floor the body stands on and climbs, in [0, pi/2).
  double max_slope_rad = degToRad(45.0);
  double max_linear_velocity_mps = 1.0;                      ///< horizontal speed limit, > 0.
  double max_angular_velocity_radps = degToRad(90.0);        ///< turn-rate limit, > 0.
  double max_linear_acceleration_mps2 = 1.0;                 ///< > 0.
  double max_angular_acceleration_radps2 = degToRad(180.0);  ///< > 0.
  DriveType drive = DriveType::kDifferential;
  /// Height of the camera's optical centre above the floor, in (0, height_m].
  double camera_height_m = 1.25;
  /// The FORWARD move of low-level agents (agent::ActionSpace::kLowLevel), in (0, 5] m.
  double forward_step_m = 0.25;
  /// Their TURN_LEFT / TURN_RIGHT, in (0, pi].
  double turn_angle_rad = degToRad(15.0);
};

/// Throws InputError(source, key, ...) naming the first field of `spec` that is out of range
/// (keys as in the YAML file, e.g. "radius_m"). `source` names the spec in the message.
void validateBodySpec(const BodySpec& spec, const std::string& source);

/// Parses a body spec from YAML text. Throws InputError naming `source` and the key for a
/// malformed document, a missing, unknown or repeated key, a value of the wrong type or a value
/// out of range ("vlnce.yaml: radius_m: expected a positive number, got -0.1").
BodySpec parseBodySpec(const std::string& yaml_text, const std::string& source);

/// Reads and parses the file at `path`; errors name the file.
BodySpec loadBodySpec(const std::string& path);

}  // namespace navbridge::sim
