# Parameters of the simulator node (velcro_sim.sim_world.SimNodeConfig).
# SI units (m, s, N, rad); keys ending in _deg are degrees. The geometry
# (GeometryConfig: frames, strap plane, joints, URDF) comes from the shared
# /** section of config/geometry.yaml.
velcro_sim:
  ros__parameters:
    rate: 500.0                  # tick + /joint_states + wrench rate [Hz]
    state_rate: 100.0            # /velcro/strap_state rate [Hz]
    marker_rate: 5.0             # /velcro/markers rate [Hz]
    max_dt: 0.01                 # longest elapsed time integrated by one tick [s]
    scenario_file: ''            # empty: the generated episode (shape, seed, index)
    scenario_name: ''
    shape: flat                  # flat | arc | corner (velcro_sim.generators)
    seed: 0                      # the evaluation's seed ...
    index: 0                     # ... and episode index: the same scenario as ./velcro eval
    noise_seed: 0                # strap strength and sensor noise
    use_initial_joints: false    # false: start at velcro_controller.ik's seed for the tip
    initial_joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    strap:
      stiffness: 4000.0          # axial stiffness EA [N]
      peel_force: 4.0            # G*w: peel force at phi - theta = 90 deg [N]
      strength_spread: 0.2       # per-strap strength factor in 1 +- this
      variation_amplitude: 0.1   # smooth strength variation along s (relative)
      variation_wavelength: 0.08 # [m]
      initial_slack: 0.003       # the episode starts this much slack [m]
      forbidden_margin_deg: 5.0  # forbidden zone: phi - theta < 5 deg or > 175 deg
      c1_per_cm: 1.0             # cost weights of eq. (9)
      c2_per_rad: 1.0
    sensor:
      force_noise_std: 0.2       # white noise per force axis [N]
      torque_noise_std: 0.01     # white noise per torque axis [N m]
      direction_error_std_deg: 1.0   # force direction error, redrawn per motion
      force_bias: [0.3, -0.2, 0.4]   # tool frame [N]
      torque_bias: [0.0, 0.0, 0.0]   # tool frame [N m]
      rest_speed: 0.002          # tip at rest below this speed [m/s] ...
      rest_duration: 0.05        # ... for this long: the next motion redraws the error [s]
    arm:
      velocity_scale: 0.5        # fraction of the URDF joint velocity limits
      time_constant: 0.01        # first-order position tracking [s]
