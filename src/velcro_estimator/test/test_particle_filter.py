# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Particle filter with state-space decomposition (F1 / F2 / F3)."""

from dataclasses import replace
import math

import numpy as np
import pytest

from velcro_estimator._reference_loop import reference_step_loop
from velcro_estimator.particle_filter import (
    effective_sample_size, FilterConfig, FilterNotInitialized, health_index_from_likelihood,
    InvalidObservation, multinomial_resample, normalize_log_weights, ParticleFilter,
    stratified_resample, systematic_resample)
from velcro_estimator.strap_model import (
    Action, apply_action, expected_beta, HX, HY, PHI, R, THETA, tip_position, wrap_angle)

TILT = 0.35


def _truth(tilt=TILT, r=0.10):
    """Flat strap: hinge at arc length r along the tilted surface, phi - theta = 90 deg."""
    u = np.array([math.cos(tilt), math.sin(tilt)])
    h = r * u
    return np.array([h[0], h[1], tilt, tilt + math.pi / 2, r])


def _filter(seed=0, **cfg):
    return ParticleFilter(FilterConfig(**cfg), np.random.default_rng(seed))


def _initialized(seed=0, **cfg):
    pf = _filter(seed, **cfg)
    X = _truth()
    pf.initialize(tip_position(X), expected_beta(X))
    return pf, X


# ------------------------------------------------------------------ configuration


def test_config_validation_names_field_and_range():
    cases = {
        'num_particles': 1, 'sigma_beta': 0.0, 'sigma_tip': -1.0, 'sigma_theta': math.nan,
        'process_theta_per_sqrt_m': -0.1, 'prior_r_mean': 0.0, 'prior_psi_halfwidth': 2.0,
        'roughening_k': -1.0, 'resampling': 'bogus', 'decomposition': 'both',
        'theta_source': 'x', 'rotation_sigma_tip': 0.0,
        'health_low': 1.0, 'health_high': 1.5, 'divergence_log_likelihood': 1.0,
        'theta_curvature_feedforward': 1, 'max_peel_per_d': 0.0, 'track_max_std': 0.0,
    }
    for name, value in cases.items():
        with pytest.raises(ValueError, match=f'FilterConfig.{name} must be'):
            FilterConfig(**{name: value})
    with pytest.raises(ValueError, match='num_particles'):
        FilterConfig(num_particles=10.5)
    with pytest.raises(ValueError, match='ThetaFitConfig.decay must be'):
        FilterConfig.from_mapping({'theta_fit.decay': 0.0})


def test_config_from_mapping():
    cfg = FilterConfig.from_mapping({'num_particles': 500, 'sigma_tip': 1,
                                     'sigma_beta_deg': 2.0, 'theta_fit.decay': 0.5})
    assert cfg.num_particles == 500 and isinstance(cfg.sigma_tip, float)
    assert cfg.sigma_beta == pytest.approx(math.radians(2.0))
    assert cfg.theta_fit_config().decay == 0.5 == cfg.theta_fit.decay
    with pytest.raises(ValueError, match='unknown'):
        FilterConfig.from_mapping({'num_particle': 5})
    with pytest.raises(ValueError, match='unknown'):
        FilterConfig.from_mapping({'sigma_beta': 0.01})   # degrees: sigma_beta_deg


def test_paper_exact_switches_every_addition_off():
    paper = FilterConfig().paper_exact()
    assert paper.decomposition == 'paper' and not paper.rotation_update
    assert paper.theta_source == 'fit'
    assert paper.theta_fit.decay_length is None and paper.theta_fit.noise_scale == 0.0
    assert not replace(FilterConfig(), peel_force_bound=True).paper_exact().peel_force_bound
    # The theta jumps become eq. (7)'s Gaussian walk of the same variance per metre.
    cfg = FilterConfig()
    assert cfg.process_theta_jump_rate > 0.0 and paper.process_theta_jump_rate == 0.0
    jumps = cfg.process_theta_jump_rate * cfg.process_theta_jump ** 2
    assert paper.process_theta_per_sqrt_m ** 2 == pytest.approx(
        cfg.process_theta_per_sqrt_m ** 2 + jumps)
    # The paper's own parameters are kept.
    assert paper.sigma_beta == FilterConfig().sigma_beta
    assert paper.num_particles == FilterConfig().num_particles


def test_rng_must_be_injected():
    with pytest.raises(TypeError):
        ParticleFilter(FilterConfig(), None)
    with pytest.raises(TypeError):
        ParticleFilter(FilterConfig(), np.random)
    pf = _filter()
    with pytest.raises(FilterNotInitialized):
        pf.predict(Action.rotate(0.1))


def test_global_rng_untouched():
    state = np.random.get_state()[1].copy()
    pf, X = _initialized()
    pf.step(Action.peel(TILT + math.pi / 4, 0.01), expected_beta(X))
    pf.step(Action.rotate(-0.3), expected_beta(X), tip_position(X))
    pf.run_theta_estimator()
    assert np.array_equal(np.random.get_state()[1], state)


# ------------------------------------------------------------------ pure helpers


def test_weights_normalize():
    rng = np.random.default_rng(1)
    log_w = -0.5 * (rng.standard_normal(1000) * 30.0) ** 2 - 1e4   # far below exp range
    w, lse = normalize_log_weights(log_w)
    assert w.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(w >= 0) and np.all(np.isfinite(w))
    assert lse == pytest.approx(np.logaddexp.reduce(log_w))
    assert 1.0 <= effective_sample_size(w) <= 1000.0
    w, lse = normalize_log_weights(np.full(5, -np.inf))
    assert w is None and lse == -math.inf
    assert effective_sample_size(np.full(100, 0.01)) == pytest.approx(100.0)


@pytest.mark.parametrize('resampler', [systematic_resample, stratified_resample,
                                       multinomial_resample])
def test_resampling_is_unbiased(resampler):
    # E[copies of i] = N w_i. Over T = 4000 resamplings with a fixed seed the mean
    # count of each particle must be within 5 standard errors of N w_i (the
    # per-draw std is at most sqrt(N w_i (1 - w_i)), multinomial's).
    rng = np.random.default_rng(1234)
    n, trials = 50, 4000
    w = rng.gamma(0.7, size=n)
    w /= w.sum()
    counts = np.zeros(n)
    for _ in range(trials):
        idx = resampler(w, rng)
        assert idx.shape == (n,) and idx.min() >= 0 and idx.max() < n
        counts += np.bincount(idx, minlength=n)
    mean = counts / trials
    se = np.sqrt(n * w * (1 - w) / trials) + 1e-3
    assert np.all(np.abs(mean - n * w) < 5.0 * se)


def test_systematic_resampling_low_variance():
    rng = np.random.default_rng(2)
    w = np.array([0.5, 0.25, 0.125, 0.125])
    for _ in range(50):
        counts = np.bincount(systematic_resample(w, rng), minlength=4)
        assert np.all(np.abs(counts - 4 * w) < 1.0)


def test_health_index_definition():
    lik = np.array([0.05, 0.05, 0.05, 0.5, 0.95])     # 3/5 below 0.1, 1/5 above 0.9
    assert health_index_from_likelihood(lik) == pytest.approx(0.4)
    assert health_index_from_likelihood(np.array([0.95, 0.95, 0.05])) == 0.0   # clipped
    assert health_index_from_likelihood(np.full(10, 0.5)) == 0.0


# ------------------------------------------------------------------ initialization


def test_initialize_from_first_observation():
    pf, X = _initialized(num_particles=5000)
    P = pf.particles
    assert P.shape == (5000, 5)
    with pytest.raises(ValueError):
        P[0, 0] = 1.0                                      # read-only view
    np.testing.assert_allclose(tip_position(P), np.tile(tip_position(X), (5000, 1)),
                               atol=1e-12)
    dphi = wrap_angle(P[:, PHI] - X[PHI])
    assert abs(np.mean(dphi)) < 1e-3 and np.std(dphi) == pytest.approx(math.radians(1), rel=0.1)
    assert np.mean(P[:, R]) == pytest.approx(0.10, abs=2e-3)
    assert np.std(P[:, R]) == pytest.approx(0.02, rel=0.1)
    psi = wrap_angle(P[:, PHI] - P[:, THETA] - math.pi / 2)
    assert np.max(np.abs(psi)) < math.radians(70) + 0.1
    assert np.std(psi) > math.radians(30)                  # wide, not the generator's range


# ------------------------------------------------------------------ decomposition


def _spread_filter(seed=3, **cfg):
    pf, X = _initialized(seed, **{'decomposition': 'paper', **cfg})
    pf.predict(Action.peel(TILT + math.pi / 4, 0.01))     # decorrelate the columns
    return pf, X


def test_f1_changes_only_phi():
    pf, X = _spread_filter()
    before = pf.particles.copy()
    info = pf.update_beta(expected_beta(X) + 0.01)
    after = pf.particles
    for col in (HX, HY, THETA, R):
        np.testing.assert_array_equal(after[:, col], before[:, col])
    assert not np.array_equal(after[:, PHI], before[:, PHI])
    assert set(np.round(after[:, PHI], 15)) <= set(np.round(before[:, PHI], 15))
    assert info.kind == 'beta' and 1.0 <= info.ess <= pf.num_particles


def test_f2_changes_only_hinge_and_r_jointly():
    pf, X = _initialized(3, decomposition='paper')
    pf.predict(Action.peel(TILT + math.pi / 4, 0.01))
    pf.update_beta(expected_beta(X))
    before = pf.particles.copy()
    pf.update_tip(tip_position(X) + 0.002)
    after = pf.particles
    for col in (THETA, PHI):
        np.testing.assert_array_equal(after[:, col], before[:, col])
    assert not np.array_equal(after[:, R], before[:, R])
    rows_before = {tuple(row) for row in before[:, [HX, HY, R]]}
    assert {tuple(row) for row in after[:, [HX, HY, R]]} <= rows_before   # resampled jointly


def test_joint_decomposition_resamples_whole_particles():
    pf, X = _spread_filter(decomposition='joint')
    before = pf.particles.copy()
    pf.update_beta(expected_beta(X) + 0.01)
    after = pf.particles
    # Every row of the result is a row of the prediction (whole particles copied),
    # so theta is selected together with phi.
    assert {tuple(row) for row in after} <= {tuple(row) for row in before}
    assert not np.array_equal(after[:, THETA], before[:, THETA])


def test_f3_changes_only_theta_and_roughens():
    pf, X = _spread_filter()
    before = pf.particles.copy()
    info = pf.update_theta(TILT, math.radians(2.0))
    after = pf.particles
    for col in (HX, HY, PHI, R):
        np.testing.assert_array_equal(after[:, col], before[:, col])
    assert info.kind == 'theta'
    # Concentrated around the observation, and roughened (no exact duplicates).
    assert abs(wrap_angle(pf.estimate().theta - TILT)) < math.radians(1.0)
    assert len(np.unique(after[:, THETA])) > 0.9 * pf.num_particles


def _steep_start(psi_deg, seed=4, **cfg):
    """Return a filter fresh from its prior (theta = phi - 90 deg +- 70 deg) and the truth."""
    pf = _filter(seed, num_particles=2000, **cfg)
    X = _truth()
    X[THETA] = X[PHI] - math.radians(psi_deg)
    pf.initialize(tip_position(X), expected_beta(X))
    return pf, X


def test_peel_force_bound_finds_a_steep_peel_angle():
    # Kendall at the nominal strength: psi = 145 deg holds 4 / (1 + cos 145 deg) = 22 N.
    # The prior spreads psi over 20-160 deg; the bound keeps psi >= ~135 deg (std 0.4).
    pf, X = _steep_start(145.0, peel_force_bound=True)
    tension = 4.0 / (1.0 + math.cos(math.radians(145.0)))
    info = pf.update_peel_force(tension)
    assert info is not None and info.kind == 'peel_force'
    psi = np.degrees(wrap_angle(pf.particles[:, PHI] - pf.particles[:, THETA]))
    assert np.mean(psi < 125.0) < 0.05
    assert abs(math.degrees(wrap_angle(pf.estimate().theta - X[THETA]))) < 10.0


def test_peel_force_bound_is_silent_where_it_would_bias():
    # Off (the paper), or a tension the nominal strap holds at psi <= 90 deg
    # (below 4 N exp(2 x 0.4) = 8.9 N): no update, no particle changes.
    for cfg, tension in (({}, 22.0), ({'peel_force_bound': True}, 8.5)):
        pf, _ = _steep_start(145.0, **cfg)
        before = pf.particles.copy()
        assert pf.update_peel_force(tension) is None
        np.testing.assert_array_equal(pf.particles, before)
    pf, _ = _steep_start(145.0, peel_force_bound=True)
    with pytest.raises(InvalidObservation):
        pf.update_peel_force(math.nan)


def test_rotation_predict_changes_only_phi():
    pf, _ = _spread_filter()
    before = pf.particles.copy()
    pf.predict(Action.rotate(-math.pi / 4))
    after = pf.particles
    for col in (HX, HY, THETA, R):
        np.testing.assert_array_equal(after[:, col], before[:, col])
    assert np.mean(wrap_angle(after[:, PHI] - before[:, PHI])) == pytest.approx(
        -math.pi / 4, abs=1e-3)


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_invalid_observations_rejected_before_particles_change(bad):
    pf, X = _spread_filter()
    before = pf.particles.copy()
    with pytest.raises(InvalidObservation):
        pf.update_beta(bad)
    with pytest.raises(InvalidObservation):
        pf.update_tip([0.1, bad])
    with pytest.raises(InvalidObservation):
        pf.update_theta(bad, 0.1)
    with pytest.raises(InvalidObservation):
        pf.update_theta(0.1, bad)
    with pytest.raises(InvalidObservation):
        pf.step(Action.peel(0.5, 0.01), bad)
    with pytest.raises(InvalidObservation):
        pf.step(Action.rotate(0.5), expected_beta(X), [bad, 0.0])
    with pytest.raises(InvalidObservation):
        pf.initialize([bad, 0.0], 0.0)
    with pytest.raises(InvalidObservation):
        pf.update_tip([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(pf.particles, before)
    assert issubclass(InvalidObservation, ValueError)


def test_all_weights_vanish_reinitializes_without_nan():
    pf, X = _spread_filter()
    good = pf.estimate()
    with np.errstate(divide='raise', invalid='raise', over='raise'):
        info = pf.update_beta(expected_beta(X) + math.pi)      # 180 deg off: every w ~ 0
    assert info.diverged and info.reinitialized
    est = pf.estimate()
    assert est.diverged and est.reinitialized and est.num_reinitializations == 1
    assert np.all(np.isfinite(pf.particles))
    # Around the last good estimate, with phi from the new beta.
    assert abs(wrap_angle(est.phi - (X[PHI] + math.pi))) < math.radians(1)
    assert est.r == pytest.approx(good.r, abs=0.01)
    assert abs(wrap_angle(est.theta - good.theta)) < math.radians(10)
    # Tip and theta updates with hopeless observations too.
    info = pf.update_tip(tip_position(X) + 5.0)
    assert info.diverged and np.all(np.isfinite(pf.particles))
    np.testing.assert_allclose(np.mean(tip_position(pf.particles), axis=0),
                               tip_position(X) + 5.0, atol=1e-9)
    info = pf.update_theta(good.theta + 3.0, 1e-3)
    assert info.diverged and np.all(np.isfinite(pf.particles))
    # The flags are per step: a new predict clears them.
    pf.predict(Action.rotate(0.0))
    assert not pf.estimate().diverged and pf.estimate().num_reinitializations == 3


# ------------------------------------------------------------------ convergence


def _run_flat_episode(seed, steps=40, explore_every=3, noise_free=True):
    """Algorithm-1-like loop on a flat strap simulated with strap_model itself."""
    pf = _filter(seed)
    X = _truth()
    pf.initialize(tip_position(X), expected_beta(X))
    errors = []
    for k in range(steps):
        est = pf.estimate()
        dpsi = wrap_angle(math.pi / 2 - (est.phi - est.theta))
        if abs(dpsi) > 1e-6:
            a = Action.rotate(dpsi)
            X = apply_action(X, a)
            pf.step(a, expected_beta(X), tip_position(X))
        a = Action.peel(est.theta + math.pi / 4, 0.01)
        X = apply_action(X, a)
        pf.step(a, expected_beta(X))
        if k % explore_every == 0:
            a = Action.rotate(-math.pi / 4)
            X = apply_action(X, a)
            pf.step(a, expected_beta(X), tip_position(X))
            pf.run_theta_estimator()
        est = pf.estimate()
        errors.append((np.linalg.norm(est.hinge - X[:2]), abs(wrap_angle(est.theta - X[THETA])),
                       abs(wrap_angle(est.phi - X[PHI])), abs(est.r - X[R])))
    return np.array(errors), pf


def test_noise_free_flat_strap_converges_to_truth():
    errs, pf = _run_flat_episode(seed=0)
    late = errs[-10:]
    assert np.max(late[:, 0]) < 0.005                 # hinge within 5 mm
    assert np.max(late[:, 1]) < math.radians(5.0)     # theta within 5 deg
    assert np.max(late[:, 2]) < math.radians(0.5)     # phi within 0.5 deg
    assert np.max(late[:, 3]) < 0.005                 # r within 5 mm
    assert errs[-1, 1] < errs[0, 1] or errs[0, 1] < math.radians(5.0)
    assert not pf.estimate().diverged


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_convergence_other_seeds(seed):
    errs, _ = _run_flat_episode(seed=seed)
    assert np.median(errs[-10:, 1]) < math.radians(5.0)
    assert np.median(errs[-10:, 0]) < 0.005


def test_estimate_fields():
    pf, X = _initialized()
    est = pf.estimate()
    assert est.mean.shape == (5,) and est.std.shape == (5,)
    assert est.num_particles == pf.num_particles
    assert 0.0 <= est.health_index <= 1.0
    assert abs(wrap_angle(est.phi - X[PHI])) < 1e-3
    assert est.theta_fit is None and not est.diverged and not est.reinitialized
    # Circular mean across the wrap-around.
    P = pf.particles.copy()
    P[:, PHI] = math.pi + np.where(np.arange(len(P)) % 2 == 0, -0.01, 0.01)
    pf.set_particles(P)
    assert abs(wrap_angle(pf.estimate().phi - math.pi)) < 1e-9


def test_health_index_informative():
    # Particles that agree with beta are healthy (z = 0); particles that predict
    # phi several sigma away from beta are not (z near 1).
    pf, X = _initialized()
    pf.update_beta(expected_beta(X))
    assert pf.health_index == 0.0
    P = pf.particles.copy()
    P[:, PHI] = X[PHI] + np.random.default_rng(0).normal(0, math.radians(8), len(P))
    pf.set_particles(P)
    pf.update_beta(expected_beta(X))
    assert pf.health_index > 0.6
    assert pf.estimate().health_index == pf.health_index


# ------------------------------------------------------------------ reference loop


@pytest.mark.parametrize('action', [Action.peel(TILT + math.pi / 4, 0.01),
                                    Action.rotate(-math.pi / 4)])
def test_reference_loop_matches_vectorized_step(action):
    pf, X = _initialized(9, decomposition='paper')
    pf.predict(Action.peel(TILT + math.pi / 4, 0.01))
    pf.update_beta(expected_beta(X))
    X0 = pf.particles.copy()
    beta = expected_beta(apply_action(X, action))
    loop = reference_step_loop(X0, action, beta, pf.config, np.random.default_rng(42))
    pf.rng = np.random.default_rng(42)
    pf.predict(action)
    pf.update_beta(beta)
    diff = loop - pf.particles
    diff[:, [THETA, PHI]] = wrap_angle(diff[:, [THETA, PHI]])
    assert np.max(np.abs(diff)) < 1e-12


# ------------------------------------------------------------------ sigma_beta


def test_sigma_beta_is_the_configured_sensor_noise():
    pf, X = _initialized(sigma_beta=math.radians(3.0))
    a = Action.rotate(0.3)
    X = apply_action(X, a)
    pf.step(a, expected_beta(X) + 0.2, tip_position(X))
    assert pf.sigma_beta == pytest.approx(math.radians(3.0))


#: Process noise off, to switch one part of it on at a time.
NO_PROCESS_NOISE = dict.fromkeys(('process_theta_per_sqrt_m', 'process_h_per_sqrt_m',
                                  'process_r_per_sqrt_m', 'process_phi_per_sqrt_m',
                                  'process_theta_jump_rate'), 0.0)


def _peel_4000_copies_of_the_truth(seed, d, steps, **cfg):
    """Return the 4000 particles before and after ``steps`` peels of ``d`` from the truth."""
    pf = _filter(seed, num_particles=4000, **{**NO_PROCESS_NOISE, **cfg})
    pf.initialize(tip_position(_truth()), expected_beta(_truth()))
    X0 = np.tile(_truth(), (4000, 1))
    pf.set_particles(X0)
    for _ in range(steps):
        pf.predict(Action.peel(TILT + math.pi / 4, d))
    return X0, pf.particles


@pytest.mark.parametrize('field', ['process_theta_per_sqrt_m', 'process_h_per_sqrt_m'])
def test_process_noise_per_length_peeled_is_independent_of_the_step(field):
    # Peeling the same length in 1 cm or in 5 mm steps spreads theta (or the
    # hinge normal to the surface) alike: a random walk per length peeled. With
    # a std proportional to dr, the 5 mm spread would be 1/sqrt(2) = 0.71 of the
    # 1 cm one. 4000 particles: the std's standard error is about 1.1 %.
    normal = np.array([-math.sin(TILT), math.cos(TILT)])
    spreads = []
    for d, steps in ((0.01, 4), (0.005, 8)):
        X0, X = _peel_4000_copies_of_the_truth(3, d, steps, **{field: 0.5})
        if field == 'process_theta_per_sqrt_m':
            spread = np.std(wrap_angle(X[:, THETA] - TILT))
        else:
            spread = np.std(X[:, [HX, HY]] @ normal)
        spreads.append(spread / math.sqrt(np.mean(X[:, R] - X0[:, R])))
    assert spreads[1] / spreads[0] == pytest.approx(1.0, abs=0.06)


def test_theta_jumps_are_rare_sudden_and_per_length_peeled():
    # Only the jumps move theta (the walk is off): after peeling the same length in
    # 1 cm or 5 mm steps, the share of particles whose theta moved is
    # 1 - exp(-rate * length) and their mean square turn is the jump variance times
    # the mean number of jumps given at least one (a Poisson count). 4000 particles:
    # the share's standard error is about 0.007, the mean square's about 6 %.
    rate, jump = 10.0, math.radians(25.0)
    for d, steps in ((0.01, 4), (0.005, 8)):
        X0, X = _peel_4000_copies_of_the_truth(4, d, steps, process_theta_jump_rate=rate,
                                               process_theta_jump=jump)
        turn = wrap_angle(X[:, THETA] - TILT)
        moved = np.abs(turn) > 1e-12
        expected = rate * np.mean(X[:, R] - X0[:, R])     # mean jumps per particle
        assert 0.15 < expected < 0.5
        share = -math.expm1(-expected)
        assert np.mean(moved) == pytest.approx(share, abs=0.03)
        assert np.mean(turn[moved] ** 2) == pytest.approx(jump ** 2 * expected / share, rel=0.2)


def test_reinitialize_about_keeps_the_hinge_and_widens_the_cloud():
    # The strap slipped 3 cm through the gripper: the tip is 3 cm further out along phi,
    # the hinge where it was.  The new cloud is consistent with the tip (eq. 6), has r
    # about the new distance, and is at least as wide as the re-initialization spreads.
    pf, X = _initialized(seed=3, num_particles=4000)
    for _ in range(3):
        pf.update_beta(expected_beta(X))
        pf.update_tip(tip_position(X))
    before = pf.estimate()
    slipped = X.copy()
    slipped[R] += 0.03
    tip = tip_position(slipped)
    pf.reinitialize_about(tip, expected_beta(slipped))
    after = pf.estimate()
    assert after.reinitialized and after.num_reinitializations == before.num_reinitializations + 1
    np.testing.assert_allclose(tip_position(pf.particles), np.tile(tip, (4000, 1)), atol=1e-12)
    assert np.hypot(*(after.hinge - X[[HX, HY]])) < 0.005
    assert after.r == pytest.approx(0.13, abs=0.003)
    assert after.std[R] >= 0.9 * pf.config.reinit_r_std
    assert after.std[THETA] >= 0.9 * pf.config.reinit_theta_std
    np.testing.assert_allclose(pf.last_tip, tip)
    with pytest.raises(InvalidObservation):
        pf.reinitialize_about((math.nan, 0.0), 0.0)
