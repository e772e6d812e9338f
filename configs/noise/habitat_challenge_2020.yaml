# The Habitat Challenge 2020 PointNav actuation noise: PyRobot LoCoBot, Proportional controller,
# noise multiplier 0.5 (configs/challenge_pointnav2020.local.rgbd.yaml; std = sqrt of
# pyrobot_noisy_controls.py's covariance constants). Actuation only.
name: habitat_challenge_2020
truncate_sigma: 3.0
actuation:
  multiplier: 0.5
  step_m: 0.25
  turn_step_deg: 30
  along_m: {mean: 0.017, sigma: 0.084}
  across_m: {mean: 0.042, sigma: 0.152}
  yaw_deg: {mean: 1.776, sigma: 9.22}        # 0.031 / 0.161 rad
  turn_yaw_deg: {mean: 2.464, sigma: 7.45}   # 0.043 / 0.130 rad
