# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Where the strap plane, the arm and the gripped strap end are: the geometry parameters.

Every node that needs one reads the same values (a ``/**:`` section of a
parameter file).  The strap plane's frame P is placed in ``base_frame`` by
``plane_origin`` and ``plane_rpy`` (fixed-axis roll, pitch, yaw, as URDF and
tf2 use); its x-y plane is the cores' planar frame (x along the strap's start
direction, y towards the free side, angles counter-clockwise about +z).  The
tip (the gripped strap end) is ``tool_offset`` in ``tool_frame``.

Default placement (UR5, tool pointing down,
``velcro_controller.ik.DEFAULT_TOOL_ROTATION``): the strap plane is the
horizontal plane through the base (z = 0), turned and shifted so that the
default simulated strap (the flat generator's configuration 0 of seed 0)
lies well inside the tip's reach, the annulus 0.11 .. 0.91 m about the base
axis.  No single placement reaches every configuration of the paper (their
tips span about 1.4 m x 1.9 m); ``velcro_eval.placement`` fits one per
configuration, and the demo passes it to every node.  Collisions with the
surface are not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Tuple

import numpy as np

from velcro_estimator.params import check_ranges, param

UR_JOINTS = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
             'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint')


def _vector(name: str, value, length: int = 3) -> Tuple[float, ...]:
    values = tuple(float(v) for v in value)
    if len(values) != length or not all(math.isfinite(v) for v in values):
        raise ValueError(f'{name} must be {length} finite numbers, got {value!r}')
    return values


@dataclass(frozen=True)
class GeometryConfig:
    """The geometry parameters (SI units, REP 103)."""

    base_frame: str = param('base_link', 'frame of the arm base; plane_origin/plane_rpy are in it')
    tool_frame: str = param('tool0', 'flange frame the F/T sensor and gripper are mounted on')
    plane_frame: str = param('strap_plane', 'frame_id of the strap plane in estimates and results')
    tool_offset: Tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), 'gripped strap end in tool_frame [m]')
    plane_origin: Tuple[float, float, float] = param(
        (-0.62424, 0.280362, 0.0), 'origin of the strap plane frame in base_frame [m]')
    plane_rpy: Tuple[float, float, float] = param(
        (0.0, 0.0, -0.087266), 'orientation of the strap plane frame in base_frame '
        '(roll, pitch, yaw) [rad]')
    joints: Tuple[str, ...] = param(UR_JOINTS, 'arm joint names, in command order')
    urdf_path: str = param('', "arm URDF file; empty: example-robot-data's UR5")
    force_sign: float = param(1.0, '+1: the wrench is the force the strap exerts on the tool '
                              '(tip towards hinge); -1: the reaction', low=-1.0, high=1.0)
    initial_peeled: float = param(0.1, 'prior peeled length r at the start [m] (paper: 10 cm)',
                                  low=0.005, high=2.0)

    def __post_init__(self) -> None:
        for name in ('tool_offset', 'plane_origin', 'plane_rpy'):
            object.__setattr__(self, name, _vector(name, getattr(self, name)))
        object.__setattr__(self, 'joints', tuple(str(j) for j in self.joints))
        if not self.joints or len(set(self.joints)) != len(self.joints):
            raise ValueError(f'joints must be distinct names, got {self.joints!r}')
        check_ranges(self)
        if self.force_sign not in (1.0, -1.0):
            raise ValueError(f'force_sign must be +1 or -1, got {self.force_sign!r}')
        if not self.base_frame or not self.tool_frame or not self.plane_frame:
            raise ValueError('base_frame, tool_frame and plane_frame must be non-empty')


def rpy_matrix(rpy) -> np.ndarray:
    """Return R = Rz(yaw) Ry(pitch) Rx(roll) (fixed-axis roll, pitch, yaw; URDF, tf2)."""
    roll, pitch, yaw = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


class PlaneFrame:
    """The strap plane P in base_frame: planar points and vectors <-> 3D."""

    def __init__(self, origin, rpy) -> None:
        self.origin = np.asarray(origin, dtype=float).reshape(3)
        self.rotation = rpy_matrix(rpy)          # columns: P's axes in base_frame

    @classmethod
    def from_geometry(cls, geometry: GeometryConfig) -> 'PlaneFrame':
        return cls(geometry.plane_origin, geometry.plane_rpy)

    def to_base(self, xy) -> np.ndarray:
        """Return the base-frame point (3,) of a planar point (2,) (z = 0 in P)."""
        x, y = float(xy[0]), float(xy[1])
        return self.origin + self.rotation[:, 0] * x + self.rotation[:, 1] * y

    def to_plane(self, point) -> np.ndarray:
        """Return the planar coordinates (2,) of a base-frame point (its projection)."""
        local = self.rotation.T @ (np.asarray(point, dtype=float) - self.origin)
        return local[:2].copy()

    def vector_to_plane(self, vector) -> np.ndarray:
        """Return the in-plane components (2,) of a base-frame vector."""
        return (self.rotation.T @ np.asarray(vector, dtype=float))[:2].copy()

    def vector_to_base(self, v2) -> np.ndarray:
        """Return the base-frame vector (3,) of an in-plane vector (2,)."""
        return self.rotation[:, 0] * float(v2[0]) + self.rotation[:, 1] * float(v2[1])
