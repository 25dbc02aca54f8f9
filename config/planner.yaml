# Parameters of the peeling planners (velcro_controller.planner.PlannerConfig).
# SI units (m, rad); keys ending in _deg are degrees.
velcro_planner:
  ros__parameters:
    step_length: 0.005               # d of the peeling action (Algorithm 1: 1 cm); 5 mm halves how far phi - theta strays on a bend
    peel_offset_deg: 45.0            # alpha - theta of the peeling action (Algorithm 1), less half the convex margin
    explore_dphi_deg: 30.0           # delta phi of the blind start's explorations, negated after a force-limit stop (Algorithm 1: -45; + turns toward steep peel angles)
    explore_dphi_measured_deg: 20.0  # delta phi once theta is measured: the hinge is known, 20 deg re-triangulates it for 2/3 of the cost
    reorient_tolerance_deg: 0.5      # reorient when phi - theta is off its target by more than this
    reorient_gain: 0.5               # turn this fraction of a smaller correction: between explorations theta moves mostly by noise
    reorient_full_deg: 10.0          # corrections this large are turned in full (the turn back from an exploration, a new theta)
    convex_margin_deg: 10.0          # target phi - theta = 90 deg - this (beyond the paper): a margin from the run-away peel of a convex bend
    full_obs_tolerance: 1.0e-9       # the same for the Full-Obs baseline (rad)
    forbidden_margin_deg: 5.0        # forbidden zone: phi - theta < 5 deg or > 175 deg
    explore_on_divergence: true      # explore when the filter reports divergence
    # Look-ahead guard (beyond the paper): predict the peel with eq. (3) on the particles.
    guard_enabled: false             # off: since the blind probes it changes no outcome (planner.py's docstring)
    guard_margin_deg: 10.0           # extra margin the guard keeps from the zone
    guard_curvature: 10.0            # assumed max |surface curvature| (1/m) widening eq. (3)
    guard_max_peel: 0.03             # a particle predicting a larger peel increment is at risk (m)
    guard_risk: 0.05                 # largest particle fraction at risk allowed for a peel
    guard_min_step: 0.001            # shortest step the guard may shorten a peel to (m)
    guard_explore_baseline: 0.03     # explore instead of a risky peel once r grew this much (m)
    guard_samples: 250               # particles (every k-th) the guard predicts
    # Exploration schedule (beyond the paper): triangulate the hinge by rotations.
    explore_spacing: 0.07            # explore once r grew this much since the last exploration (m)
    explore_spacing_min: 0.01        # shortest spacing on a bend (m)
    explore_turn_deg: 3.0            # theta turn the track curvature may add between explorations
    explore_drift_deg: 10.0          # explore once the filter's theta drifted this much since exploring: a bend the track has not seen
    explore_until_theta: true        # explore before the first peel and until theta is measured
    blind_step: 0.005                # first peel while theta is unmeasured (m), doubled each time, unguarded
    explore_on_health: false         # Algorithm 1's exploration with probability z (adds flat explorations for no theta gain)
