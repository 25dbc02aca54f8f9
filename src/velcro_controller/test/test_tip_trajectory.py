# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Ruckig-timed tip paths: limits respected, endpoints exact."""

import math

import numpy as np
import pytest

from velcro_controller.tip_trajectory import PathLimits, TipTrajectory

LIMITS = PathLimits(velocity=0.05, acceleration=0.5, jerk=5.0)
DT = 0.002


def _sampled(traj):
    times = np.arange(0.0, traj.duration + DT, DT)
    return times, np.array([traj.at(t)[0] for t in times])


def _check_limits(points):
    # Finite differences of the tip: 1 % slack for the discretisation.
    vel = np.diff(points, axis=0) / DT
    acc = np.diff(vel, axis=0) / DT
    assert np.max(np.hypot(*vel.T)) <= LIMITS.velocity * 1.01
    # The arc's centripetal part is tiny at these speeds (v^2 / r = 0.025 m/s^2).
    assert np.max(np.hypot(*acc.T)) <= LIMITS.acceleration * 1.01 + 0.03


def test_line_respects_limits_and_ends_exactly():
    traj = TipTrajectory.line([0.1, 0.2], math.radians(30.0), 0.05, LIMITS)
    _, pts = _sampled(traj)
    _check_limits(pts)
    expected = np.array([0.1, 0.2]) + 0.05 * np.array([math.cos(math.radians(30)),
                                                       math.sin(math.radians(30))])
    np.testing.assert_allclose(traj.at(traj.duration)[0], expected, atol=1e-12)
    np.testing.assert_allclose(traj.at(10.0)[0], expected, atol=1e-12)
    assert traj.at(traj.duration)[1] == 1.0 and traj.at(0.0)[1] == 0.0
    # Time-optimal rest-to-rest: at least length / v_max.
    assert traj.duration >= 0.05 / LIMITS.velocity


def test_arc_keeps_the_radius_and_respects_limits():
    hinge = np.array([0.05, 0.0])
    start = hinge + 0.2 * np.array([0.0, 1.0])
    traj = TipTrajectory.arc(start, hinge, math.radians(-45.0), LIMITS)
    times, pts = _sampled(traj)
    np.testing.assert_allclose(np.hypot(*(pts - hinge).T), 0.2, atol=1e-12)
    _check_limits(pts)
    end = hinge + 0.2 * np.array([math.cos(math.radians(45)), math.sin(math.radians(45))])
    np.testing.assert_allclose(traj.at(traj.duration)[0], end, atol=1e-12)
    u, du, _ = traj.path_state(traj.duration / 2)
    assert 0.0 < u < traj.length and du <= LIMITS.velocity + 1e-9


def test_zero_length_and_bad_input():
    traj = TipTrajectory.line([0.0, 0.0], 0.0, 0.0, LIMITS)
    assert traj.duration == 0.0 and traj.at(0.0)[1] == 1.0
    with pytest.raises(ValueError):
        TipTrajectory.line([0.0, 0.0], math.nan, 0.01, LIMITS)
    with pytest.raises(ValueError, match='at the hinge'):
        TipTrajectory.arc([0.0, 0.0], [0.0, 0.0], 0.1, LIMITS)
    with pytest.raises(ValueError):
        PathLimits(velocity=-1.0)
