# Planner settings (bridge/motion/planner.h, docs/planning.md). These are the defaults.
algorithm: prmstar      # rrtconnect | prmstar | bitstar
max_iterations: 1000    # OMPL iterations per query (deterministic budget)
max_time_s: 5.0         # wall-clock guard, well above what the iterations take
resolution_m: 0.1       # surface samples along motions
bounds_margin_m: 6.0    # sampling box around start and goal
goal_snap_m: 0.6        # a goal may move this far to free floor
start_snap_m: 0.15      # a start touching the scene may move this far
