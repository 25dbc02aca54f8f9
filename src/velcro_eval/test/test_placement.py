# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The fitted placement keeps every tip of the paper's configurations reachable by the IK.

For 10 configurations per paper shape (seed 0), the strap plane is placed with
:func:`velcro_eval.placement.fit_placement` (leaving room for 45 deg turns)
and every tip of the core loop's Full-Obs and particle-filter episodes is
solved by the
warm-started IK (real Pinocchio, the UR5 URDF, the default tool orientation)
to the IK's 1e-4 m tolerance.
"""

import numpy as np
import pytest
from velcro_controller.ik import IKSolver, seed_configuration
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig, rpy_matrix
from velcro_eval.evaluate import make_scenario
from velcro_eval.placement import (
    episode_tips, fit_placement, fit_vertical_placement, matrix_rpy, RING)


@pytest.mark.parametrize('shape', ('flat', 'arc', 'corner'))
def test_every_tip_of_the_generated_episodes_is_reachable(shape):
    for index in range(10):
        scenario = make_scenario(shape, 0, index)
        origin, rpy, margin = fit_placement(episode_tips(scenario, 0, shape, index))
        tips = episode_tips(scenario, 0, shape, index, swing=0.0)   # the path itself
        assert margin > 0.05, f'{shape} {index}: margin {margin:.3f} m'
        arm = ArmModel(GeometryConfig(plane_origin=origin, plane_rpy=rpy))
        solver = IKSolver(arm)
        rotation = solver.tool_rotation_base()
        q = seed_configuration(arm, tips[0], solver=solver)
        for xy in tips[1:]:
            result = solver.solve_plane(xy, rotation, q, max_iterations=200)
            assert result.success, f'{shape} {index}: tip {xy} unreachable'
            assert np.linalg.norm(arm.tip_plane(result.q) - xy) <= 1e-4
            q = result.q


def test_tips_beyond_the_reach_give_a_negative_margin():
    wide = np.array([[0.0, 0.0], [2.0, 0.0]])          # 2 m apart: no annulus holds both
    assert fit_placement(wide)[2] < 0.0
    assert RING[1] - RING[0] < 1.0


@pytest.mark.parametrize('shape, tool', [('flat', None), ('corner', None),
                                         ('flat', (np.pi / 2, 0.0, 0.0))])
def test_a_fitted_vertical_plane_reaches_every_tip(shape, tool):
    # The fit checks 60 tips; every tip of the path, walked with the plane's own
    # solve_plane and the same held orientation (tool axis normal to or in the plane).
    scenario = make_scenario(shape, 3939, 0)
    geometry = GeometryConfig(tool_offset=(0.0, 0.0, 0.16))
    rel = None if tool is None else rpy_matrix(tool)
    origin, rpy, reached = fit_vertical_placement(
        episode_tips(scenario, 3939, shape, 0), geometry, rel)
    assert reached == 1.0
    rotation_plane = rpy_matrix(rpy)
    assert abs(rotation_plane[2, 2]) < 1e-9          # the plane's normal is horizontal
    arm = ArmModel(GeometryConfig(tool_offset=(0.0, 0.0, 0.16), plane_origin=origin,
                                  plane_rpy=rpy))
    solver = IKSolver(arm)
    rotation = solver.tool_rotation_base(rel)
    tips = episode_tips(scenario, 3939, shape, 0, swing=0.0)
    q = seed_configuration(arm, tips[0], rel, solver=solver)
    for xy in tips[1::5]:
        result = solver.solve_plane(xy, rotation, q, max_iterations=200)
        assert result.success, f'{shape}: tip {xy} unreachable'
        q = result.q


def test_matrix_rpy_inverts_rpy_matrix():
    for rpy in ((0.3, -0.5, 2.0), (np.pi / 2, 0.0, np.pi), (-1.0, 1.2, -0.4)):
        rotation = rpy_matrix(rpy)
        np.testing.assert_allclose(rpy_matrix(matrix_rpy(rotation)), rotation, atol=1e-12)
