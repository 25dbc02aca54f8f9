# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Triangulated hinges from rotations and the bounded-curvature theta smoother."""

import math

import numpy as np
import pytest

from velcro_estimator.filter_step import filter_step, initialize, StepObservation
from velcro_estimator.hinge_track import (HingeTrack, HingeTrackConfig, rotate_planar,
                                          signed_angle, triangulate_rotation)
from velcro_estimator.particle_filter import FilterConfig, ParticleFilter
from velcro_estimator.strap_model import (
    Action, expected_beta, HX, HY, PHI as PHI_COLUMN, R, rotate_transition, tip_position,
    wrap_angle)


def _tips(hinge, r, phi, dphi):
    u0 = np.array([math.cos(phi), math.sin(phi)])
    u1 = np.array([math.cos(phi + dphi), math.sin(phi + dphi)])
    return hinge + r * u0, hinge + r * u1


@pytest.mark.parametrize('dphi', [math.radians(30.0), -math.radians(45.0), math.radians(-90.0)])
def test_triangulation_is_exact_on_exact_tips(dphi):
    hinge, r, phi = np.array([0.12, -0.03]), 0.37, 1.1
    t0, t1 = _tips(hinge, r, phi, dphi)
    tri = triangulate_rotation(t0, t1, dphi, sigma_tip=0.0005)
    np.testing.assert_allclose(tri.hinge, hinge, atol=1e-12)
    assert tri.r == pytest.approx(r, abs=1e-12)
    # 45 deg with 0.5 mm tips: r to sqrt(2) 0.5 / (2 sin 22.5 deg) = 0.92 mm.
    if abs(dphi) == pytest.approx(math.radians(45.0)):
        assert tri.r_std == pytest.approx(0.000924, rel=0.01)


def test_triangulation_std_matches_monte_carlo():
    rng = np.random.default_rng(5)
    hinge, r, phi, dphi, sigma = np.array([0.0, 0.0]), 0.25, 0.4, -math.pi / 6, 0.0007
    t0, t1 = _tips(hinge, r, phi, dphi)
    rs, hs = [], []
    for _ in range(4000):
        tri = triangulate_rotation(t0 + sigma * rng.standard_normal(2),
                                   t1 + sigma * rng.standard_normal(2), dphi, sigma)
        rs.append(tri.r)
        hs.append(np.linalg.norm(tri.hinge - hinge))
    expected = triangulate_rotation(t0, t1, dphi, sigma)
    # Stated tolerance: 10 % on the standard deviations (4000 samples).
    assert np.std(rs) == pytest.approx(expected.r_std, rel=0.1)
    assert math.sqrt(np.mean(np.square(hs))) == pytest.approx(expected.hinge_std, rel=0.1)


def test_triangulation_std_adds_the_angle_error():
    # A 1 deg error of the executed angle at r = 0.2 m, 30 deg: H moves 6.7 mm along
    # the bisector (r sigma / (2 sin 15 deg)); Monte Carlo within 10 % (4000 samples).
    rng = np.random.default_rng(8)
    hinge, r, phi, dphi, sigma = np.array([0.0, 0.0]), 0.2, 0.4, -math.pi / 6, math.radians(1)
    t0, t1 = _tips(hinge, r, phi, dphi)
    expected = triangulate_rotation(t0, t1, dphi, 0.0, sigma)
    assert expected.hinge_std == pytest.approx(0.2 * sigma / (2 * math.sin(math.pi / 12)))
    tris = [triangulate_rotation(t0, t1, dphi + sigma * rng.standard_normal(), 0.0)
            for _ in range(4000)]
    assert np.std([t.r for t in tris]) == pytest.approx(expected.r_std, rel=0.1)
    errors = [np.linalg.norm(t.hinge - hinge) for t in tris]
    assert math.sqrt(np.mean(np.square(errors))) == pytest.approx(expected.hinge_std, rel=0.1)
    assert math.isinf(triangulate_rotation(t0, t1, dphi, 0.001, math.inf).hinge_std)


def test_triangulation_degenerate_and_bad_input():
    t = np.array([0.1, 0.2])
    assert triangulate_rotation(t, t, 0.3, 0.001) is None
    assert triangulate_rotation(t, t + 0.01, 0.0, 0.001) is None
    with pytest.raises(ValueError):
        triangulate_rotation([math.nan, 0.0], t, 0.3, 0.001)


def _corner_curve(s, radius=0.05, s_bend=0.20, theta0=0.3, turn=-math.pi / 2):
    """Hinge and theta at arc length s of a line / arc / line (a rounded corner)."""
    grid = np.linspace(0.0, s, 4001)
    length = radius * abs(turn)
    kappa = turn / length
    theta = np.where(grid < s_bend, theta0,
                     np.where(grid < s_bend + length, theta0 + kappa * (grid - s_bend),
                              theta0 + turn))
    step = grid[1] - grid[0]
    u = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    xy = np.sum(0.5 * (u[1:] + u[:-1]), axis=0) * step
    return xy, float(theta[-1])


def test_smoother_recovers_a_flat_line():
    rng = np.random.default_rng(0)
    track = HingeTrack()
    theta = 0.7
    for s in np.arange(0.10, 0.40, 0.03):
        h = s * np.array([math.cos(theta), math.sin(theta)])
        track.add(s, h + 0.001 * rng.standard_normal(2), 0.0014)
    fit = track.fit()
    # Stated error: 1.5 deg with 1 mm hinge noise and 3 cm spacing.
    assert abs(wrap_angle(fit.theta - theta)) < math.radians(1.5)
    assert abs(fit.curvature) < 2.0
    # The endpoint's sigma is wider (the curvature prior allows a turn within
    # the last segment) but bounded.
    assert fit.sigma < math.radians(10.0)


def test_smoother_follows_a_corner_within_stated_error():
    # A 5 cm corner turning 90 deg, hinges every 2 cm with 1 mm noise: the
    # smoother's theta at the newest hinge has an rms error below 8 deg over
    # 20 runs and the whole track (the lag through the bend included; measured
    # 5.8 deg), and below 6 deg rms once the track is straight again for 8 cm
    # (measured 5.1 deg).
    rng = np.random.default_rng(1)
    errors, settled = [], []
    for _ in range(20):
        track = HingeTrack()
        for s in np.arange(0.10, 0.50, 0.02):
            h, theta = _corner_curve(s)
            track.add(s, h + 0.001 * rng.standard_normal(2), 0.0014)
            fit = track.fit()
            if fit is None:
                continue
            err = wrap_angle(fit.theta - theta)
            errors.append(err)
            if s > 0.20 + 0.05 * math.pi / 2 + 0.08:
                settled.append(err)
    assert math.degrees(math.sqrt(np.mean(np.square(errors)))) < 8.0
    assert math.degrees(math.sqrt(np.mean(np.square(settled)))) < 6.0


def test_track_fuses_unresolved_samples_and_validates():
    track = HingeTrack(HingeTrackConfig(min_spacing=0.004, resolve_sigmas=2.0))
    track.add(0.10, [0.0, 0.0], 0.002)
    # 3 mm further in s, but 2 x hypot(2, 1) mm = 4.5 mm resolve it: fused by
    # inverse variance (weights 1/4 and 1 per mm^2).
    track.add(0.103, [0.005, 0.0], 0.001)
    assert len(track) == 1
    s, h, sd = track.samples[0]
    assert s == pytest.approx(0.1024) and h[0] == pytest.approx(0.004)
    assert sd == pytest.approx(1.0 / math.sqrt(1 / 0.002 ** 2 + 1 / 0.001 ** 2))
    # Nothing peeled between (the rotation back): fused whatever the gap.
    track.add(0.2, [0.1, 0.0], sd, same_hinge=True)
    assert len(track) == 1 and track.samples[0][0] == pytest.approx(0.5 * (0.1024 + 0.2))
    # Resolved: a second sample and a chord.
    track.add(0.3, [0.25, 0.0], 0.001)
    assert len(track) == 2 and track.fit() is not None
    with pytest.raises(ValueError):
        track.add(0.2, [math.inf, 0.0], 0.001)
    with pytest.raises(ValueError):
        HingeTrackConfig(window=1)


def test_rotation_update_pins_hinge_and_r():
    rng = np.random.default_rng(3)
    truth = np.array([0.05, 0.02, 0.2, 0.2 + math.pi / 2, 0.23])
    pf = ParticleFilter(FilterConfig(num_particles=2000), rng)
    initialize(pf, StepObservation(tip_position(truth), expected_beta(truth)))
    assert np.std(pf.particles[:, R]) > 0.01        # the prior: r within 2 cm
    dphi = -math.pi / 6
    after = rotate_transition(truth, dphi)
    filter_step(pf, Action.rotate(dphi), ('F1', 'F2'), False,
                StepObservation(tip_position(after), expected_beta(after)))
    est = pf.estimate()
    # Exact tips: r and the hinge within 2 mm (the prior was 2 cm wide).
    assert abs(est.r - truth[R]) < 0.002
    assert math.hypot(est.mean[HX] - truth[HX], est.mean[HY] - truth[HY]) < 0.002
    assert len(pf._track) == 1


def test_rotation_update_off_leaves_r_to_the_prior():
    rng = np.random.default_rng(3)
    truth = np.array([0.05, 0.02, 0.2, 0.2 + math.pi / 2, 0.23])
    pf = ParticleFilter(FilterConfig(num_particles=2000, rotation_update=False), rng)
    initialize(pf, StepObservation(tip_position(truth), expected_beta(truth)))
    dphi = -math.pi / 6
    after = rotate_transition(truth, dphi)
    filter_step(pf, Action.rotate(dphi), ('F1', 'F2'), False,
                StepObservation(tip_position(after), expected_beta(after)))
    assert abs(pf.estimate().r - truth[R]) > 0.005      # one tip cannot see r


def _turn_about(tip, centre, dphi):
    c, s = math.cos(dphi), math.sin(dphi)
    v = np.asarray(tip) - centre
    return centre + np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


@pytest.mark.parametrize('error', [(0.0, 0.0), (0.01, 0.0), (0.0, 0.01), (-0.007, -0.007)])
@pytest.mark.parametrize('dphi', [math.radians(-30.0), math.radians(12.0)])
def test_path_fit_measures_the_angle_turned_about_the_true_hinge(error, dphi):
    # The arm turns about a wrong centre and the strap stays taut: the tip runs
    # on the true circle and ends on the ray through the nominal end point.
    hinge, r, phi0 = np.array([0.05, -0.02]), 0.2, math.radians(100.0)
    t0 = hinge + r * np.array([math.cos(phi0), math.sin(phi0)])
    end = _turn_about(t0, hinge + np.asarray(error), dphi)
    a, b = t0 - hinge, end - hinge
    turned = math.atan2(a[0] * b[1] - a[1] * b[0], a @ b)
    angles = phi0 + turned * np.linspace(0.0, 1.0, 200)
    path = hinge + r * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    t1 = path[-1].copy()
    # 0.1 mm scatter (seeded) on 200 samples: the angle is found within 0.3 deg
    # (the centre of a 12 deg arc of 0.2 m is known to about a millimetre).
    path += 1e-4 * np.random.default_rng(3).standard_normal(path.shape)
    fitted, std = hinge_track_rotation(path, t0, t1, dphi)
    assert abs(math.degrees(fitted - turned)) < 0.3
    assert 0.0 < std < math.radians(0.3)
    if error != (0.0, 0.0) and abs(dphi) > 0.5:
        # An exploration about a centre 1 cm off: the commanded angle is further off.
        assert abs(fitted - turned) < abs(dphi - turned)


def _arc_path(rng, hinge, r, phi0, turned, n, std, corr):
    """Tips on the arc with AR(1) radial errors (std, lag-1 correlation corr)."""
    angles = phi0 + turned * np.linspace(0.0, 1.0, n)
    error = np.empty(n)
    error[0] = std * rng.standard_normal()
    for i in range(1, n):
        error[i] = corr * error[i - 1] + std * math.sqrt(1 - corr * corr) * rng.standard_normal()
    radius = r + error
    return hinge + radius[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)


@pytest.mark.parametrize('corr, high', [(0.0, 1.2), (0.9, 1.5), (0.97, 2.2)])
def test_path_fit_std_matches_monte_carlo(corr, high):
    # White scatter, and errors correlated over 10 and 30 of 200 samples (a tautness
    # loop's slow error), 0.2 mm rms: the stated std follows the spread of the fitted
    # angle, rms z-score in [0.7, high] over 400 seeded paths. The fit absorbs the
    # slowest part of the error, so its residuals understate long correlations: up
    # to 2x at 30 samples (the stated limit of the AR(1) correction).
    rng = np.random.default_rng(11)
    hinge, r, phi0, turned = np.array([0.05, -0.02]), 0.2, math.radians(100.0), -0.5
    t0 = hinge + r * np.array([math.cos(phi0), math.sin(phi0)])
    t1 = hinge + r * np.array([math.cos(phi0 + turned), math.sin(phi0 + turned)])
    z = []
    for _ in range(400):
        fit = hinge_track_rotation(_arc_path(rng, hinge, r, phi0, turned, 200, 2e-4, corr),
                                   t0, t1, turned)
        assert fit is not None
        z.append((fit[0] - turned) / fit[1])
    assert 0.7 < math.sqrt(np.mean(np.square(z))) < high


def hinge_track_rotation(path, t0, t1, dphi):
    from velcro_estimator.hinge_track import rotation_from_path
    return rotation_from_path(path, t0, t1, dphi, sigma=2e-4)


def test_path_fit_refuses_what_is_no_arc_about_a_hinge():
    hinge, r = np.zeros(2), 0.2
    angles = np.linspace(1.5, 1.0, 100)
    arc = hinge + r * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    t0, t1 = arc[0], arc[-1]
    assert hinge_track_rotation(arc, t0, t1, -0.5) is not None
    assert hinge_track_rotation(arc[:3], t0, t1, -0.5) is None           # too few samples
    assert hinge_track_rotation(arc, t0, t1, 0.5) is None                # wrong sense
    assert hinge_track_rotation(arc, t0, t1, -1.5) is None               # far from commanded
    assert hinge_track_rotation(arc, t0, t1, -0.05) is None              # too short a turn
    wobbly = arc + 0.003 * np.random.default_rng(0).standard_normal(arc.shape)
    assert hinge_track_rotation(wobbly, t0, t1, -0.5) is None            # slack or peeling
    line = np.stack([np.linspace(0, 0.1, 50), np.zeros(50)], axis=1)
    assert hinge_track_rotation(line, line[0], line[-1], -0.5) is None   # collinear


def test_filter_step_rotates_by_the_executed_angle():
    hinge, r, phi = np.array([0.0, 0.0]), 0.2, math.radians(100.0)
    pf = ParticleFilter(FilterConfig(num_particles=300), np.random.default_rng(0))
    t0 = hinge + r * np.array([math.cos(phi), math.sin(phi)])
    initialize(pf, StepObservation(t0, phi - math.pi))
    before = pf.particles[:, PHI_COLUMN].copy()
    executed = math.radians(-27.0)
    t1 = hinge + r * np.array([math.cos(phi + executed), math.sin(phi + executed)])
    filter_step(pf, Action(0.0, 0.0, 1, math.radians(-30.0)), (), False,
                StepObservation(t1, phi + executed - math.pi, True, executed))
    turned = wrap_angle(pf.particles[:, PHI_COLUMN] - before)
    # process noise: process_phi_per_rad x |dphi| per particle, well under 1.5 deg.
    assert abs(math.degrees(np.median(turned) - executed)) < 1.5


def test_rotate_planar_turns_counter_clockwise_and_keeps_the_shape():
    np.testing.assert_allclose(rotate_planar([1.0, 0.0], math.pi / 2), [0.0, 1.0], atol=1e-15)
    rng = np.random.default_rng(3)
    vectors = rng.normal(size=(4, 2))
    turned = rotate_planar(vectors, 0.7)
    assert turned.shape == (4, 2)
    np.testing.assert_allclose(np.linalg.norm(turned, axis=1), np.linalg.norm(vectors, axis=1))
    for v, w in zip(vectors, turned):
        assert signed_angle(v, w) == pytest.approx(0.7)
