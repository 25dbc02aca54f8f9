# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Damped-least-squares inverse kinematics of the tip with Pinocchio.

The task is 6-D: the tip (the gripped strap end, ``tool_offset`` in
``tool_frame``) at a point of the strap plane, and ``tool_frame`` at a fixed
orientation.  One iteration solves ``(J J^T + lambda^2 I) y = e``,
``dq = J^T y`` with ``e`` the position error and the orientation error
``log3(R_target R^T)`` (both in ``base_frame``), ``J`` the tip's Jacobian
there; the step is clipped and the joints kept inside their limits.  A
control cycle warm-starts from the last command, so it converges in one or
two iterations.  :func:`seed_configuration` finds a start configuration from
scratch (several seeds) for a simulated arm.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional, Sequence, Tuple

import numpy as np
import pinocchio as pin

from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.strap_model import wrap_angle

# The tool orientation relative to the strap plane P (columns: tool_frame's
# axes in P): the tool's z axis is -z of P (the flange faces the plane and
# looks into it), its x axis is P's x.  With the strap plane horizontal below
# the flange this is the UR5's "tool pointing down" posture, whose reachable
# set in the plane is an annulus about the base axis (see geometry.py).
DEFAULT_TOOL_ROTATION = np.array([[1.0, 0.0, 0.0],
                                  [0.0, -1.0, 0.0],
                                  [0.0, 0.0, -1.0]])

# Start configurations of seed_configuration (UR5 elbow-up, wrist-down family,
# the shoulder pan set towards the target at run time).
_SEED_POSTURES = (
    (0.0, -1.4, 1.6, -1.77, -1.57, 0.0),
    (0.0, -1.0, 1.0, -1.57, -1.57, 0.0),
    (0.0, -2.0, 2.2, -1.77, -1.57, 0.0),
    (0.0, -0.6, 0.4, -1.37, -1.57, 0.0),
    (0.0, -2.4, 2.6, -1.77, -1.57, 0.0),
    (0.0, -1.2, 2.4, -2.77, -1.57, 0.0),
)


@dataclass(frozen=True)
class IKResult:
    """Outcome of a solve: joints (command order), converged, residual [m or rad], iterations."""

    q: np.ndarray
    success: bool
    error: float
    iterations: int


class IKSolver:
    """Damped-least-squares IK of the tip pose on an :class:`ArmModel`."""

    def __init__(self, arm: ArmModel, tolerance: float = 1e-4,
                 angle_tolerance: float = 1e-3, max_iterations: int = 100,
                 damping: float = 1e-3, max_step: float = 0.3) -> None:
        for name, value in (('tolerance', tolerance), ('angle_tolerance', angle_tolerance),
                            ('damping', damping), ('max_step', max_step)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'IKSolver.{name} must be finite and > 0, got {value!r}')
        if int(max_iterations) < 1:
            raise ValueError(f'IKSolver.max_iterations must be >= 1, got {max_iterations!r}')
        self.arm = arm
        self.tolerance = float(tolerance)
        self.angle_tolerance = float(angle_tolerance)
        self.max_iterations = int(max_iterations)
        self.damping = float(damping)
        self.max_step = float(max_step)
        model = arm.model
        self._data = model.createData()
        self._base = None
        # Limits with a small margin, so a clipped solution is strictly inside.
        self._lower = arm.lower + 1e-6
        self._upper = arm.upper - 1e-6
        # The last evaluation (q, (tip, rotation, Jacobian)): a warm start from the previous
        # solution (every control cycle) begins where that solution's check left off.
        self._last: Optional[Tuple[np.ndarray, tuple]] = None

    def tool_rotation_base(self, tool_rotation_plane: Optional[np.ndarray] = None) -> np.ndarray:
        """Return the tool orientation in base_frame of one given relative to the plane."""
        rel = DEFAULT_TOOL_ROTATION if tool_rotation_plane is None else tool_rotation_plane
        return self.arm.plane.rotation @ np.asarray(rel, dtype=float)

    def _pose_and_jacobian(self, q_cmd: np.ndarray):
        last = self._last
        if last is not None and np.array_equal(last[0], q_cmd):
            return last[1]
        arm = self.arm
        model, data = arm.model, self._data
        q = arm.to_pinocchio(q_cmd)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        base = data.oMf[arm.base_id]
        tool = data.oMf[arm.tool_id]
        rotation_w = tool.rotation
        offset_w = rotation_w @ arm.tool_offset
        tip_w = tool.translation + offset_w
        jac = pin.getFrameJacobian(model, data, arm.tool_id, pin.LOCAL_WORLD_ALIGNED)
        # Velocity of the offset point: v + w x offset.
        lin = jac[:3] - pin.skew(offset_w) @ jac[3:]
        full = np.vstack([lin, jac[3:]])[:, arm.q_index]
        rb = base.rotation.T
        tip_b = rb @ (tip_w - base.translation)
        rot_b = rb @ rotation_w
        full = np.vstack([rb @ full[:3], rb @ full[3:]])
        self._last = (np.array(q_cmd, dtype=float), (tip_b, rot_b, full))
        return tip_b, rot_b, full

    def errors(self, q_cmd: np.ndarray, target_base: np.ndarray, rotation_base: np.ndarray):
        """Return (position error (3,), orientation error (3,)) of q in base_frame."""
        tip, rot, _ = self._pose_and_jacobian(q_cmd)
        return target_base - tip, pin.log3(rotation_base @ rot.T)

    def solve(self, target_base: Sequence[float], rotation_base: np.ndarray,
              q_start: Sequence[float], max_iterations: Optional[int] = None) -> IKResult:
        """
        Solve for the tip at ``target_base`` (3,) with the tool at ``rotation_base``.

        Starts at ``q_start`` (command order).  ``success`` when the position
        error is <= ``tolerance`` and the orientation error <= ``angle_tolerance``.
        """
        target = np.asarray(target_base, dtype=float).reshape(3)
        rotation = np.asarray(rotation_base, dtype=float).reshape(3, 3)
        q = np.clip(np.asarray(q_start, dtype=float).reshape(self.arm.dof),
                    self._lower, self._upper)
        if not (np.all(np.isfinite(target)) and np.all(np.isfinite(rotation))
                and np.all(np.isfinite(q))):
            raise ValueError('IK target, rotation and start must be finite')
        cap = self.max_iterations if max_iterations is None else int(max_iterations)
        lam2 = self.damping ** 2
        pos_err = ang_err = float('inf')
        for it in range(cap + 1):
            tip, rot, jac = self._pose_and_jacobian(q)
            e_pos = target - tip
            e_rot = pin.log3(rotation @ rot.T)
            pos_err = float(np.linalg.norm(e_pos))
            ang_err = float(np.linalg.norm(e_rot))
            if pos_err <= self.tolerance and ang_err <= self.angle_tolerance:
                return IKResult(q, True, max(pos_err, ang_err), it)
            if it == cap:
                break
            err = np.concatenate([e_pos, e_rot])
            y = np.linalg.solve(jac @ jac.T + lam2 * np.eye(6), err)
            dq = jac.T @ y
            step = float(np.max(np.abs(dq)))
            if step > self.max_step:
                dq *= self.max_step / step
            q = np.clip(q + dq, self._lower, self._upper)
        return IKResult(q, False, max(pos_err, ang_err), cap)

    def solve_plane(self, tip_xy: Sequence[float], rotation_base: np.ndarray,
                    q_start: Sequence[float], max_iterations: Optional[int] = None
                    ) -> IKResult:
        """Solve for the tip at the strap-plane point ``tip_xy`` (2,)."""
        return self.solve(self.arm.plane.to_base(tip_xy), rotation_base, q_start,
                          max_iterations)


def central_turns(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """
    Return ``q`` with each joint moved by whole turns towards the middle of its range.

    The same pose (revolute joints), but as far from the limits as it can be, so
    that a path tracked from it does not run into a UR's +-2 pi limit.
    """
    middle = 0.5 * (arm.lower + arm.upper)
    turns = np.round((q - middle) / (2.0 * math.pi))
    shifted = q - 2.0 * math.pi * turns
    inside = (shifted >= arm.lower) & (shifted <= arm.upper)
    return np.where(inside, shifted, q)


def seed_configuration(arm: ArmModel, tip_xy: Sequence[float],
                       tool_rotation: Optional[np.ndarray] = None,
                       solver: Optional[IKSolver] = None,
                       seeds: Optional[Sequence[Sequence[float]]] = None) -> np.ndarray:
    """
    Return joints (command order) with the tip at plane point ``tip_xy``.

    ``tool_rotation`` is relative to the strap plane (default
    :data:`DEFAULT_TOOL_ROTATION`).  Several seed postures are tried, the
    shoulder pan turned towards the target; raises ``ValueError`` when none
    converges (the point is out of reach).  Given ``seeds`` (joints in command
    order), only those are tried, as they are, and the solution is returned
    without moving joints by whole turns: the caller chose the posture.
    """
    solver = solver or IKSolver(arm)
    rotation = solver.tool_rotation_base(tool_rotation)
    target = arm.plane.to_base(tip_xy)
    if seeds is not None:
        best = None
        for seed in seeds:
            result = solver.solve(target, rotation, np.asarray(seed, dtype=float),
                                  max_iterations=200)
            if result.success:
                return result.q
            if best is None or result.error < best.error:
                best = result
        raise ValueError(f'tip {tuple(float(v) for v in tip_xy)}: no IK solution from the '
                         'given seed postures with the tool orientation (best residual '
                         f'{best.error:.3g})' if best is not None else 'no seed postures')
    pan = math.atan2(target[1], target[0])
    best: Optional[IKResult] = None
    pan_index = int(np.argmax(np.asarray(arm.geometry.joints) == 'shoulder_pan_joint')) \
        if 'shoulder_pan_joint' in arm.geometry.joints else None
    for posture in _SEED_POSTURES:
        for pan_offset in (math.pi / 2, -math.pi / 2, 0.0, math.pi):
            q0 = np.zeros(arm.dof)
            q0[:min(arm.dof, len(posture))] = posture[:arm.dof]
            if pan_index is not None:
                q0[pan_index] = wrap_angle(pan + pan_offset)
            result = solver.solve(target, rotation, q0, max_iterations=200)
            if result.success:
                return central_turns(arm, result.q)
            if best is None or result.error < best.error:
                best = result
    raise ValueError(f'tip {tuple(float(v) for v in tip_xy)} is out of reach with the tool '
                     f'orientation (best residual {best.error:.3g})')
