# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Strap model: eq. (3) closed form, rotation, measurement means, U (8), C (9)."""

import math

import numpy as np
import pytest

from velcro_estimator.strap_model import (
    Action, apply_action, CostWeights, expected_beta, HX, HY, path_cost, peel_increment,
    peel_transition, PHI, potential, psi, R, right_angle_theta, rotate_transition, THETA,
    tip_position, unstretched, wrap_angle)


def _state(hx=0.0, hy=0.0, theta=0.0, phi=math.pi / 2, r=0.1):
    return np.array([hx, hy, theta, phi, r])


def _random_states(rng, n):
    X = np.empty((n, 5))
    X[:, HX] = rng.uniform(-1, 1, n)
    X[:, HY] = rng.uniform(-1, 1, n)
    X[:, THETA] = rng.uniform(-math.pi, math.pi, n)
    X[:, PHI] = X[:, THETA] + rng.uniform(math.radians(10), math.radians(170), n)
    X[:, R] = rng.uniform(0.05, 0.6, n)
    return X


def test_constants_and_shapes():
    assert (HX, HY, THETA, PHI, R) == (0, 1, 2, 3, 4)
    X = np.zeros((3, 4, 5))
    X[..., R] = 0.1
    assert peel_transition(X, 0.3, 0.01).shape == (3, 4, 5)
    assert tip_position(X).shape == (3, 4, 2)
    assert expected_beta(X).shape == (3, 4)


def test_action_validation():
    a = Action(alpha=0.5, d=0.01, s=0, dphi=0.0)
    assert a.is_peeling
    assert Action.rotate(0.2).s == 1 and not Action.rotate(0.2).is_peeling
    with pytest.raises(AttributeError):
        a.d = 0.2
    for bad in ({'d': -0.01}, {'alpha': math.nan}, {'dphi': math.inf}, {'s': 2},
                {'s': True}, {'d': 'x'}):
        with pytest.raises(ValueError):
            Action(**bad)


def test_flat_transition_satisfies_eq3_exactly():
    rng = np.random.default_rng(3)
    X = _random_states(rng, 2000)
    alpha = X[:, THETA] + rng.uniform(0.2, 1.2, len(X))
    d = rng.uniform(0.001, 0.03, len(X))
    Y = peel_transition(X, alpha, d)
    dr = Y[:, R] - X[:, R]
    moved = dr > 0
    assert moved.mean() > 0.5
    # eq. (3): r u(phi) + d u(alpha) = dr u(theta) + r' u(phi') and H' = H + dr u(theta)
    lhs_x = X[:, R] * np.cos(X[:, PHI]) + d * np.cos(alpha)
    lhs_y = X[:, R] * np.sin(X[:, PHI]) + d * np.sin(alpha)
    rhs_x = dr * np.cos(X[:, THETA]) + Y[:, R] * np.cos(Y[:, PHI])
    rhs_y = dr * np.sin(X[:, THETA]) + Y[:, R] * np.sin(Y[:, PHI])
    np.testing.assert_allclose(lhs_x[moved], rhs_x[moved], atol=1e-9)
    np.testing.assert_allclose(lhs_y[moved], rhs_y[moved], atol=1e-9)
    np.testing.assert_allclose(Y[:, HX], X[:, HX] + dr * np.cos(X[:, THETA]), atol=1e-12)
    np.testing.assert_allclose(Y[:, HY], X[:, HY] + dr * np.sin(X[:, THETA]), atol=1e-12)
    np.testing.assert_array_equal(Y[:, THETA], X[:, THETA])
    # The new tip equals the old tip moved by d along alpha (taut, inextensible).
    tip = tip_position(X) + np.stack((d * np.cos(alpha), d * np.sin(alpha)), axis=-1)
    np.testing.assert_allclose(tip_position(Y)[moved], tip[moved], atol=1e-9)


def test_flat_transition_matches_brute_force_root():
    # The hinge advance along a flat surface found by bisection on |E - H(s)| = r + s.
    from scipy.optimize import brentq
    X = _state(hx=0.02, hy=-0.01, theta=0.4, phi=0.4 + 1.3, r=0.17)
    alpha, d = 0.4 + 0.9, 0.012
    tip = tip_position(X) + d * np.array([math.cos(alpha), math.sin(alpha)])
    u = np.array([math.cos(0.4), math.sin(0.4)])
    f = lambda s: np.linalg.norm(tip - (X[:2] + s * u)) - (X[R] + s)  # noqa: E731
    s_true = brentq(f, 0.0, 0.5, xtol=1e-15)
    Y = peel_transition(X, alpha, d)
    assert Y[R] - X[R] == pytest.approx(s_true, abs=1e-12)


def test_quarter_angle_keeps_phi_and_peels_d_over_sqrt2():
    for theta in (-1.0, 0.0, 0.3, 2.5):
        for r in (0.1, 0.35, 0.6):
            X = _state(theta=theta, phi=theta + math.pi / 2, r=r)
            d = 0.01
            Y = peel_transition(X, theta + math.pi / 4, d)
            assert wrap_angle(Y[PHI] - X[PHI]) == pytest.approx(0.0, abs=1e-12)
            assert Y[R] - X[R] == pytest.approx(d / math.sqrt(2.0), abs=1e-12)


def test_degenerate_denominator_and_slack():
    # Peeled part lying straight back along the surface (phi = theta + pi): the
    # denominator v.u(theta) + r vanishes; no division by zero, no peel.
    X = _state(theta=0.0, phi=math.pi, r=0.1)
    with np.errstate(all='raise'):
        Y = peel_transition(X, math.pi / 2, 0.01)
        dr, _, _ = peel_increment(X, math.pi / 2, 0.01)
    assert np.all(np.isfinite(Y))
    assert float(dr) == 0.0
    assert Y[R] == X[R]
    # A move towards the hinge gives slack: no peel, H and r unchanged.
    X = _state(theta=0.0, phi=math.pi / 2, r=0.1)
    Y = peel_transition(X, -math.pi / 2, 0.02)
    assert Y[R] == X[R] and Y[HX] == X[HX] and Y[HY] == X[HY]
    assert Y[PHI] == pytest.approx(math.pi / 2)
    # max_dr caps the peel.
    Y = peel_transition(_state(), math.pi / 4, 0.01, max_dr=0.001)
    assert Y[R] - 0.1 == pytest.approx(0.001)


def test_rotation_and_apply_action():
    X = _state(hx=0.1, hy=0.2, theta=0.3, phi=1.9, r=0.2)
    Y = rotate_transition(X, -math.pi / 4)
    assert Y[PHI] == pytest.approx(1.9 - math.pi / 4)
    assert Y[HX] == X[HX] and Y[HY] == X[HY] and Y[R] == X[R] and Y[THETA] == X[THETA]
    np.testing.assert_allclose(apply_action(X, Action.rotate(0.2)), rotate_transition(X, 0.2))
    np.testing.assert_allclose(apply_action(X, Action.peel(0.5, 0.01)),
                               peel_transition(X, 0.5, 0.01))
    # The tip stays at distance r from the fixed hinge.
    assert np.linalg.norm(tip_position(Y) - Y[:2]) == pytest.approx(0.2)


def test_measurement_means_and_wrap():
    X = _state(hx=1.0, hy=2.0, phi=math.pi / 2, r=0.5)
    np.testing.assert_allclose(tip_position(X), [1.0, 2.5], atol=1e-15)
    assert expected_beta(X) == pytest.approx(-math.pi / 2)


def test_wrap_angle_convention():
    """One convention, (-pi, pi]: both boundaries map to pi; scalars stay floats."""
    for angle in (math.pi, -math.pi, 3 * math.pi, -3 * math.pi, np.float64(-math.pi)):
        w = wrap_angle(angle)
        assert type(w) is float
        assert w == pytest.approx(math.pi, abs=1e-15)
    assert wrap_angle(-math.pi) == math.pi and wrap_angle(math.pi) == math.pi
    assert wrap_angle(0) == 0.0 and type(wrap_angle(0)) is float
    assert wrap_angle(2.0 * math.pi + 0.25) == pytest.approx(0.25, abs=1e-15)
    assert wrap_angle(-2.0 * math.pi - 0.25) == pytest.approx(-0.25, abs=1e-15)
    # The float next to pi is (just) more than half a turn: it wraps to about -pi.
    assert wrap_angle(np.nextafter(math.pi, 4.0)) == pytest.approx(-math.pi, abs=1e-15)
    assert wrap_angle(np.nextafter(-math.pi, 0.0)) == np.nextafter(-math.pi, 0.0)
    assert math.isnan(wrap_angle(math.nan))
    with np.errstate(invalid='ignore'):
        assert math.isnan(wrap_angle(math.inf))


def test_wrap_angle_arrays():
    """Arrays keep their shape, land in (-pi, pi], match cos/sin and keep inside values."""
    a = np.concatenate([np.linspace(-20.0, 20.0, 1001), np.pi * np.arange(-7.0, 8.0)])
    w = wrap_angle(a)
    assert isinstance(w, np.ndarray) and w.shape == a.shape
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    # Odd multiples of pi all map to pi, even ones to 0.
    odd = np.pi * np.arange(-7.0, 8.0, 2.0)
    np.testing.assert_allclose(wrap_angle(odd), math.pi, atol=1e-14)
    inside = a[(a > -math.pi) & (a <= math.pi)]
    np.testing.assert_array_equal(wrap_angle(inside), inside)
    grid = wrap_angle(np.array([[math.pi, -math.pi], [math.nan, 7.0]]))
    assert grid.shape == (2, 2) and grid[0, 0] == grid[0, 1] == math.pi
    assert math.isnan(grid[1, 0]) and grid[1, 1] == pytest.approx(7.0 - 2.0 * math.pi)
    # Scalars and arrays agree, element by element.
    np.testing.assert_array_equal([wrap_angle(float(x)) for x in a], w)


def test_potential():
    assert potential(math.pi / 2, 0.0) == pytest.approx(1.0)
    assert potential(math.pi / 2 + 0.3, 0.0) == pytest.approx(1.09)
    assert potential(math.pi / 2 + 0.3 + 2 * math.pi, 4 * math.pi) == pytest.approx(1.09)
    assert potential(0.0, 0.0) == pytest.approx(1.0 + (math.pi / 2) ** 2)


def _flat_full_obs_path(theta=0.4, total=0.5, step=0.00707):
    X = _state(theta=theta, phi=theta + math.pi / 2, r=0.1)
    states = [X]
    while states[-1][R] < 0.1 + total - 1e-12:
        d = min(step, 0.1 + total - states[-1][R]) * math.sqrt(2.0)
        states.append(peel_transition(states[-1], theta + math.pi / 4, d))
    return np.array(states)


def test_cost_full_obs_flat_is_50():
    states = _flat_full_obs_path()
    assert states[-1, R] - states[0, R] == pytest.approx(0.5, abs=1e-9)
    assert path_cost(states, 0) == pytest.approx(50.0, abs=1e-6)
    assert path_cost(states, 0, CostWeights(c1_per_cm=2.0)) == pytest.approx(100.0, abs=1e-6)


def test_cost_segments_integrate_exactly():
    # Peeling 1 cm with psi linear from 0 to 0.4: int (1 + psi^2) = 1 + 0.4^2 / 3.
    a = _state(theta=0.0, phi=math.pi / 2, r=0.1)
    b = _state(theta=0.0, phi=math.pi / 2 + 0.4, r=0.11)
    assert path_cost(np.array([a, b]), 0) == pytest.approx(1.0 + 0.16 / 3.0)
    # Sub-sampling a linear path gives the same value (exact per segment).
    fine = np.linspace(a, b, 17)
    assert path_cost(fine, 0) == pytest.approx(1.0 + 0.16 / 3.0)
    # Rotation from psi = -pi/4 to 0: |dpsi| + |psi1^3 - psi0^3| / 3.
    p0 = -math.pi / 4
    a = _state(theta=0.2, phi=0.2 + math.pi / 2 + p0)
    b = _state(theta=0.2, phi=0.2 + math.pi / 2)
    expect = abs(p0) + abs(p0 ** 3) / 3.0
    assert path_cost(np.array([a, b]), 1) == pytest.approx(expect)
    assert path_cost(np.array([b, a]), 1) == pytest.approx(expect)
    assert path_cost(np.linspace(a, b, 9), 1) == pytest.approx(expect)
    assert path_cost(np.array([a, b]), 1, CostWeights(c2_per_rad=3.0)) == pytest.approx(
        3.0 * expect)
    # Rotation across the wrap-around of phi.
    a = _state(theta=math.pi / 2, phi=math.pi - 0.1)
    b = _state(theta=math.pi / 2, phi=-math.pi + 0.1)
    assert path_cost(np.array([a, b]), 1) == pytest.approx(0.2 + abs(0.1 ** 3 + 0.1 ** 3) / 3)


def test_cost_input_validation():
    with pytest.raises(ValueError):
        path_cost(np.zeros((3, 4)), 0)
    with pytest.raises(ValueError):
        path_cost(np.zeros((3, 5)), 2)
    with pytest.raises(ValueError):
        CostWeights(c1_per_cm=-1.0)
    assert path_cost(np.zeros((1, 5)), 0) == 0.0


def test_right_angle_theta_is_psi_zero_and_wrapped():
    phi = np.array([-3.1, -1.0, 0.0, 1.5, 3.1])
    theta = right_angle_theta(phi)
    np.testing.assert_allclose(psi(phi, theta), 0.0, atol=1e-12)
    assert np.all((theta > -np.pi) & (theta <= np.pi))


def test_unstretched_maps_a_stretched_tip_onto_the_inextensible_strap():
    hinge = np.array([0.1, 0.2])
    r, ea = 0.25, 300.0
    tension = np.array([0.0, 3.0, 12.0, -1.0])          # a negative reading: no stretch
    u = np.array([math.cos(math.radians(100.0)), math.sin(math.radians(100.0))])
    stretched = hinge + r * (1.0 + np.maximum(tension, 0.0) / ea)[:, None] * u
    np.testing.assert_allclose(unstretched(stretched, hinge, tension, ea),
                               np.tile(hinge + r * u, (4, 1)), atol=1e-15)
    # One point, one tension; EA = 0 is the paper's inextensible strap (unchanged).
    np.testing.assert_allclose(unstretched(stretched[2], hinge, 12.0, ea), hinge + r * u,
                               atol=1e-15)
    assert np.array_equal(unstretched(stretched, hinge, tension, 0.0), stretched)
