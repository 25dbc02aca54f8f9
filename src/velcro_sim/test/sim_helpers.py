"""Test helpers: a small damped-least-squares IK (until velcro_controller.ik lands)."""

import numpy as np

# A UR5 elbow-up configuration with the tool pointing down, near the strap plane.
UR5_SEED = np.array([1.6, -1.2, 1.6, -1.9, -1.57, 0.0])


def dls_ik(arm, tip_xy, q_seed=UR5_SEED, iterations=200, damping=1e-3, tol=1e-9):
    """Return q with arm.tip_base(q) at the plane point tip_xy (position only, numeric J)."""
    target = arm.plane.to_base(tip_xy)
    q = np.array(q_seed, dtype=float)
    for _ in range(iterations):
        error = target - arm.tip_base(q)
        if np.linalg.norm(error) < tol:
            return q
        jac = np.empty((3, q.size))
        for i in range(q.size):
            dq = np.zeros_like(q)
            dq[i] = 1e-7
            jac[:, i] = (arm.tip_base(q + dq) - arm.tip_base(q - dq)) / 2e-7
        q = q + jac.T @ np.linalg.solve(jac @ jac.T + damping ** 2 * np.eye(3), error)
    raise AssertionError(f'DLS IK did not converge: error {np.linalg.norm(error)}')
