# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Simulated arm: joint positions track the last valid position command.

Each tick the joints move towards the commanded positions with a first-order
response of time constant ``time_constant`` (clamped to at least the tick, so
it never overshoots), rate-limited to ``velocity_scale`` times the URDF's
joint velocity limits (``ArmModel.velocity_limit``). A command is valid when it
has one finite value per configured joint, inside the URDF position limits;
any other command is ignored (the arm keeps tracking the previous one),
counted in ``rejected`` and its reason returned for the node to log.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.params import check_ranges, param


@dataclass(frozen=True)
class ArmSimConfig:
    """Tracking behaviour of the simulated arm."""

    velocity_scale: float = param(0.5, 'fraction of the URDF joint velocity limits the arm '
                                  'may use', low=1e-3, high=1.0)
    time_constant: float = param(0.01, 'first-order tracking time constant [s] (at least '
                                 'one tick)', low=0.0, high=10.0)

    def __post_init__(self) -> None:
        """Validate the ranges."""
        check_ranges(self)


class ArmSim:
    """Joint-position tracking within velocity limits (see the module docstring)."""

    def __init__(self, arm: ArmModel, config: ArmSimConfig, q0) -> None:
        """Start at ``q0`` (command order) with the command equal to it."""
        self.arm = arm
        self.config = config
        self.velocity_limit = config.velocity_scale * np.asarray(arm.velocity_limit, float)
        if not np.all(self.velocity_limit > 0.0):
            raise ValueError(f'URDF velocity limits must be > 0, got {arm.velocity_limit!r}')
        q0 = np.asarray(q0, dtype=float)
        reason = self._invalid(q0)
        if reason is not None:
            raise ValueError(f'initial configuration: {reason}')
        self._q = q0.copy()
        self._qd = np.zeros_like(q0)
        self._target = q0.copy()
        self.rejected = 0
        self.accepted = 0

    @property
    def q(self) -> np.ndarray:
        """Return the joint positions (command order) [rad]."""
        return self._q.copy()

    @property
    def qd(self) -> np.ndarray:
        """Return the joint velocities of the last tick [rad/s]."""
        return self._qd.copy()

    @property
    def target(self) -> np.ndarray:
        """Return the last valid command [rad]."""
        return self._target.copy()

    def _invalid(self, q: np.ndarray) -> Optional[str]:
        dof = self.arm.dof
        if q.shape != (dof,):
            return f'expected {dof} joint positions, got shape {q.shape}'
        if not np.all(np.isfinite(q)):
            return 'a joint position is NaN/Inf'
        outside = (q < self.arm.lower) | (q > self.arm.upper)
        if np.any(outside):
            names = [self.arm.geometry.joints[i] for i in np.flatnonzero(outside)]
            return f'outside the URDF position limits: {names}'
        return None

    def command(self, positions) -> Optional[str]:
        """Set the target; return None when accepted, else the reason it was ignored."""
        try:
            q = np.asarray(positions, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            reason = f'not a list of numbers: {positions!r}'
        else:
            reason = self._invalid(q)
        if reason is not None:
            self.rejected += 1
            return reason
        self._target = q
        self.accepted += 1
        return None

    def step(self, dt: float) -> np.ndarray:
        """Advance ``dt`` seconds (> 0) towards the target; return the joint positions."""
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'dt must be finite and > 0, got {dt!r}')
        tau = max(self.config.time_constant, dt)
        qd = np.clip((self._target - self._q) / tau, -self.velocity_limit, self.velocity_limit)
        self._q = self._q + qd * dt
        self._qd = qd
        return self._q.copy()
