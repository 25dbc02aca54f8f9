# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The arm's forward kinematics with Pinocchio: joint positions -> tip in the strap plane.

The estimator observes the tip (eq. 4) as the gripped strap end
(``tool_offset`` in ``tool_frame``) projected into the strap plane, and the
force direction beta by rotating the measured force out of the wrench's
header frame into the plane. Joint positions come in command order (the
``joints`` parameter, e.g. the six UR joint names); :meth:`ArmModel.from_joint_state`
picks them out of a ``sensor_msgs/JointState`` by name, whatever its order.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

import numpy as np
import pinocchio as pin

from velcro_estimator.geometry import GeometryConfig, PlaneFrame
from velcro_estimator.robot_description import find_urdf


class MissingJoint(ValueError):
    """A joint state lacks a configured joint, or a value is NaN/Inf."""


class ArmModel:
    """Pinocchio model of the arm, with the strap plane and the tip offset."""

    def __init__(self, geometry: GeometryConfig) -> None:
        self.geometry = geometry
        self.urdf = str(find_urdf('ur5', geometry.urdf_path or None))
        self.model = pin.buildModelFromUrdf(self.urdf)
        self.data = self.model.createData()
        self.plane = PlaneFrame.from_geometry(geometry)
        self.tool_offset = np.asarray(geometry.tool_offset, dtype=float)
        for name in (geometry.base_frame, geometry.tool_frame):
            if not self.model.existFrame(name):
                raise ValueError(f'frame {name!r} is not in {self.urdf}')
        self.base_id = self.model.getFrameId(geometry.base_frame)
        self.tool_id = self.model.getFrameId(geometry.tool_frame)
        # q index (Pinocchio order) of each configured joint (command order).
        index = []
        for name in geometry.joints:
            if not self.model.existJointName(name):
                raise ValueError(f'joint {name!r} is not in {self.urdf}')
            joint = self.model.joints[self.model.getJointId(name)]
            if joint.nq != 1:
                raise ValueError(f'joint {name!r} has {joint.nq} coordinates; only 1-DOF '
                                 'joints are supported')
            index.append(joint.idx_q)
        if len(index) != self.model.nq:
            raise ValueError(f'joints lists {len(index)} joints, the URDF has {self.model.nq}')
        self.q_index = np.asarray(index)
        self.lower = self.model.lowerPositionLimit[self.q_index].copy()
        self.upper = self.model.upperPositionLimit[self.q_index].copy()
        self.velocity_limit = self.model.velocityLimit[self.q_index].copy()

    @property
    def dof(self) -> int:
        return len(self.q_index)

    def to_pinocchio(self, q_cmd: np.ndarray) -> np.ndarray:
        """Return the Pinocchio configuration of joint positions in command order."""
        q = np.zeros(self.model.nq)
        q[self.q_index] = q_cmd
        return q

    def from_joint_state(self, names: Sequence[str], positions: Sequence[float]) -> np.ndarray:
        """Return the configured joints' positions (command order) from a joint state."""
        if len(names) != len(positions):
            raise MissingJoint(f'joint state has {len(names)} names and '
                               f'{len(positions)} positions')
        lookup = dict(zip(names, positions))
        try:
            q = np.array([float(lookup[name]) for name in self.geometry.joints])
        except KeyError as err:
            raise MissingJoint(f'joint state lacks joint {err.args[0]!r}') from None
        if not np.all(np.isfinite(q)):
            raise MissingJoint('joint state has a NaN/Inf position')
        return q

    def _forward(self, q_cmd: np.ndarray) -> None:
        pin.framesForwardKinematics(self.model, self.data, self.to_pinocchio(q_cmd))

    def frame_pose(self, q_cmd: np.ndarray, frame: Optional[str] = None
                   ) -> Tuple[np.ndarray, np.ndarray]:
        """Return (R (3, 3), p (3,)) of ``frame`` (default tool_frame) in base_frame."""
        self._forward(q_cmd)
        return self._relative(self.tool_id if frame is None else self._frame_id(frame))

    def knows_frame(self, frame: str) -> bool:
        """Return True if ``frame`` (a wrench's header frame) is '', the base or a URDF frame."""
        return frame in ('', self.geometry.base_frame) or bool(self.model.existFrame(frame))

    def _frame_id(self, frame: str) -> int:
        if not self.model.existFrame(frame):
            raise ValueError(f'frame {frame!r} is not in {self.urdf}')
        return self.model.getFrameId(frame)

    def _relative(self, frame_id: int) -> Tuple[np.ndarray, np.ndarray]:
        base = self.data.oMf[self.base_id]
        pose = base.actInv(self.data.oMf[frame_id])
        return pose.rotation.copy(), pose.translation.copy()

    def tip_base(self, q_cmd: np.ndarray) -> np.ndarray:
        """Return the gripped strap end (3,) in base_frame."""
        rotation, position = self.frame_pose(q_cmd)
        return position + rotation @ self.tool_offset

    def tip_plane(self, q_cmd: np.ndarray) -> np.ndarray:
        """Return the tip (2,) in the strap plane (eq. 4's t_x, t_y)."""
        return self.plane.to_plane(self.tip_base(q_cmd))

    def force_in_plane(self, q_cmd: np.ndarray, frame: str, force: Sequence[float]
                       ) -> np.ndarray:
        """
        Return the in-plane force (2,) the strap exerts on the tip.

        ``force`` is expressed in ``frame`` (the wrench's header frame, any
        frame of the URDF) and multiplied by ``force_sign``.
        """
        force = np.asarray(force, dtype=float)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            raise ValueError(f'force must be 3 finite numbers, got {force!r}')
        if frame in ('', self.geometry.base_frame):
            rotation = np.eye(3)
        else:
            self._forward(q_cmd)
            rotation, _ = self._relative(self._frame_id(frame))
        return self.geometry.force_sign * self.plane.vector_to_plane(rotation @ force)


def beta_and_tension(force_plane: np.ndarray) -> Tuple[float, float]:
    """Return (beta [rad], tension [N]) of an in-plane force: its angle and magnitude."""
    fx, fy = float(force_plane[0]), float(force_plane[1])
    return math.atan2(fy, fx), math.hypot(fx, fy)


#: A slack strap's in-plane noise (Rayleigh) reads over this many of its sigmas with
#: probability exp(-sigmas^2 / 2) = 3e-4.
SLACK_NOISE_SIGMAS = 4.0


def noise_floor(sigma: float) -> float:
    """Return the tension [N] a slack strap's noise (``sigma`` per in-plane axis) rarely reads."""
    return SLACK_NOISE_SIGMAS * float(sigma)


def largest_sigma(covariance: np.ndarray) -> float:
    """Return the largest standard deviation of an in-plane force covariance (2, 2) [N]."""
    return math.sqrt(max(float(np.linalg.eigvalsh(covariance)[-1]), 0.0))
