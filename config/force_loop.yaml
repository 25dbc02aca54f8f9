# Parameters of the tautness force loop (velcro_controller.force_loop.ForceLoopConfig).
# SI units (m, s, N, rad).
velcro_force_loop:
  ros__parameters:
    control_rate: 500.0                  # control cycles per second [Hz]
    tension_threshold: 0.3               # tautness threshold of the in-plane tension; the tare raises it over the noise it measures [N]
    target_tension: 1.5                  # regulated tension in rotations and pretension: over slack by the loop's error, under the shallowest peel force [N]
    max_tension: 30.0                    # abort above this tension (goal max_force = 0) [N]
    lowpass_cutoff: 20.0                 # cutoff of the tension low-pass [Hz]
    direction_cutoff: 2.0                # cutoff of the strap-direction low-pass the regulation moves along [Hz]
    tare_samples: 100                    # wrench samples averaged into the bias and the noise estimate
    tare_service: ''                     # std_srvs/Trigger tare service of the driver (e.g. /io_and_status_controller/zero_ftsensor); empty: average
    stale_timeout: 0.05                  # input older than this stops the primitive [s]
    path_velocity: 0.25                  # tangential tip velocity limit (URScript movel's default) [m/s]
    rotation_rate: 0.75                  # angular rate limit of a rotation (the loop tracks hinge error x rate; 1.0 failed a corner) [rad/s]
    rotation_hinge_error: 0.003          # hinge error a rotation's start is slowed for: its radius error's acceleration stays within the tension margin [m]
    path_acceleration: 1.2               # tangential tip acceleration limit (URScript movel's default) [m/s^2]
    path_jerk: 100.0                     # tangential tip jerk limit (1.2 m/s^2 in 12 ms; 20: 5-11 % longer episodes, as taut) [m/s^3]
    pretension_speed: 0.002              # tip speed while pulling until taut [m/s]
    retension_speed: 0.01                # pull-out after a slack peel; top speed of a mid-primitive slack search [m/s]
    pretension_hold: 0.02                # the pretension ends once the tension stayed at the target this long [s]
    pretension_travel: 0.1               # travel limit of a pretension (goal distance 0) [m]
    retension_travel: 0.02               # travel limit of the pull after a slack peel [m]
    strap_ea: 4000.0                     # strap axial stiffness EA for the gain schedule; with identify_stiffness the guess before the first measurement [N]
    identify_stiffness: true             # measure the strap's EA where it loads elastically (pretension, a rotation's start) and use that
    stiffness_min_span: 0.5              # least tension change of a window that measures the stiffness [N]
    regulation_bandwidth: 25.0           # tension loop bandwidth k * gain [rad/s]
    regulation_ramp: 0.4                 # ramp-tracking integrator zero / bandwidth (0: off)
    regulation_rate: 0.02                # largest offset rate [m/s]
    regulation_max_offset: 0.03          # largest |offset| from the nominal tip [m]
    relax_tolerance: 1.0                 # a rotation starts once the tension is within this above the target [N]
    relax_rate: 0.01                     # offset rate limit while relaxing (no overshoot into slack) [m/s]
    relax_timeout: 0.5                   # longest wait for that relaxation before rotating anyway [s]
    force_limit_lag: 0.03                # loop delay allowed for near the force limit and in a slack search [s]
    settle_timeout: 0.5                  # longest wait after the trajectory for the command to settle and the tension to return to its band [s]
    relief_distance: 0.005               # move towards the hinge after a force-limit stop [m]
    joint_velocity_limit: 1.0            # joint command velocity limit [rad/s]
    joint_acceleration_limit: 10.0       # joint command acceleration limit [rad/s^2]
    ik_tolerance: 1.0e-6                 # IK position tolerance [m]
    ik_angle_tolerance: 0.001            # IK orientation tolerance [rad]
    ik_iterations: 10                    # IK iteration cap per control cycle
    ik_damping: 0.001                    # IK damping lambda
    check_spacing: 0.005                 # spacing of the reachability check of a path [m]
