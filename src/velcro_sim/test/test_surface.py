# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Tests of velcro_sim.surface: segment geometry, continuity, tilt, extensions."""

import math

import numpy as np
import pytest

from velcro_sim.surface import ArcSegment, LineSegment, Surface

TOL = 1e-12


def test_line_points_and_length():
    surface = Surface([LineSegment(0.3), LineSegment(0.2)])
    assert surface.length == pytest.approx(0.5, abs=TOL)
    s = np.array([0.0, 0.1, 0.3, 0.45])
    np.testing.assert_allclose(surface.point(s), np.stack([s, 0 * s], axis=-1), atol=TOL)
    np.testing.assert_allclose(surface.tangent_angle(s), 0.0, atol=TOL)
    np.testing.assert_allclose(surface.curvature(s), 0.0, atol=TOL)


@pytest.mark.parametrize('radius, angle', [(0.1, -math.pi / 2), (0.25, math.radians(40.0)),
                                           (0.06, math.radians(-150.0)), (1.0, 0.3)])
def test_arc_endpoint_and_circle(radius, angle):
    surface = Surface([ArcSegment(radius, angle)])
    k = math.copysign(1.0 / radius, angle)
    assert surface.length == pytest.approx(radius * abs(angle), abs=TOL)
    # Closed-form end of an arc starting at the origin heading +x.
    end = np.array([math.sin(angle) / k, (1.0 - math.cos(angle)) / k])
    np.testing.assert_allclose(surface.point(surface.length), end, atol=TOL)
    assert float(surface.tangent_angle(surface.length)) == pytest.approx(angle, abs=TOL)
    # Every point is at distance radius from the centre (0, 1/k).
    s = np.linspace(0.0, surface.length, 101)
    dist = np.linalg.norm(surface.point(s) - np.array([0.0, 1.0 / k]), axis=-1)
    np.testing.assert_allclose(dist, radius, atol=TOL)
    np.testing.assert_allclose(surface.curvature(s[:-1]), k, atol=TOL)


def test_convex_bends_away_from_free_side_and_concave_towards_it():
    convex = Surface([LineSegment(0.1), ArcSegment(0.2, -0.5)])
    concave = Surface([LineSegment(0.1), ArcSegment(0.2, 0.5)])
    s = np.linspace(0.11, 0.19, 9)
    assert np.all(convex.point(s)[:, 1] < 0.0)
    assert np.all(concave.point(s)[:, 1] > 0.0)
    assert np.all(convex.curvature(s) < 0.0)
    assert np.all(concave.curvature(s) > 0.0)


def _chain():
    return Surface([LineSegment(0.15), ArcSegment(0.25, math.radians(-40.0)),
                    ArcSegment(0.25, math.radians(40.0)), ArcSegment(0.05, -math.pi / 2),
                    LineSegment(0.2)], tilt=math.radians(10.0))


def test_position_and_tangent_continuity_at_joints():
    surface = _chain()
    eps = 1e-9
    for joint in surface.breakpoints[1:-1]:
        left, right = surface.point(joint - eps), surface.point(joint + eps)
        assert np.linalg.norm(right - left) == pytest.approx(2 * eps, rel=1e-5)
        theta_left = float(surface.tangent_angle(joint - eps))
        theta_right = float(surface.tangent_angle(joint + eps))
        assert abs(theta_right - theta_left) < 1e-6


def test_tangent_is_unit_speed_derivative_of_point():
    surface = _chain()
    s = np.linspace(0.0, surface.length, 397)[1:-1]
    h = 1e-6
    deriv = (surface.point(s + h) - surface.point(s - h)) / (2 * h)
    np.testing.assert_allclose(deriv, surface.tangent(s), atol=1e-6)


def test_tilt_rotates_about_origin():
    segments = [LineSegment(0.1), ArcSegment(0.1, -1.0), ArcSegment(0.3, 0.4)]
    tilt = math.radians(-35.0)
    flat, tilted = Surface(segments), Surface(segments, tilt)
    rot = np.array([[math.cos(tilt), -math.sin(tilt)], [math.sin(tilt), math.cos(tilt)]])
    s = np.linspace(-0.05, flat.length + 0.05, 57)
    np.testing.assert_allclose(tilted.point(s), flat.point(s) @ rot.T, atol=TOL)
    np.testing.assert_allclose(tilted.tangent_angle(s), flat.tangent_angle(s) + tilt, atol=TOL)
    np.testing.assert_allclose(tilted.point(0.0), [0.0, 0.0], atol=TOL)


def test_tangent_angle_is_unwrapped():
    surface = Surface([ArcSegment(0.05, -math.pi / 2)] * 5, tilt=0.2)
    assert float(surface.tangent_angle(surface.length)) == pytest.approx(0.2 - 2.5 * math.pi)


def test_extension_past_the_ends_is_straight():
    surface = _chain()
    end = surface.point(surface.length)
    theta_end = float(surface.tangent_angle(surface.length))
    for extra in (0.01, 0.3):
        expected = end + extra * np.array([math.cos(theta_end), math.sin(theta_end)])
        np.testing.assert_allclose(surface.point(surface.length + extra), expected, atol=TOL)
        assert float(surface.tangent_angle(surface.length + extra)) == pytest.approx(theta_end)
        assert float(surface.curvature(surface.length + extra)) == 0.0
    arc_first = Surface([ArcSegment(0.1, -1.0)], tilt=0.3)
    np.testing.assert_allclose(arc_first.point(-0.2), [-0.2 * math.cos(0.3), -0.2 * math.sin(0.3)],
                               atol=TOL)
    assert float(arc_first.tangent_angle(-0.2)) == pytest.approx(0.3)


def test_vectorized_shapes_and_scalar_pose_agree():
    surface = _chain()
    s = np.linspace(-0.1, surface.length + 0.1, 24).reshape(2, 3, 4)
    assert surface.point(s).shape == (2, 3, 4, 2)
    assert surface.tangent_angle(s).shape == (2, 3, 4)
    assert surface.curvature(s).shape == (2, 3, 4)
    points, thetas = surface.point(s), surface.tangent_angle(s)
    for idx in np.ndindex(s.shape):
        x, y, theta = surface.pose(float(s[idx]))
        assert x == pytest.approx(points[idx][0], abs=TOL)
        assert y == pytest.approx(points[idx][1], abs=TOL)
        assert theta == pytest.approx(thetas[idx], abs=TOL)


@pytest.mark.parametrize('make', [
    lambda: LineSegment(0.0), lambda: LineSegment(-0.1), lambda: LineSegment(float('nan')),
    lambda: ArcSegment(0.0, 1.0), lambda: ArcSegment(-0.1, 1.0), lambda: ArcSegment(0.1, 0.0),
    lambda: ArcSegment(0.1, float('inf')), lambda: Surface([]),
    lambda: Surface([LineSegment(0.1)], tilt=float('nan')), lambda: Surface(['line']),
])
def test_invalid_geometry_raises(make):
    with pytest.raises(ValueError):
        make()
