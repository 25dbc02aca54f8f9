# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Damped-least-squares IK on the real UR5 model (Pinocchio)."""

import math

import numpy as np
import pytest

from velcro_controller.ik import IKSolver, seed_configuration
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig


@pytest.fixture(scope='module')
def arm():
    return ArmModel(GeometryConfig())


@pytest.fixture(scope='module')
def solver(arm):
    return IKSolver(arm)


def _base_axis(arm):
    # Plane point of the base's z axis (the centre of the reachable annulus).
    return arm.plane.to_plane(np.zeros(3))


def test_reaches_random_workspace_targets(arm, solver):
    rng = np.random.default_rng(7)
    centre = _base_axis(arm)
    rotation = solver.tool_rotation_base()
    for _ in range(20):
        radius, angle = rng.uniform(0.15, 0.85), rng.uniform(-math.pi, math.pi)
        xy = centre + radius * np.array([math.cos(angle), math.sin(angle)])
        q = seed_configuration(arm, xy, solver=solver)
        # Tolerance 1e-4 m of the solver; checked independently with the FK.
        assert np.linalg.norm(arm.tip_plane(q) - xy) <= 1e-4
        tool_rot, _ = arm.frame_pose(q)
        assert np.linalg.norm(tool_rot - rotation) < 2e-3
        assert np.all(q >= arm.lower) and np.all(q <= arm.upper)


def test_warm_started_tracking_takes_few_iterations(arm, solver):
    centre = _base_axis(arm)
    rotation = solver.tool_rotation_base()
    start = centre + np.array([0.0, 0.5])
    q = seed_configuration(arm, start, solver=solver)
    iterations = []
    for k in range(1, 200):
        # A 0.1 m/s tip motion at 500 Hz: 0.2 mm per cycle.
        xy = start + np.array([2e-4 * k, 0.0])
        result = solver.solve_plane(xy, rotation, q)
        assert result.success
        q = result.q
        iterations.append(result.iterations)
    assert max(iterations) <= 2


def test_a_warm_start_reuses_the_previous_solutions_evaluation(arm, monkeypatch):
    """Tracking evaluates the model once per step fewer, with the same solutions."""
    import pinocchio
    calls = []
    original = pinocchio.computeJointJacobians
    monkeypatch.setattr(pinocchio, 'computeJointJacobians',
                        lambda *a: calls.append(1) or original(*a))
    cached, fresh = IKSolver(arm), IKSolver(arm)
    rotation = cached.tool_rotation_base()
    start = _base_axis(arm) + np.array([0.0, 0.5])
    q = q_fresh = seed_configuration(arm, start, solver=fresh)
    evaluations = iterations = 0
    for k in range(1, 50):
        xy = start + np.array([2e-4 * k, 0.0])
        calls.clear()
        result = cached.solve_plane(xy, rotation, q)
        evaluations += len(calls)
        iterations += result.iterations
        fresh._last = None                       # the same solver without the reuse
        reference = fresh.solve_plane(xy, rotation, q_fresh)
        np.testing.assert_array_equal(result.q, reference.q)
        q, q_fresh = result.q, reference.q
    # One evaluation per iteration (without the reuse: one more per solve), and one for the
    # first start, which another solver found.
    assert iterations > 0 and evaluations == iterations + 1


def test_unreachable_target_reports_failure(arm, solver):
    rotation = solver.tool_rotation_base()
    far = _base_axis(arm) + np.array([2.0, 0.0])
    result = solver.solve_plane(far, rotation, np.array([0.0, -1.4, 1.6, -1.77, -1.57, 0.0]))
    assert not result.success
    assert result.error > 0.5
    with pytest.raises(ValueError, match='out of reach'):
        seed_configuration(arm, far, solver=solver)


def test_bad_input_is_a_clear_error(arm, solver):
    with pytest.raises(ValueError, match='finite'):
        solver.solve([math.nan, 0.0, 0.0], np.eye(3), np.zeros(6))
    with pytest.raises(ValueError, match='tolerance'):
        IKSolver(arm, tolerance=0.0)


def test_seed_configuration_from_given_seeds_keeps_their_posture():
    geometry = GeometryConfig(plane_origin=(-0.4, 0.3, 0.0), plane_rpy=(math.pi / 2, 0.0, 0.3),
                              tool_offset=(0.0, 0.0, 0.16))
    arm = ArmModel(geometry)
    solver = IKSolver(arm)
    # The tool axis in the (vertical) plane, along its x; the shoulder lifted past the back.
    in_plane = np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    xy = np.array([0.094, 0.064])
    seed = np.radians([-15.0, -221.0, 85.0, -33.0, -58.0, -90.0])
    q = seed_configuration(arm, xy, in_plane, solver, seeds=[seed])
    assert np.linalg.norm(arm.tip_plane(q) - xy) <= 1e-4
    rotation, _ = arm.frame_pose(q)
    np.testing.assert_allclose(arm.plane.rotation.T @ rotation[:, 2], [1.0, 0.0, 0.0],
                               atol=2e-3)
    assert math.degrees(q[1]) < -200.0          # not moved by a whole turn
    with pytest.raises(ValueError, match='seed postures'):
        seed_configuration(arm, xy + 5.0, in_plane, solver, seeds=[seed])
