"""
The kinematics and trajectory libraries work on this install.

Pinocchio loads the UR5 URDF that example-robot-data ships and its tool0 pose
matches the UR5's published Denavit-Hartenberg forward kinematics (computed
here by hand, independently of Pinocchio); Ruckig produces time-optimal
trajectories that respect their velocity, acceleration and jerk limits.
"""

import numpy as np
import pinocchio as pin
import pytest
from ruckig import InputParameter, Result, Ruckig, Trajectory

from velcro_estimator.robot_description import find_urdf

# UR5 Denavit-Hartenberg parameters (Universal Robots' published values) [m, rad].
UR5_D = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
UR5_A = (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0)
UR5_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)


def ur5_dh_forward(q: np.ndarray) -> np.ndarray:
    """Homogeneous transform base -> tool0 from the DH table (no Pinocchio)."""
    transform = np.eye(4)
    for qi, d, a, alpha in zip(q, UR5_D, UR5_A, UR5_ALPHA):
        ct, st, ca, sa = np.cos(qi), np.sin(qi), np.cos(alpha), np.sin(alpha)
        transform = transform @ np.array([
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ])
    return transform


@pytest.fixture(scope='module')
def ur5():
    model = pin.buildModelFromUrdf(str(find_urdf('ur5')))
    return model, model.createData()


def test_urdf_is_found_and_has_six_joints(ur5):
    model, _ = ur5
    assert model.nq == 6
    assert model.existFrame('tool0') and model.existFrame('base')


@pytest.mark.parametrize('q', [
    np.zeros(6),
    np.array([0.3, -1.2, 1.5, -0.8, 1.1, 0.4]),
    np.array([-2.0, -0.4, -1.9, 2.5, -0.7, 3.0]),
])
def test_tool0_matches_dh_forward_kinematics(ur5, q):
    model, data = ur5
    pin.framesForwardKinematics(model, data, q)
    base_to_tool = data.oMf[model.getFrameId('base')].inverse() * \
        data.oMf[model.getFrameId('tool0')]
    expected = ur5_dh_forward(q)
    np.testing.assert_allclose(base_to_tool.translation, expected[:3, 3], atol=1e-9)
    np.testing.assert_allclose(base_to_tool.rotation, expected[:3, :3], atol=1e-9)


def test_zero_configuration_reach_is_the_published_value(ur5):
    # At q = 0 the UR5 is stretched out along -x of its base frame:
    # x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
    model, data = ur5
    pin.framesForwardKinematics(model, data, np.zeros(6))
    base_to_tool = data.oMf[model.getFrameId('base')].inverse() * \
        data.oMf[model.getFrameId('tool0')]
    np.testing.assert_allclose(
        base_to_tool.translation, [-0.81725, -0.19145, -0.005491], atol=1e-9)


def test_missing_urdf_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match='does not exist'):
        find_urdf(urdf_path=str(tmp_path / 'nope.urdf'))
    with pytest.raises(FileNotFoundError, match='unknown robot'):
        find_urdf('not_a_robot')


def test_ruckig_trajectory_respects_limits():
    dofs = 6
    otg = Ruckig(dofs)
    inp = InputParameter(dofs)
    inp.current_position = [0.0, -1.2, 1.4, -0.3, 1.5, 0.0]
    inp.current_velocity = [0.0, 0.1, -0.1, 0.0, 0.0, 0.0]
    inp.current_acceleration = [0.0] * dofs
    inp.target_position = [0.6, -0.7, 0.9, -1.1, 1.2, 0.8]
    inp.target_velocity = [0.0] * dofs
    inp.target_acceleration = [0.0] * dofs
    vmax, amax, jmax = 0.5, 1.0, 5.0
    inp.max_velocity = [vmax] * dofs
    inp.max_acceleration = [amax] * dofs
    inp.max_jerk = [jmax] * dofs
    trajectory = Trajectory(dofs)
    assert otg.calculate(inp, trajectory) == Result.Working
    duration = trajectory.duration
    assert duration > 0.0
    times = np.linspace(0.0, duration, 2001)
    samples = [trajectory.at_time(t) for t in times]
    pos = np.array([s[0] for s in samples])
    vel = np.array([s[1] for s in samples])
    acc = np.array([s[2] for s in samples])
    tol = 1e-6
    assert np.abs(vel).max() <= vmax + tol
    assert np.abs(acc).max() <= amax + tol
    jerk = np.diff(acc, axis=0) / np.diff(times)[:, None]
    assert np.abs(jerk).max() <= jmax * (1 + 1e-3)
    np.testing.assert_allclose(pos[0], inp.current_position, atol=1e-9)
    np.testing.assert_allclose(pos[-1], inp.target_position, atol=1e-9)
    np.testing.assert_allclose(vel[-1], 0.0, atol=1e-9)
    # Velocity is the derivative of position (the trajectory is consistent).
    np.testing.assert_allclose(np.gradient(pos, times, axis=0)[1:-1], vel[1:-1], atol=1e-3)
