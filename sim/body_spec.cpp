#include "sim/body_spec.h"

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <set>
#include <sstream>

#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/yaml_config.h"

namespace navbridge::sim {
namespace {

// The numeric keys of the YAML format: the member they fill and the factor from file units to
// the struct's units (degrees to radians for angles).
struct NumberKey {
  const char* key;
  double BodySpec::*member;
  double to_si;
};

const std::array<NumberKey, 10>& numberKeys() {
  static const std::array<NumberKey, 10> keys = {{
      {"radius_m", &BodySpec::radius_m, 1.0},
      {"height_m", &BodySpec::height_m, 1.0},
      {"mass_kg", &BodySpec::mass_kg, 1.0},
      {"max_step_height_m", &BodySpec::max_step_height_m, 1.0},
      {"max_slope_deg", &BodySpec::max_slope_rad, degToRad(1.0)},
      {"max_linear_velocity_m_per_s", &BodySpec::max_linear_velocity_mps, 1.0},
      {"max_angular_velocity_deg_per_s", &BodySpec::max_angular_velocity_radps, degToRad(1.0)},
      {"max_linear_acceleration_m_per_s2", &BodySpec::max_linear_acceleration_mps2, 1.0},
      {"max_angular_acceleration_deg_per_s2", &BodySpec::max_angular_acceleration_radps2,
       degToRad(1.0)},
      {"camera_height_m", &BodySpec::camera_height_m, 1.0},
  }};
  return keys;
}

// The discrete moves of low-level agents (VLN-CE): optional, VLN-CE's defaults otherwise.
const std::array<NumberKey, 2>& optionalNumberKeys() {
  static const std::array<NumberKey, 2> keys = {{
      {"forward_step_m", &BodySpec::forward_step_m, 1.0},
      {"turn_angle_deg", &BodySpec::turn_angle_rad, degToRad(1.0)},
  }};
  return keys;
}

std::string acceptedKeys() {
  std::string out = "name";
  for (const NumberKey& k : numberKeys()) out += std::string(", ") + k.key;
  out += ", drive";
  for (const NumberKey& k : optionalNumberKeys()) out += std::string(", ") + k.key;
  return out;
}

std::string numberText(double value) {
  std::ostringstream ss;
  ss.precision(15);
  ss << value;
  return ss.str();
}

[[noreturn]] void outOfRange(const std::string& source, const char* key, const char* expected,
                             double file_value) {
  throw InputError(source, key,
                   std::string("expected ") + expected + ", got " + numberText(file_value));
}

// Physical upper bounds, in file units (docs/formats.md, "Robot files"). Bodies beyond them are
// typos or hostile files; they would make collision grids and physics run without bound.
constexpr double kMaxRadiusM = 2.0;
constexpr double kMaxHeightM = 3.0;
constexpr double kMaxMassKg = 2000.0;
constexpr double kMaxStepHeightM = 1.0;
constexpr double kMaxLinearVelocityMps = 10.0;
constexpr double kMaxAngularVelocityDegps = 1000.0;
constexpr double kMaxLinearAccelerationMps2 = 50.0;
constexpr double kMaxAngularAccelerationDegps2 = 10000.0;

void atMost(const std::string& source, const char* key, double max, const char* unit,
            double file_value) {
  if (file_value <= max) return;
  throw InputError(
      source, key,
      "expected at most " + numberText(max) + " " + unit + ", got " + numberText(file_value));
}

}  // namespace

const char* driveTypeName(DriveType drive) {
  return drive == DriveType::kHolonomic ? "holonomic" : "differential";
}

void validateBodySpec(const BodySpec& s, const std::string& source) {
  const double to_deg = radToDeg(1.0);
  auto finite_positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (s.name.empty()) throw InputError(source, "name", "expected a non-empty name");
  requireUtf8(s.name, source, "name");
  if (!finite_positive(s.radius_m)) {
    outOfRange(source, "radius_m", "a positive number of metres", s.radius_m);
  }
  atMost(source, "radius_m", kMaxRadiusM, "metres", s.radius_m);
  if (!finite_positive(s.height_m)) {
    outOfRange(source, "height_m", "a positive number of metres", s.height_m);
  }
  atMost(source, "height_m", kMaxHeightM, "metres", s.height_m);
  if (!finite_positive(s.mass_kg)) {
    outOfRange(source, "mass_kg", "a positive number of kilograms", s.mass_kg);
  }
  atMost(source, "mass_kg", kMaxMassKg, "kilograms", s.mass_kg);
  if (!std::isfinite(s.max_step_height_m) || s.max_step_height_m < 0.0 ||
      s.max_step_height_m >= s.height_m) {
    outOfRange(source, "max_step_height_m",
               ("metres in [0, height_m = " + numberText(s.height_m) + ")").c_str(),
               s.max_step_height_m);
  }
  atMost(source, "max_step_height_m", kMaxStepHeightM, "metres", s.max_step_height_m);
  if (!std::isfinite(s.max_slope_rad) || s.max_slope_rad < 0.0 || s.max_slope_rad >= kPi / 2.0) {
    outOfRange(source, "max_slope_deg", "degrees in [0, 90)", s.max_slope_rad * to_deg);
  }
  if (!finite_positive(s.max_linear_velocity_mps)) {
    outOfRange(source, "max_linear_velocity_m_per_s", "a positive number",
               s.max_linear_velocity_mps);
  }
  atMost(source, "max_linear_velocity_m_per_s", kMaxLinearVelocityMps, "m/s",
         s.max_linear_velocity_mps);
  if (!finite_positive(s.max_angular_velocity_radps)) {
    outOfRange(source, "max_angular_velocity_deg_per_s", "a positive number",
               s.max_angular_velocity_radps * to_deg);
  }
  atMost(source, "max_angular_velocity_deg_per_s", kMaxAngularVelocityDegps, "deg/s",
         s.max_angular_velocity_radps * to_deg);
  if (!finite_positive(s.max_linear_acceleration_mps2)) {
    outOfRange(source, "max_linear_acceleration_m_per_s2", "a positive number",
               s.max_linear_acceleration_mps2);
  }
  atMost(source, "max_linear_acceleration_m_per_s2", kMaxLinearAccelerationMps2, "m/s^2",
         s.max_linear_acceleration_mps2);
  if (!finite_positive(s.max_angular_acceleration_radps2)) {
    outOfRange(source, "max_angular_acceleration_deg_per_s2", "a positive number",
               s.max_angular_acceleration_radps2 * to_deg);
  }
  atMost(source, "max_angular_acceleration_deg_per_s2", kMaxAngularAccelerationDegps2, "deg/s^2",
         s.max_angular_acceleration_radps2 * to_deg);
  if (!std::isfinite(s.camera_height_m) || s.camera_height_m <= 0.0 ||
      s.camera_height_m > s.height_m) {
    outOfRange(source, "camera_height_m",
               ("metres in (0, height_m = " + numberText(s.height_m) + "]").c_str(),
               s.camera_height_m);
  }
  if (!finite_positive(s.forward_step_m) || s.forward_step_m > 5.0) {
    outOfRange(source, "forward_step_m", "metres in (0, 5]", s.forward_step_m);
  }
  if (!finite_positive(s.turn_angle_rad) || s.turn_angle_rad > kPi + 1e-12) {
    outOfRange(source, "turn_angle_deg", "degrees in (0, 180]", s.turn_angle_rad * to_deg);
  }
}

BodySpec parseBodySpec(const std::string& yaml_text, const std::string& source) {
  const YAML::Node root = yaml::parseMapping(yaml_text, source, "body-spec keys");
  BodySpec spec;
  std::set<std::string> seen;
  for (const yaml::Entry& entry : yaml::entries(root, source)) {
    const std::string& key = entry.key;
    seen.insert(key);
    if (key == "name") {
      spec.name = yaml::string(entry.value, source, key);
      continue;
    }
    if (key == "drive") {
      const std::string text = yaml::string(entry.value, source, key);
      if (text == "differential") {
        spec.drive = DriveType::kDifferential;
      } else if (text == "holonomic") {
        spec.drive = DriveType::kHolonomic;
      } else {
        throw InputError(source, key, "expected differential or holonomic, got '" + text + "'");
      }
      continue;
    }
    bool known = false;
    for (const NumberKey& k : optionalNumberKeys()) {
      if (key == k.key) {
        spec.*(k.member) = yaml::number(entry.value, source, key) * k.to_si;
        known = true;
      }
    }
    for (const NumberKey& k : numberKeys()) {
      if (known) break;
      if (key == k.key) {
        spec.*(k.member) = yaml::number(entry.value, source, key) * k.to_si;
        known = true;
        break;
      }
    }
    if (!known) {
      throw InputError(source, key, "unknown key; expected one of " + acceptedKeys());
    }
  }
  for (const char* required : {"name", "drive"}) {
    if (seen.count(required) == 0) throw InputError(source, required, "missing field");
  }
  for (const NumberKey& k : numberKeys()) {
    if (seen.count(k.key) == 0) throw InputError(source, k.key, "missing field");
  }
  validateBodySpec(spec, source);
  return spec;
}

BodySpec loadBodySpec(const std::string& path) { return parseBodySpec(readFileText(path), path); }

}  // namespace navbridge::sim
