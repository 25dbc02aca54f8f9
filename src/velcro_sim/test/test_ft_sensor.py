# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The F/T sensor model: frames, torque at the offset, noise, bias, per-motion direction error."""

from dataclasses import replace
import math

import numpy as np
import pytest

from velcro_estimator.geometry import GeometryConfig, PlaneFrame, rpy_matrix
from velcro_sim.ft_sensor import FTSensor, FTSensorConfig

QUIET = FTSensorConfig(force_noise_std=0.0, torque_noise_std=0.0, direction_error_std=0.0,
                       force_bias=(0.0, 0.0, 0.0))
GEOMETRY = GeometryConfig(tool_offset=(0.0, 0.0, 0.15))
TOOL = rpy_matrix((0.3, -1.1, 2.0))          # an arbitrary tool orientation in base_frame


def test_force_is_the_plane_force_in_the_tool_frame_and_torque_at_the_offset():
    sensor = FTSensor(QUIET, GEOMETRY, np.random.default_rng(0))
    force, torque = sensor.sample((1.5, -2.0), TOOL, 0.0, 0.002)
    plane = PlaneFrame.from_geometry(GEOMETRY)
    in_base = TOOL @ force
    np.testing.assert_allclose(plane.vector_to_plane(in_base), [1.5, -2.0], atol=1e-12)
    # Perpendicular to the plane: nothing.
    assert abs(float(plane.rotation[:, 2] @ in_base)) < 1e-12
    np.testing.assert_allclose(torque, np.cross([0.0, 0.0, 0.15], force), atol=1e-12)
    flipped = FTSensor(QUIET, replace(GEOMETRY, force_sign=-1.0), np.random.default_rng(0))
    np.testing.assert_allclose(flipped.sample((1.5, -2.0), TOOL, 0.0, 0.002)[0], -force)


def test_white_noise_and_bias_statistics():
    config = FTSensorConfig(direction_error_std=0.0)
    sensor = FTSensor(config, GEOMETRY, np.random.default_rng(1))
    samples = np.array([np.concatenate(sensor.sample((0.0, 0.0), TOOL, 0.0, 0.002))
                        for _ in range(20000)])
    # Mean: the bias to 4 standard errors (0.2 / sqrt(20000) = 1.4 mN); std within 3 %.
    np.testing.assert_allclose(samples[:, :3].mean(axis=0), [0.3, -0.2, 0.4], atol=0.006)
    np.testing.assert_allclose(samples[:, 3:].mean(axis=0), 0.0, atol=3e-4)
    np.testing.assert_allclose(samples[:, :3].std(axis=0), 0.2, rtol=0.03)
    np.testing.assert_allclose(samples[:, 3:].std(axis=0), 0.01, rtol=0.03)


def _direction(sensor, speed):
    force, _ = sensor.sample((0.0, 5.0), np.eye(3), speed, 0.002)
    v = PlaneFrame.from_geometry(GEOMETRY).vector_to_plane(force)
    return math.atan2(v[1], v[0]) - math.pi / 2


def test_direction_error_is_constant_per_motion_and_redrawn_after_rest():
    config = replace(QUIET, direction_error_std=math.radians(1.0))
    sensor = FTSensor(config, GEOMETRY, np.random.default_rng(2))
    errors = []
    for motion in range(300):
        # A motion: 50 ticks moving, then 50 ticks (0.1 s) at rest.
        during = [_direction(sensor, 0.02) for _ in range(50)]
        assert max(during) - min(during) < 1e-12            # averaging cannot remove it
        errors.append(during[0])
        rest = [_direction(sensor, 0.0) for _ in range(50)]
        assert rest[0] == pytest.approx(during[0], abs=1e-12)
    assert sensor.motions == 300
    errors = np.degrees(errors)
    assert len(set(np.round(errors, 12))) == 300
    # N(0, 1 deg): the sample std of 300 draws lies within 15 % of 1 deg.
    assert abs(errors.std() - 1.0) < 0.15 and abs(errors.mean()) < 0.2
    # A short pause (below rest_duration) is the same motion.
    before = _direction(sensor, 0.02)
    for _ in range(10):
        _direction(sensor, 0.0)
    assert _direction(sensor, 0.02) == pytest.approx(before, abs=1e-12)


def test_seeded_and_validated():
    a = FTSensor(FTSensorConfig(), GEOMETRY, np.random.default_rng(5))
    b = FTSensor(FTSensorConfig(), GEOMETRY, np.random.default_rng(5))
    for _ in range(10):
        fa, ta = a.sample((1.0, 2.0), TOOL, 0.01, 0.002)
        fb, tb = b.sample((1.0, 2.0), TOOL, 0.01, 0.002)
        np.testing.assert_array_equal(fa, fb)
        np.testing.assert_array_equal(ta, tb)
    with pytest.raises(ValueError, match='force_noise_std'):
        FTSensorConfig(force_noise_std=-0.1)
    with pytest.raises(ValueError, match='force_bias'):
        FTSensorConfig(force_bias=(0.0, math.nan, 0.0))
    with pytest.raises(ValueError, match='finite'):
        a.sample((math.inf, 0.0), TOOL, 0.0, 0.002)
