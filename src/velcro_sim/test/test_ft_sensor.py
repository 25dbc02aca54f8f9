# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The F/T sensor model: frames, torque, noise, bias, direction error per motion and sample."""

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


def _plane_angle(sensor, speed=0.02, force=(0.0, 5.0)):
    """Return one sample's in-plane force direction [rad] and magnitude [N] (tool = base)."""
    f, _ = sensor.sample(force, np.eye(3), speed, 0.002)
    v = PlaneFrame.from_geometry(GEOMETRY).vector_to_plane(f)
    return math.atan2(v[1], v[0]), math.hypot(v[0], v[1])


def test_defaults_are_the_previous_sensor_bit_for_bit():
    # Regression against the sensor before the per-sample noises: the same formula and the
    # same random stream (one direction error per motion, six normals per sample).
    plane = PlaneFrame.from_geometry(GEOMETRY)
    config = FTSensorConfig()
    assert config.direction_noise_std == 0.0 and config.magnitude_noise_std == 0.0
    rng, ref = np.random.default_rng(9), np.random.default_rng(9)
    sensor = FTSensor(config, GEOMETRY, rng)
    offset = np.array([0.0, 0.0, 0.15])
    delta = 0.0
    for k in range(400):
        moving = (k // 100) % 2 == 0
        if moving and k % 100 == 0:
            delta = float(ref.normal(0.0, math.radians(1.0)))
        fx, fy = 1.0 + 1e-3 * k, -2.0
        c, s = math.cos(delta), math.sin(delta)
        expected = TOOL.T @ plane.vector_to_base((c * fx - s * fy, s * fx + c * fy))
        torque = np.cross(offset, expected)
        noise = ref.normal(0.0, 1.0, 6)
        expected = expected + np.array([0.3, -0.2, 0.4]) + 0.2 * noise[:3]
        torque = torque + np.zeros(3) + 0.01 * noise[3:]
        force, got_torque = sensor.sample((fx, fy), TOOL, 0.02 if moving else 0.0, 0.002)
        np.testing.assert_array_equal(force, expected)
        np.testing.assert_array_equal(got_torque, torque)
    assert rng.bit_generator.state == ref.bit_generator.state


def test_direction_noise_is_fresh_per_sample_with_the_configured_std():
    sigma = math.radians(2.0)
    config = replace(QUIET, direction_noise_std=sigma)
    sensor = FTSensor(config, GEOMETRY, np.random.default_rng(3))
    samples = np.array([_plane_angle(sensor) for _ in range(20000)])
    errors = samples[:, 0] - math.pi / 2
    # 20000 draws: the sample std within 3 % of sigma (its standard error is 0.5 %), the mean
    # within 0.06 deg (4 standard errors); consecutive samples differ; the magnitude is kept.
    assert np.std(errors) == pytest.approx(sigma, rel=0.03)
    assert abs(np.mean(errors)) < math.radians(0.06)
    assert np.all(np.diff(errors) != 0.0)
    np.testing.assert_allclose(samples[:, 1], 5.0, rtol=1e-12)
    assert sensor.direction_error == 0.0


def test_direction_noise_adds_to_the_per_motion_error():
    config = replace(QUIET, direction_error_std=math.radians(5.0),
                     direction_noise_std=math.radians(1.0))
    sensor = FTSensor(config, GEOMETRY, np.random.default_rng(4))
    errors = np.array([_plane_angle(sensor)[0] for _ in range(5000)]) - math.pi / 2
    delta = sensor.direction_error
    assert sensor.motions == 1 and abs(delta) > math.radians(0.5)
    # Within one motion: centred on the motion's delta (4 standard errors of 1 deg / sqrt(5000)),
    # spread by the per-sample std (within 5 %).
    assert abs(np.mean(errors) - delta) < 4.0 * math.radians(1.0) / math.sqrt(5000)
    assert np.std(errors) == pytest.approx(math.radians(1.0), rel=0.05)


def test_magnitude_noise_is_along_the_force_with_the_configured_std():
    config = replace(QUIET, magnitude_noise_std=0.3)
    sensor = FTSensor(config, GEOMETRY, np.random.default_rng(5))
    samples = np.array([_plane_angle(sensor, force=(3.0, 4.0)) for _ in range(20000)])
    # Direction exact; magnitude 5 N +- N(0, 0.3^2): std within 3 %, mean within 4 standard
    # errors (0.3 / sqrt(20000) = 2.1 mN).
    np.testing.assert_allclose(samples[:, 0], math.atan2(4.0, 3.0), atol=1e-12)
    assert np.std(samples[:, 1]) == pytest.approx(0.3, rel=0.03)
    assert abs(np.mean(samples[:, 1]) - 5.0) < 0.009
    # A zero force has no direction: it stays zero (the draw is still made).
    rng = np.random.default_rng(6)
    zero = FTSensor(config, GEOMETRY, rng)
    force, torque = zero.sample((0.0, 0.0), TOOL, 0.0, 0.002)
    np.testing.assert_array_equal(force, 0.0)
    ref = np.random.default_rng(6)
    ref.normal(size=7)
    assert rng.random() == ref.random()


def test_per_sample_noises_are_validated_and_parameters_in_degrees():
    from velcro_estimator import params
    with pytest.raises(ValueError, match='direction_noise_std'):
        FTSensorConfig(direction_noise_std=-0.01)
    with pytest.raises(ValueError, match='magnitude_noise_std'):
        FTSensorConfig(magnitude_noise_std=math.nan)
    config = params.from_params(FTSensorConfig, {'direction_noise_std_deg': 2.0,
                                                 'magnitude_noise_std': 0.1})
    assert config.direction_noise_std == pytest.approx(math.radians(2.0), rel=1e-15)
    assert config.magnitude_noise_std == 0.1
