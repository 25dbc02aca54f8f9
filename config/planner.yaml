# Parameters of the peeling planners (velcro_controller.planner.PlannerConfig).
# SI units (m, rad); keys ending in _deg are degrees.
velcro_controller:
  ros__parameters:
    step_length: 0.01                # d of the peeling action (Algorithm 1: 1 cm)
    peel_offset_deg: 45.0            # alpha - theta of the peeling action
    explore_dphi_deg: -45.0          # delta phi of the exploratory action
    reorient_tolerance_deg: 0.5      # reorient when |phi - theta - 90 deg| exceeds this
    forbidden_margin_deg: 5.0        # forbidden zone: phi - theta < 5 deg or > 175 deg
    guard_enabled: true              # look-ahead guard on the particle spread
    guard_margin_deg: 10.0           # extra margin the guard keeps from the zone
    guard_risk: 0.05                 # largest predicted weight fraction allowed in it
    guard_min_step: 0.0025           # shortest step the guard may command (m)
    guard_max_explorations: 2        # forced explorations in a row before giving up
    explore_on_divergence: true      # explore when the filter reports divergence
