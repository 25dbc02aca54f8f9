# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The strap plane frame and the geometry parameters."""

import math

import numpy as np
import pytest

from velcro_estimator.geometry import GeometryConfig, PlaneFrame, rpy_matrix


def test_rpy_matrix_is_a_rotation_and_matches_single_axes():
    rng = np.random.default_rng(3)
    for rpy in rng.uniform(-math.pi, math.pi, (20, 3)):
        m = rpy_matrix(rpy)
        np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(m) == pytest.approx(1.0)
    # Roll of +90 deg maps y to z (a vertical plane with y up).
    np.testing.assert_allclose(rpy_matrix((math.pi / 2, 0, 0)) @ [0, 1, 0], [0, 0, 1],
                               atol=1e-12)
    np.testing.assert_allclose(rpy_matrix((0, 0, math.pi / 2)) @ [1, 0, 0], [0, 1, 0],
                               atol=1e-12)


def test_plane_round_trip():
    plane = PlaneFrame((0.1, -0.2, 0.3), (0.4, -0.5, 0.6))
    xy = np.array([0.25, -0.7])
    np.testing.assert_allclose(plane.to_plane(plane.to_base(xy)), xy, atol=1e-12)
    v = np.array([1.0, 2.0])
    np.testing.assert_allclose(plane.vector_to_plane(plane.vector_to_base(v)), v, atol=1e-12)
    # The plane normal projects to zero.
    np.testing.assert_allclose(plane.vector_to_plane(plane.rotation[:, 2]), [0, 0], atol=1e-12)


@pytest.mark.parametrize('kwargs, match', [
    ({'tool_offset': (0.0, 0.0)}, 'tool_offset'),
    ({'plane_rpy': (0.0, float('nan'), 0.0)}, 'plane_rpy'),
    ({'joints': ('a', 'a')}, 'distinct'),
    ({'force_sign': 0.5}, 'force_sign'),
    ({'initial_peeled': 0.0}, 'initial_peeled'),
])
def test_invalid_geometry_is_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GeometryConfig(**kwargs)
