# RobustNav's motion-drift corruption alone: 1.15 degrees of yaw per 0.25 m forward step.
name: robustnav_drift
drift:
  deg_per_m: 4.6
