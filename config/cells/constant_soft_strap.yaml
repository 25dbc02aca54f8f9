# A strap the paper's model does not describe, for ./velcro demo --params and loop_sim:
# a constant peel strength (5 N whatever the peel angle, unlike the default Kendall law),
# a soft free part (a 2000 N/m spring, whatever r, instead of EA / r), 1 deg of force
# direction noise and 0.1 N along the force on every sample. No peeling node is told any
# of it: strap_ea stays the default guess, and the force loop measures the stiffness.
velcro_sim:
  ros__parameters:
    strap:
      peel_law: constant
      peel_force: 5.0
      spring_rate: 2000.0
    sensor:
      direction_noise_std_deg: 1.0
      magnitude_noise_std: 0.1
