# Parameters of the particle filter (velcro_estimator.particle_filter.FilterConfig).
# SI units (m, rad); keys ending in _deg are degrees; nested groups are dotted
# parameters (theta_fit.decay). Must equal the dataclass defaults (test_config.py).
# Each comment is the parameter's reason to exist (its description).
velcro_estimator:
  ros__parameters:
    num_particles: 1000  # particles N
    sigma_beta_deg: 1.0  # F1 std of beta (eq. 5): the force sensor's direction noise
    sigma_tip: 0.003  # F2 std of each tip coordinate (eq. 6) [m]
    # F3 std of the theta residual (eq. 7); the fit's own sigma adds in quadrature
    sigma_theta_deg: 2.0
    # A peel's process noise is a random walk along the strap: std per square root of
    # the length peeled, the same variance per metre whatever step_length.
    process_h_per_sqrt_m: 0.005  # hinge offset normal to theta (surface shape) [m/m^0.5]
    process_r_per_sqrt_m: 0.005  # error of the peeled amount [m/m^0.5]
    process_phi_per_sqrt_m: 0.05  # phi noise [rad/m^0.5]
    process_theta_per_sqrt_m: 0.3  # theta random walk of eq. (7) [rad/m^0.5], between bends
    # theta jumps on a bend (beyond the paper; 0: eq. 7's Gaussian walk only): per metre of
    # peel a particle's theta jumps this often, each jump N(0, process_theta_jump_deg^2)
    process_theta_jump_rate: 10.0
    process_theta_jump_deg: 25.0
    process_phi_per_rad: 0.005  # phi noise per radian of a rotation
    # a peel turns theta by the theta fit's curvature times dr (beyond the paper)
    theta_curvature_feedforward: true
    # cap of a particle's dr per metre of tip motion (degenerate shear pulls of eq. 3)
    max_peel_per_d: 5.0
    prior_r_mean: 0.1  # prior mean of r [m] (paper: 10 cm peeled)
    prior_r_std: 0.02  # prior std of r [m]
    prior_r_min: 0.005  # smallest r a particle may have [m]
    # prior theta = phi - 90 deg + U(-w, w): the generators' psi0 range
    prior_psi_halfwidth_deg: 70.0
    roughening_k: 0.2  # theta roughening after F3 (Gordon et al.): k E N^(-1/dim)
    roughening_dim: 5  # the dim of that formula
    roughening_min_std_deg: 0.2  # lower bound of the roughening std
    resampling: 'systematic'  # resampling scheme (systematic, stratified, multinomial)
    # the paper's auxiliary theta estimator (line/arc fit of the F2 hinge means)
    theta_fit:
      decay: 0.8  # weight ratio of consecutive hinge samples
      max_history: 30  # hinge samples kept
      point_noise: 0.002  # assumed std of a hinge estimate [m]
      sigma_floor_deg: 1.0  # lower bound of the fit sigma
      sigma_max_deg: 90.0  # upper bound of the fit sigma
      arc_margin: 0.6  # the arc must beat the line rms by this factor
      min_radius: 0.02  # smallest plausible arc radius [m]
      max_radius: 2.0  # largest plausible arc radius [m]
      min_arc_points: 4  # samples needed for an arc fit
      gauss_newton_iterations: 3  # geometric refinement steps of the circle fit
      min_spread: 0.001  # extent of the samples below which no direction is estimated [m]
      # share of the samples' own std in the residual scale (beyond the paper; 0: off)
      noise_scale: 0.5
      decay_length: 0.08  # weights decay with arc length over this [m] (None or 0: per sample)
    theta_fit_max_sigma_deg: 45.0  # F3 is skipped when the theta measurement is less certain
    health_low: 0.1  # health index: likelihood below this counts as bad (paper 0.1)
    health_high: 0.9  # health index: likelihood above this counts as good (paper 0.9)
    divergence_log_likelihood: -50.0  # weights vanished when the best log-likelihood is below this
    reinit_h_std: 0.01  # re-initialization spread of h [m]
    reinit_r_std: 0.01  # re-initialization spread of r [m]
    reinit_theta_std_deg: 10.0  # re-initialization spread of theta
    # 'paper': updates resample their own columns; 'joint': whole particles (beyond the paper)
    decomposition: 'joint'
    rotation_update: true  # weight h, r by the tips before/after a rotation (beyond the paper)
    # tip noise of the rotation geometry per axis [m] (the tip measurement, not F2's robust sigma_tip)
    rotation_sigma_tip: 0.0007
    rotation_sigma_dphi_deg: 1.0  # error of the executed rotation
    # no particle explains a rotation (best log-likelihood below this): re-draw h, r from the triangulation
    rotation_reset_log_likelihood: -12.5
    # F3's theta: 'fit' (paper: line/arc fit of F2 means) or 'track' (smoother of triangulated hinges)
    theta_source: 'track'
    # triangulated hinges less certain than this [m] are not added to the track
    track_max_std: 0.005
    # the bounded-curvature smoother of the hinge track
    track:
      window: 6  # samples in the fixed-lag window (the newest ones)
      min_spacing: 0.004  # a sample closer (in s) to the newest is fused with it [m]
      # so is one closer than this many combined stds (an unresolved chord is noise)
      resolve_sigmas: 2.0
      curvature_change_std: 15.0  # std of the curvature change between neighbouring segments [1/m]
      # prior std of a segment's curvature [1/m] (flat unless the chords say otherwise)
      curvature_std: 20.0
      max_curvature: 40.0  # largest plausible |surface curvature| [1/m] (a 2.5 cm radius)
      extrapolate: 0.5  # share of the newest curvature continued beyond the newest sample
      iterations: 6  # Gauss-Newton iterations
    # F1 also weights by a peel's tension: the strap holds no more than its peel force (beyond the paper)
    peel_force_bound: false
    peel_force_nominal: 4.0  # G w of the strap: its peel force at phi - theta = 90 deg (measure it once) [N]
    # std of log(the strap's strength / nominal): strap to strap, along it, and the peel law
    peel_force_log_std: 0.4
