# Defaults of velcro_estimator.particle_filter.FilterConfig (SI units: m, rad).
# ROS 2 parameter-file form; FilterConfig.from_yaml(path) reads it back.
# Must stay equal to the dataclass defaults (checked by test_config.py);
# see the FilterConfig docstring for the meaning of every field.
velcro_estimator:
  ros__parameters:
    num_particles: 1000
    sigma_beta: 0.017453292519943295
    sigma_beta_adaptive: true
    sigma_beta_prior_weight: 15.0
    sigma_beta_min: 0.004363323129985824
    sigma_beta_max: 0.3490658503988659
    sigma_tip: 0.003
    sigma_theta: 0.03490658503988659
    process_h_per_m: 0.05
    process_r_per_m: 0.05
    process_phi_per_m: 0.5
    process_theta_per_m: 6.0
    process_phi_per_rad: 0.005
    theta_curvature_feedforward: true
    max_peel_per_d: 5.0
    tip_phi_inflation: 1.0
    tip_use_mean_phi: false
    tip_jitter_per_m: 0.5
    tip_jitter_min: 0.001
    prior_r_mean: 0.1
    prior_r_std: 0.02
    prior_r_min: 0.005
    prior_psi_halfwidth: 1.2217304763960306
    roughening_k: 0.2
    roughening_dim: 5
    roughening_min_std: 0.003490658503988659
    resampling: 'systematic'
    theta_decay: 0.8
    theta_max_history: 30
    theta_point_noise: 0.002
    theta_sigma_floor: 0.017453292519943295
    theta_sigma_max: 1.5707963267948966
    theta_fit_max_sigma: 0.7853981633974483
    theta_arc_margin: 0.6
    theta_min_radius: 0.02
    theta_max_radius: 2.0
    theta_min_arc_points: 4
    theta_gauss_newton_iterations: 3
    theta_min_spread: 0.001
    theta_noise_scale: 0.5
    theta_decay_length: 0.08
    health_low: 0.1
    health_high: 0.9
    divergence_log_likelihood: -50.0
    reinit_h_std: 0.01
    reinit_r_std: 0.01
    reinit_theta_std: 0.17453292519943295
