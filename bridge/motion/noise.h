#pragma once

// Noise models of the embodied bridge: actuation (PyRobot LoCoBot), wheel slip, drift
// (RobustNav), localisation and start pose; what each does and its sources: docs/robustness.md.
// Every model has a magnitude multiplier; with every multiplier 0 no draw is made and a run is
// exactly the noise-free run. Draws come only from the episode seed (noiseGenerator). Teleport
// mode has no body and ignores noise. Lengths in metres, angles in radians.

#include <cstdint>
#include <random>
#include <string>

namespace navbridge::bridge {

/// A truncated Gaussian error: mean and sigma in the model's unit, cut at truncate_sigma sigmas.
struct GaussianError {
  double mean = 0.0;
  double sigma = 0.0;
};

struct NoiseConfig {
  std::string name = "none";
  double truncate_sigma = 3.0;
  // actuation (PyRobot LoCoBot "ILQR" by default, per 0.25 m forward step and per 30° turn)
  double actuation = 0.0;  ///< multiplier.
  double step_m = 0.25;
  double turn_step_rad = 0.5235987755982988;  ///< 30°.
  GaussianError along_m;                      ///< per step, along the direction of travel.
  GaussianError across_m;                     ///< per step, to the right of it.
  GaussianError yaw_rad;                      ///< per step of forward motion.
  GaussianError turn_yaw_rad;                 ///< per turn step.
  // slip (physics only)
  double slip = 0.0;                ///< multiplier.
  double slip_linear_sigma = 0.0;   ///< relative error of the achieved linear velocity.
  double slip_angular_sigma = 0.0;  ///< relative error of the achieved angular velocity.
  // drift
  double drift = 0.0;  ///< multiplier.
  double drift_rad_per_m = 0.0;
  // localisation
  double localisation = 0.0;                   ///< multiplier.
  double localisation_position_sigma_m = 0.0;  ///< per axis (x, y).
  double localisation_yaw_sigma_rad = 0.0;
  /// The agent is told the believed pose after each action (ActionFeedback::believed, the
  /// cmd: protocol's last.believed) besides the true one; off by default. Not a noise model:
  /// it sends a pose, draws nothing and is not part of off().
  bool localisation_agent_sees_belief = false;
  // start pose
  double start = 0.0;  ///< multiplier.
  double start_radius_m = 0.0;
  double start_yaw_sigma_rad = 0.0;

  /// True when every multiplier (or magnitude) is zero.
  bool off() const;
  /// The multiplier of a model by name (actuation, slip, drift, localisation, start); throws
  /// InputError naming `source` for another name.
  double& multiplier(const std::string& model, const std::string& source);
};

/// The LoCoBot-like profile with every model on at multiplier 1: the values of
/// configs/noise/locobot.yaml (a test keeps them equal).
NoiseConfig locobotNoise();

/// The model names, for --help and errors.
extern const char* const kNoiseModels;

/// Loads a noise profile (configs/noise/*.yaml) strictly: unknown keys and bad values are
/// InputErrors naming the file and key.
NoiseConfig loadNoiseConfig(const std::string& path);

/// The generator of an episode's noise draws (independent of its other random streams).
std::mt19937_64 noiseGenerator(std::uint64_t episode_seed);

/// A draw of N(mean, sigma) cut at +-truncate_sigma sigmas (by rejection; the mean is returned
/// when sigma is 0, without a draw).
double truncatedGaussian(std::mt19937_64& rng, double mean, double sigma, double truncate_sigma);

/// An executed motion's error in the frame of its last direction of travel.
struct MotionError {
  double along_m = 0.0;
  double across_m = 0.0;  ///< to the right.
  double yaw_rad = 0.0;   ///< clockwise.
};

/// The actuation and drift error of a motion of `length_m` that turned by `turn_rad` in all
/// (absolute) with net direction `turn_sign` (+1 clockwise, -1), with the episode's drift sign
/// (+1 or -1). Zero, without draws, when actuation and drift are off.
MotionError motionError(const NoiseConfig& noise, std::mt19937_64& rng, double length_m,
                        double turn_rad, double turn_sign, double drift_sign);

}  // namespace navbridge::bridge
