# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The simulated arm: rate-limited first-order tracking on the real UR5 model; bad commands."""

import math

import numpy as np
import pytest

from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig
from velcro_sim.arm_sim import ArmSim, ArmSimConfig

Q0 = np.array([1.6, -1.2, 1.6, -1.9, -1.57, 0.0])


@pytest.fixture(scope='module')
def arm():
    return ArmModel(GeometryConfig())


def test_tracks_within_the_scaled_velocity_limits(arm):
    sim = ArmSim(arm, ArmSimConfig(velocity_scale=0.5, time_constant=0.01), Q0)
    limit = 0.5 * arm.velocity_limit
    np.testing.assert_allclose(sim.velocity_limit, limit)
    assert np.all(limit >= 1.5)                  # UR5: 3.15-3.2 rad/s
    target = Q0 + np.array([0.8, -0.3, 0.5, 0.0, 0.2, -1.0])
    assert sim.command(target) is None
    dt = 0.002
    previous = sim.q
    for _ in range(1000):
        q = sim.step(dt)
        assert np.all(np.abs(q - previous) <= limit * dt * (1 + 1e-12))
        # First order: never past the target.
        assert np.all((target - q) * (target - Q0) >= -1e-15)
        previous = q
    np.testing.assert_allclose(sim.q, target, atol=1e-9)
    # The largest step (1.0 rad, wrist 3 at 1.6 rad/s) takes at least 0.625 s.
    sim2 = ArmSim(arm, ArmSimConfig(), Q0)
    sim2.command(target)
    for _ in range(300):          # 0.6 s
        sim2.step(dt)
    assert abs(sim2.q[5] - target[5]) > 0.0


def test_small_steps_follow_the_time_constant(arm):
    sim = ArmSim(arm, ArmSimConfig(time_constant=0.05), Q0)
    sim.command(Q0 + 0.01)
    for _ in range(25):           # 0.05 s at dt = 2 ms: 1 - (1 - 0.04)^25 = 64 %
        sim.step(0.002)
    np.testing.assert_allclose(sim.q - Q0, 0.01 * (1 - 0.96 ** 25), rtol=1e-9)


@pytest.mark.parametrize('bad, reason', [
    ([0.1] * 5, 'expected 6'),
    ([0.1, 0.2, math.nan, 0.0, 0.0, 0.0], 'NaN'),
    ([0.1, 0.2, math.inf, 0.0, 0.0, 0.0], 'NaN/Inf'),
    ([0.1, 0.2, 4.0, 0.0, 0.0, 0.0], 'elbow_joint'),
    ('abc', 'not a list'),
])
def test_bad_commands_are_ignored_and_counted(arm, bad, reason):
    sim = ArmSim(arm, ArmSimConfig(), Q0)
    good = Q0 + 0.1
    assert sim.command(good) is None
    message = sim.command(bad)
    assert message is not None and reason in message
    assert sim.rejected == 1 and sim.accepted == 1
    np.testing.assert_array_equal(sim.target, good)
    for _ in range(200):
        sim.step(0.002)
    np.testing.assert_allclose(sim.q, good, atol=1e-9)


def test_invalid_setup(arm):
    with pytest.raises(ValueError, match='velocity_scale'):
        ArmSimConfig(velocity_scale=0.0)
    with pytest.raises(ValueError, match='initial configuration'):
        ArmSim(arm, ArmSimConfig(), [0.0, math.nan, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match='dt'):
        ArmSim(arm, ArmSimConfig(), Q0).step(0.0)
