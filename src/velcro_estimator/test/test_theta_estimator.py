# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Auxiliary theta estimator: PCA line fit, weighted LSQ arc fit, selection."""

import math

import numpy as np
import pytest

from velcro_estimator.strap_model import wrap_angle
from velcro_estimator.theta_estimator import (
    ARC, fit_circle, LINE, ThetaEstimator, ThetaFitConfig)


def _line_track(rng, theta, n=15, step=0.007, noise=0.001, start=(0.05, -0.02)):
    s = np.arange(n) * step
    pts = np.asarray(start) + s[:, None] * np.array([math.cos(theta), math.sin(theta)])
    return pts + noise * rng.standard_normal(pts.shape)


def _arc_track(rng, center, radius, a0, turn, n=15, step=0.007, noise=0.0005):
    ang = a0 + turn * np.arange(n) * step / radius
    pts = np.asarray(center) + radius * np.column_stack((np.cos(ang), np.sin(ang)))
    tangent = ang[-1] + turn * math.pi / 2
    return pts + noise * rng.standard_normal(pts.shape), tangent


def _estimator(pts, **cfg):
    est = ThetaEstimator(ThetaFitConfig(**cfg))
    for p in pts:
        est.add(p)
    return est


def test_needs_two_points():
    est = ThetaEstimator()
    assert est.fit() is None
    est.add([0.0, 0.0])
    assert est.fit() is None
    est.add([0.0, 0.0])
    assert est.fit() is None            # no spread: direction undefined
    est.add([0.01, 0.0])
    fit = est.fit()
    assert fit is not None and fit.model == LINE
    assert fit.theta == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('theta', [-2.8, -1.0, 0.0, 0.7, 2.0, 3.1])
def test_line_direction_recovered_and_oriented(theta):
    rng = np.random.default_rng(11)
    pts = _line_track(rng, theta)
    fit = _estimator(pts, decay=0.9).fit()
    assert fit.model == LINE
    err = abs(wrap_angle(fit.theta - theta))
    assert err < math.radians(3.0)                      # oriented older -> newer
    assert fit.sigma >= ThetaFitConfig().sigma_floor
    assert err < 4.0 * fit.sigma                        # sigma is honest


def test_line_sigma_grows_with_noise_and_has_floor():
    rng = np.random.default_rng(5)
    clean = _estimator(_line_track(rng, 0.3, noise=0.0)).fit()
    noisy = _estimator(_line_track(rng, 0.3, noise=0.004)).fit()
    assert clean.sigma == pytest.approx(ThetaFitConfig().sigma_floor) or clean.sigma > 0
    assert noisy.sigma > clean.sigma
    assert clean.sigma >= ThetaFitConfig().sigma_floor


@pytest.mark.parametrize('radius,turn', [(0.25, -1.0), (0.04, -1.0), (0.3, 1.0)])
def test_arc_radius_centre_and_tangent_recovered(radius, turn):
    rng = np.random.default_rng(7)
    center = (0.1, -0.2)
    step = 0.007 if radius > 0.1 else 0.004
    pts, tangent = _arc_track(rng, center, radius, a0=1.0, turn=turn, n=25, step=step,
                              noise=0.0003)
    fit = _estimator(pts, decay=0.95, point_noise=0.0005).fit()
    assert fit.model == ARC
    assert fit.radius == pytest.approx(radius, rel=0.08)
    assert np.linalg.norm(np.asarray(fit.center) - center) < 0.1 * radius
    assert abs(wrap_angle(fit.theta - tangent)) < math.radians(3.0)
    assert fit.turn == turn
    assert fit.curvature == pytest.approx(turn / fit.radius)


def test_arc_tangent_at_projection_of_current_hinge():
    rng = np.random.default_rng(8)
    pts, _ = _arc_track(rng, (0.0, 0.0), 0.2, a0=0.0, turn=1.0, n=20, noise=0.0)
    est = _estimator(pts, decay=0.95)
    q = 1.1 * 0.2 * np.array([math.cos(0.9), math.sin(0.9)])   # off the circle
    fit = est.fit(current_hinge=q)
    assert fit.model == ARC
    assert fit.theta == pytest.approx(0.9 + math.pi / 2, abs=1e-6)


def test_noisy_line_is_not_mistaken_for_an_arc():
    wrong = 0
    for seed in range(20):
        rng = np.random.default_rng(100 + seed)
        fit = _estimator(_line_track(rng, 0.5, noise=0.0015)).fit()
        wrong += fit.model == ARC
    assert wrong <= 2


def test_collinear_points_give_no_circle():
    pts = np.column_stack((np.linspace(0, 0.1, 10), np.zeros(10)))
    assert fit_circle(pts, np.ones(10)) is None
    fit = _estimator(pts).fit()
    assert fit.model == LINE and fit.theta == pytest.approx(0.0, abs=1e-12)


def test_decay_follows_a_corner():
    # Straight along x, then straight along -y after a sharp turn: with decaying
    # weights the fit follows the newer segment.
    a = np.column_stack((np.linspace(0, 0.1, 15), np.zeros(15)))
    b = np.column_stack((np.full(10, 0.1), -np.linspace(0.007, 0.07, 10)))
    fit = _estimator(np.vstack((a, b)), decay=0.6).fit()
    assert abs(wrap_angle(fit.theta + math.pi / 2)) < math.radians(10)


def test_history_precision_and_replace():
    est = ThetaEstimator(ThetaFitConfig(max_history=3))
    est.add([0.0, 0.0])
    est.add([0.01, 0.0])
    est.add([0.02, 0.5], std=10.0)          # a wild but very uncertain sample
    fit = est.fit(current_hinge=[0.02, 0.0])
    assert abs(fit.theta) < math.radians(5)
    est.add([0.02, 0.0], replace=True)
    assert len(est) == 3
    np.testing.assert_allclose(est.points[-1], [0.02, 0.0])
    est.add([0.03, 0.0])
    assert len(est) == 3                    # max_history
    with pytest.raises(ValueError):
        est.add([math.nan, 0.0])
    with pytest.raises(ValueError):
        est.add([0.0, 0.0], std=-1.0)


def test_config_validation():
    for bad in ({'decay': 0.0}, {'decay': 1.5}, {'max_history': 1}, {'point_noise': 0.0},
                {'sigma_floor': -1.0}, {'arc_margin': 0.0},
                {'max_radius': 0.01},
                {'min_arc_points': 2}, {'gauss_newton_iterations': -1},
                {'decay': math.nan}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            ThetaFitConfig(**bad)


def test_decay_by_arc_length_follows_a_corner_with_dense_samples():
    # Dense samples (1 mm apart) along x, then along -y: per-sample decay would
    # need many samples; with decay_length the newer 3 cm dominate.
    a = np.column_stack((np.linspace(0, 0.1, 101), np.zeros(101)))
    b = np.column_stack((np.full(30, 0.1), -np.linspace(0.001, 0.03, 30)))
    pts = np.vstack((a, b))
    s = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    est = ThetaEstimator(ThetaFitConfig(decay=1.0, max_history=200, decay_length=0.005))
    for p, si in zip(pts, s):
        est.add(p, s=si)
    fit = est.fit()
    assert abs(wrap_angle(fit.theta + math.pi / 2)) < math.radians(10)
    with pytest.raises(ValueError):
        est.add([0.0, 0.0], s=math.nan)


def test_uncertain_samples_give_larger_sigma():
    rng = np.random.default_rng(4)
    pts = _line_track(rng, 0.2, n=6, noise=0.0)
    sure = ThetaEstimator(ThetaFitConfig(noise_scale=1.0))
    unsure = ThetaEstimator(ThetaFitConfig(noise_scale=1.0))
    for p in pts:
        sure.add(p, std=0.0005)
        unsure.add(p, std=0.01)
    assert unsure.fit().sigma > 3.0 * sure.fit().sigma
    assert unsure.fit().theta == pytest.approx(sure.fit().theta, abs=1e-9)
