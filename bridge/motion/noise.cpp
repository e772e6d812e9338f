#include "bridge/motion/noise.h"

#include <cmath>

#include "sim/core/error.h"
#include "sim/core/rng.h"
#include "sim/core/yaml_config.h"

namespace navbridge::bridge {

const char* const kNoiseModels = "actuation, slip, drift, localisation, start";

bool NoiseConfig::off() const {
  return actuation == 0.0 && slip == 0.0 && drift == 0.0 && localisation == 0.0 && start == 0.0;
}

double& NoiseConfig::multiplier(const std::string& model, const std::string& source) {
  if (model == "actuation") return actuation;
  if (model == "slip") return slip;
  if (model == "drift") return drift;
  if (model == "localisation" || model == "localization") return localisation;
  if (model == "start") return start;
  throw InputError(source, "",
                   "unknown noise model '" + model + "' (accepted: " + kNoiseModels + ")");
}

namespace {

constexpr double kDegToRad = 0.017453292519943295;

// Upper bounds of a profile's values (docs/robustness.md). Larger ones are not noise but
// teleports: they only make poses blow up.
constexpr double kMaxMultiplier = 100.0;
constexpr double kMaxLengthM = 10.0;    // means and sigmas of distances, radii
constexpr double kMaxAngleDeg = 180.0;  // means and sigmas of angles
constexpr double kMaxRelative = 1.0;    // relative (slip) sigmas
constexpr double kMaxTruncateSigma = 10.0;

}  // namespace

NoiseConfig locobotNoise() {
  NoiseConfig c;
  c.name = "locobot";
  c.actuation = c.slip = c.drift = c.localisation = c.start = 1.0;
  c.along_m = {0.014, 0.077};
  c.across_m = {0.009, 0.071};
  c.yaw_rad = {0.458 * kDegToRad, 3.61 * kDegToRad};
  c.turn_yaw_rad = {1.318 * kDegToRad, 6.30 * kDegToRad};
  c.slip_linear_sigma = 0.05;
  c.slip_angular_sigma = 0.05;
  c.drift_rad_per_m = 4.6 * kDegToRad;
  c.localisation_position_sigma_m = 0.2;
  c.localisation_yaw_sigma_rad = 5.0 * kDegToRad;
  c.start_radius_m = 0.5;
  c.start_yaw_sigma_rad = 10.0 * kDegToRad;
  return c;
}

namespace {

// A {mean, sigma} mapping, angles in degrees when `degrees`.
GaussianError gaussian(const YAML::Node& node, const std::string& path, const std::string& key,
                       bool degrees) {
  if (!node.IsMap()) throw InputError(path, key, "expected a mapping with mean and sigma");
  GaussianError g;
  const double scale = degrees ? kDegToRad : 1.0;
  const double max = degrees ? kMaxAngleDeg : kMaxLengthM;
  for (const yaml::Entry& e : yaml::entries(node, path, key)) {
    const std::string& k = e.key;
    const std::string& field = e.field;
    if (k == "mean") {
      g.mean = yaml::number(e.value, path, field, -max, max) * scale;
    } else if (k == "sigma") {
      g.sigma = yaml::number(e.value, path, field, 0.0, max) * scale;
    } else {
      throw InputError(path, field, "unknown key (accepted: mean, sigma)");
    }
  }
  return g;
}

}  // namespace

NoiseConfig loadNoiseConfig(const std::string& path) {
  const YAML::Node root = yaml::loadMapping(path, "noise profile");
  NoiseConfig c;
  // A profile gives magnitudes; every model it names is on at multiplier 1, unless it says
  // otherwise.
  auto section = [&](const YAML::Node& node, const std::string& key, auto&& handle) {
    for (const yaml::Entry& e : yaml::entries(node, path, key)) handle(e.key, e.value);
  };
  for (const yaml::Entry& entry : yaml::entries(root, path)) {
    const std::string& key = entry.key;
    const YAML::Node& v = entry.value;
    if (key == "name") {
      c.name = yaml::string(v, path, key);
    } else if (key == "truncate_sigma") {
      c.truncate_sigma = yaml::number(v, path, key, 0.1, kMaxTruncateSigma);
    } else if (key == "actuation") {
      c.actuation = 1.0;
      section(v, key, [&](const std::string& k, const YAML::Node& x) {
        const std::string f = key + "." + k;
        if (k == "multiplier")
          c.actuation = yaml::number(x, path, f, 0.0, kMaxMultiplier);
        else if (k == "step_m")
          c.step_m = yaml::number(x, path, f, 0.01, kMaxLengthM);
        else if (k == "turn_step_deg")
          c.turn_step_rad = yaml::number(x, path, f, 0.1, 360.0) * kDegToRad;
        else if (k == "along_m")
          c.along_m = gaussian(x, path, f, false);
        else if (k == "across_m")
          c.across_m = gaussian(x, path, f, false);
        else if (k == "yaw_deg")
          c.yaw_rad = gaussian(x, path, f, true);
        else if (k == "turn_yaw_deg")
          c.turn_yaw_rad = gaussian(x, path, f, true);
        else
          throw InputError(path, f,
                           "unknown key (accepted: multiplier, step_m, turn_step_deg, along_m, "
                           "across_m, yaw_deg, turn_yaw_deg)");
      });
    } else if (key == "slip") {
      c.slip = 1.0;
      section(v, key, [&](const std::string& k, const YAML::Node& x) {
        const std::string f = key + "." + k;
        if (k == "multiplier")
          c.slip = yaml::number(x, path, f, 0.0, kMaxMultiplier);
        else if (k == "linear_sigma")
          c.slip_linear_sigma = yaml::number(x, path, f, 0.0, kMaxRelative);
        else if (k == "angular_sigma")
          c.slip_angular_sigma = yaml::number(x, path, f, 0.0, kMaxRelative);
        else
          throw InputError(path, f,
                           "unknown key (accepted: multiplier, linear_sigma, angular_sigma)");
      });
    } else if (key == "drift") {
      c.drift = 1.0;
      section(v, key, [&](const std::string& k, const YAML::Node& x) {
        const std::string f = key + "." + k;
        if (k == "multiplier")
          c.drift = yaml::number(x, path, f, 0.0, kMaxMultiplier);
        else if (k == "deg_per_m")
          c.drift_rad_per_m = yaml::number(x, path, f, 0.0, kMaxAngleDeg) * kDegToRad;
        else
          throw InputError(path, f, "unknown key (accepted: multiplier, deg_per_m)");
      });
    } else if (key == "localisation") {
      c.localisation = 1.0;
      section(v, key, [&](const std::string& k, const YAML::Node& x) {
        const std::string f = key + "." + k;
        if (k == "multiplier")
          c.localisation = yaml::number(x, path, f, 0.0, kMaxMultiplier);
        else if (k == "position_sigma_m")
          c.localisation_position_sigma_m = yaml::number(x, path, f, 0.0, kMaxLengthM);
        else if (k == "yaw_sigma_deg")
          c.localisation_yaw_sigma_rad = yaml::number(x, path, f, 0.0, kMaxAngleDeg) * kDegToRad;
        else if (k == "agent_sees_belief")
          c.localisation_agent_sees_belief = yaml::boolean(x, path, f);
        else
          throw InputError(path, f,
                           "unknown key (accepted: multiplier, position_sigma_m, yaw_sigma_deg, "
                           "agent_sees_belief)");
      });
    } else if (key == "start") {
      c.start = 1.0;
      section(v, key, [&](const std::string& k, const YAML::Node& x) {
        const std::string f = key + "." + k;
        if (k == "multiplier")
          c.start = yaml::number(x, path, f, 0.0, kMaxMultiplier);
        else if (k == "radius_m")
          c.start_radius_m = yaml::number(x, path, f, 0.0, kMaxLengthM);
        else if (k == "yaw_sigma_deg")
          c.start_yaw_sigma_rad = yaml::number(x, path, f, 0.0, kMaxAngleDeg) * kDegToRad;
        else
          throw InputError(path, f, "unknown key (accepted: multiplier, radius_m, yaw_sigma_deg)");
      });
    } else {
      throw InputError(path, key,
                       "unknown key (accepted: name, truncate_sigma, actuation, slip, drift, "
                       "localisation, start)");
    }
  }
  return c;
}

std::mt19937_64 noiseGenerator(std::uint64_t episode_seed) {
  return std::mt19937_64(episode_seed ^ 0x6E6F6973655F7631ull);  // "noise_v1"
}

double truncatedGaussian(std::mt19937_64& rng, double mean, double sigma, double truncate_sigma) {
  if (sigma <= 0.0) return mean;
  random::Normal n;
  for (int i = 0; i < 1000; ++i) {
    const double z = n(rng);
    if (std::abs(z) <= truncate_sigma) return mean + sigma * z;
  }
  return mean;
}

MotionError motionError(const NoiseConfig& noise, std::mt19937_64& rng, double length_m,
                        double turn_rad, double turn_sign, double drift_sign) {
  MotionError e;
  const double a = noise.actuation;
  if (a > 0.0) {
    // n independent per-step errors add up: mean * n, sigma * sqrt(n).
    const double n = length_m / noise.step_m;
    const double sn = std::sqrt(n);
    const double t = noise.truncate_sigma;
    if (n > 0.0) {
      e.along_m = a * truncatedGaussian(rng, noise.along_m.mean * n, noise.along_m.sigma * sn, t);
      e.across_m =
          a * truncatedGaussian(rng, noise.across_m.mean * n, noise.across_m.sigma * sn, t);
      e.yaw_rad = a * truncatedGaussian(rng, noise.yaw_rad.mean * n, noise.yaw_rad.sigma * sn, t);
    }
    const double m = turn_rad / noise.turn_step_rad;
    if (m > 0.0) {
      // The sign follows the turn: an overshoot on average.
      e.yaw_rad += turn_sign * a *
                   truncatedGaussian(rng, noise.turn_yaw_rad.mean * m,
                                     noise.turn_yaw_rad.sigma * std::sqrt(m), t);
    }
  }
  if (noise.drift > 0.0 && noise.drift_rad_per_m > 0.0) {
    const double k = drift_sign * noise.drift * noise.drift_rad_per_m;
    e.yaw_rad += k * length_m;
    e.across_m += 0.5 * k * length_m * length_m;
  }
  return e;
}

}  // namespace navbridge::bridge
