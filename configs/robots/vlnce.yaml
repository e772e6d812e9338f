# The VLN-CE agent (Krantz et al., ECCV 2020; R2R-CE): the Habitat-Lab default agent.
#  - radius 0.1 m, height 1.5 m: habitat-lab habitat/config/default.py SIMULATOR.AGENT_0.RADIUS /
#    HEIGHT, as used by VLN-CE's vlnce_task.yaml (the paper's "1.5 m tall, 0.2 m diameter").
#  - step height 0.2 m, slope 45 degrees: habitat-sim NavMeshSettings agentMaxClimb /
#    agentMaxSlope defaults (src/esp/nav/PathFinder.h), which VLN-CE's navmeshes use.
#  - camera 1.25 m: habitat-lab default SIMULATOR_SENSOR.POSITION [0, 1.25, 0].
#  - forward 0.25 m, turn 15 degrees: VLN-CE's FORWARD_STEP_SIZE and TURN_ANGLE (low-level
#    agents, docs/eval.md).
#  - mass, velocities and accelerations: navbridge choices. VLN-CE moves by 0.25 m / 15 degree
#    teleports and defines none; these are those of a brisk indoor wheeled robot (Fetch-like
#    1.0 m/s, see fetch.yaml).
name: vlnce
radius_m: 0.1
height_m: 1.5
mass_kg: 20.0
max_step_height_m: 0.2
max_slope_deg: 45.0
max_linear_velocity_m_per_s: 1.0
max_angular_velocity_deg_per_s: 90.0
max_linear_acceleration_m_per_s2: 1.0
max_angular_acceleration_deg_per_s2: 180.0
drive: differential
camera_height_m: 1.25
forward_step_m: 0.25
turn_angle_deg: 15.0
