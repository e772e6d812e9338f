# LoCoBot-like noise for robustness sweeps (docs/robustness.md). Every model named here is on at
# multiplier 1 when the profile is given to `navbridge eval --noise`; `navbridge robustness`
# sweeps one model's multiplier at a time with the others off.
name: locobot
truncate_sigma: 3.0
# PyRobot's LoCoBot ILQR actuation noise (Habitat pyrobot_noisy_controls.py; std = sqrt of its
# covariance constants), per 0.25 m forward step and per 30-degree turn.
actuation:
  step_m: 0.25
  turn_step_deg: 30
  along_m: {mean: 0.014, sigma: 0.077}
  across_m: {mean: 0.009, sigma: 0.071}
  yaw_deg: {mean: 0.458, sigma: 3.61}        # 0.008 / 0.063 rad
  turn_yaw_deg: {mean: 1.318, sigma: 6.30}   # 0.023 / 0.110 rad
# Wheel slip (physics only): relative error of the achieved wheel velocity, drawn per motion.
# Illustrative magnitude (no calibrated published value): 5 %.
slip:
  linear_sigma: 0.05
  angular_sigma: 0.05
# RobustNav's motion drift: 1.15 degrees per 0.25 m forward step = 4.6 degrees per metre.
drift:
  deg_per_m: 4.6
# Localisation error of the believed pose, drawn after every motion. Illustrative magnitudes of
# a map-based localiser (AMCL-like); no calibrated published value.
localisation:
  position_sigma_m: 0.2
  yaw_sigma_deg: 5.0
# Start pose: uniform within 0.5 m of the start node, yaw error 10 degrees (illustrative).
start:
  radius_m: 0.5
  yaw_sigma_deg: 10.0
