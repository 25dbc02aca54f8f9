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
    seed_from_initial_joints: false  # true: initial_joints only seed the IK (a posture)
    tool_rotation_rpy: [3.141592653589793, 0.0, 0.0]  # start tool vs. strap plane: axis into it
    strap:
      stiffness: 4000.0          # axial stiffness EA [N]
      spring_rate: 0.0           # > 0: constant-rate spring T = rate * stretch [N/m]; 0: EA
      peel_law: kendall          # kendall | constant | table (angle law of the peel force)
      peel_table_psi_deg: [0.0, 180.0]   # table: phi - theta of the points (increasing)
      peel_table_factor: [1.0, 1.0]      # table: f(psi) at the points, times G*w
      peel_force: 4.0            # G*w: peel force at phi - theta = 90 deg [N]
      strength_spread: 0.2       # per-strap strength factor in 1 +- this
      variation_amplitude: 0.1   # smooth strength variation along s (relative)
      variation_wavelength: 0.08 # [m]
      stick_slip_amplitude: 0.0  # sawtooth strength 1 -+ this along s (0: off)
      stick_slip_spacing: 0.005  # its period [m]
      grip_slip_at: 0.0          # a fault: the strap slips through the gripper at this s (0: never) [m]
      grip_slip_length: 0.03     # ... by this much [m]
      initial_slack: 0.003       # the episode starts this much slack [m]
      forbidden_margin_deg: 5.0  # forbidden zone: phi - theta < 5 deg or > 175 deg
      c1_per_cm: 1.0             # cost weights of eq. (9)
      c2_per_rad: 1.0
    sensor:
      force_noise_std: 0.2       # white noise per force axis [N]
      torque_noise_std: 0.01     # white noise per torque axis [N m]
      direction_error_std_deg: 1.0   # force direction error, redrawn per motion
      direction_noise_std_deg: 0.0   # force direction noise, fresh per sample (0: off)
      magnitude_noise_std: 0.0   # white noise along the force direction [N] (0: off)
      force_bias: [0.3, -0.2, 0.4]   # tool frame [N]
      torque_bias: [0.0, 0.0, 0.0]   # tool frame [N m]
      rest_speed: 0.002          # tip at rest below this speed [m/s] ...
      rest_duration: 0.05        # ... for this long: the next motion redraws the error [s]
    arm:
      velocity_scale: 0.5        # fraction of the URDF joint velocity limits
      time_constant: 0.01        # first-order position tracking [s]
