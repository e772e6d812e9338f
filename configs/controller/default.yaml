# Controller settings for physics mode (bridge/motion/controller.h, docs/planning.md). The defaults.
goal_tolerance_m: 0.2      # distance to the node that counts as arrived
lookahead_m: 0.5           # pure-pursuit look-ahead
turn_in_place_rad: 0.35    # turn on the spot above this heading error
heading_gain_per_s: 4.0    # heading-rate command per radian of error
action_timeout_s: 30.0     # least simulated time per action (slow bodies get 2x their nominal drive time)
blocked_time_s: 1.0        # in contact without progress this long: blocked
progress_m: 0.05           # what counts as progress
fall_drop_m: 0.5           # this far below the path: fell
physics:
  dt_s: 0.008333333333333333  # 1/120 s
  friction: 0.5
  stuck_time_s: 2.0
  allow_sliding: true
