# The RxR-Habitat challenge agent (VLN-CE rxr_vlnce_english_task.yaml), LoCoBot-sized.
#  - radius 0.18 m, height 0.88 m: SIMULATOR.AGENT_0 in rxr_vlnce_english_task.yaml.
#  - camera 0.88 m: the RxR-Habitat task mounts its RGB-D sensors at the agent's height (as we
#    read that config; not re-checked against the file when this was written).
#  - step height 0.2 m, slope 45 degrees: the habitat-sim NavMeshSettings defaults.
#  - turn 30 degrees, forward 0.25 m: the RxR-Habitat task's TURN_ANGLE and FORWARD_STEP_SIZE
#    (low-level agents, docs/eval.md).
#  - mass, velocities and accelerations: navbridge choices (the task teleports in 0.25 m / 30
#    degree steps), the same as vlnce.yaml.
name: rxr_habitat
radius_m: 0.18
height_m: 0.88
mass_kg: 20.0
max_step_height_m: 0.2
max_slope_deg: 45.0
max_linear_velocity_m_per_s: 1.0
max_angular_velocity_deg_per_s: 90.0
max_linear_acceleration_m_per_s2: 1.0
max_angular_acceleration_deg_per_s2: 180.0
drive: differential
camera_height_m: 0.88
forward_step_m: 0.25
turn_angle_deg: 30.0
