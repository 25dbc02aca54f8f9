# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Nominal tip paths of the motion primitives, timed with Ruckig.

A peeling action (eq. 2, s = 0) moves the tip along a straight line of length
d in direction alpha; a non-peeling action (s = 1) rotates the tip by dphi
about a hinge at the current radius.  Both are a path p(u), u in [0, L]
(arc length), timed by one offline 1-DOF Ruckig trajectory u(t) from rest to
rest with velocity, acceleration and jerk limits on the tip's tangential
motion (for the arc, u is the arc length r * |dphi|, so the angular limits
are the tangential limits divided by the radius).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence, Tuple

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory


@dataclass(frozen=True)
class PathLimits:
    """Tangential limits of the tip along its path (m/s, m/s^2, m/s^3)."""

    velocity: float = 0.05
    acceleration: float = 0.5
    jerk: float = 5.0

    def __post_init__(self) -> None:
        for name in ('velocity', 'acceleration', 'jerk'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'PathLimits.{name} must be finite and > 0, got {value!r}')


class TipTrajectory:
    """A straight line or an arc of the tip, timed by 1-DOF Ruckig along its length."""

    def __init__(self, start: Sequence[float], length: float, limits: PathLimits,
                 direction: float = 0.0, centre: Sequence[float] = None,
                 dphi: float = 0.0) -> None:
        self.start = np.asarray(start, dtype=float).reshape(2)
        if not (np.all(np.isfinite(self.start)) and math.isfinite(length) and length >= 0.0):
            raise ValueError('TipTrajectory needs a finite start and a length >= 0')
        self.length = float(length)
        self.direction = float(direction)
        self.centre = None if centre is None else np.asarray(centre, dtype=float).reshape(2)
        self.dphi = float(dphi)
        if self.centre is not None:
            offset = self.start - self.centre
            self.radius = float(np.hypot(*offset))
            self.start_angle = math.atan2(offset[1], offset[0])
        self._trajectory = None
        self.duration = 0.0
        if self.length > 0.0:
            otg = Ruckig(1)
            inp = InputParameter(1)
            inp.current_position = [0.0]
            inp.target_position = [self.length]
            inp.max_velocity = [limits.velocity]
            inp.max_acceleration = [limits.acceleration]
            inp.max_jerk = [limits.jerk]
            traj = Trajectory(1)
            result = otg.calculate(inp, traj)
            if result not in (Result.Working, Result.Finished):
                raise ValueError(f'Ruckig could not time the path: {result}')
            self._trajectory = traj
            self.duration = float(traj.duration)

    @classmethod
    def line(cls, start: Sequence[float], alpha: float, distance: float,
             limits: PathLimits) -> 'TipTrajectory':
        """Return the peel: ``distance`` [m] along world angle ``alpha`` [rad]."""
        if not (math.isfinite(alpha) and math.isfinite(distance) and distance >= 0.0):
            raise ValueError(f'line needs a finite alpha and distance >= 0, got '
                             f'{alpha!r}, {distance!r}')
        return cls(start, distance, limits, direction=alpha)

    @classmethod
    def arc(cls, start: Sequence[float], hinge: Sequence[float], dphi: float,
            limits: PathLimits) -> 'TipTrajectory':
        """Return the non-peel: rotate ``start`` by ``dphi`` [rad] about ``hinge``."""
        hinge = np.asarray(hinge, dtype=float).reshape(2)
        if not (math.isfinite(dphi) and np.all(np.isfinite(hinge))):
            raise ValueError('arc needs a finite hinge and dphi')
        radius = float(np.hypot(*(np.asarray(start, dtype=float) - hinge)))
        if radius < 1e-4:
            raise ValueError(f'arc: the tip is at the hinge (radius {radius:.2e} m)')
        return cls(start, radius * abs(dphi), limits, centre=hinge, dphi=dphi)

    def point(self, u: float) -> np.ndarray:
        """Return the path point at arc length ``u`` (clipped to [0, length])."""
        u = min(max(float(u), 0.0), self.length)
        if self.centre is None:
            return self.start + u * np.array([math.cos(self.direction),
                                              math.sin(self.direction)])
        angle = self.start_angle + math.copysign(u / self.radius, self.dphi)
        return self.centre + self.radius * np.array([math.cos(angle), math.sin(angle)])

    def end(self) -> np.ndarray:
        """Return the exact end point of the path."""
        return self.point(self.length)

    def samples(self, spacing: float = 0.005) -> np.ndarray:
        """Return path points (K, 2) at most ``spacing`` apart, both ends included."""
        count = max(1, int(math.ceil(self.length / spacing)))
        return np.array([self.point(self.length * k / count) for k in range(count + 1)])

    def at(self, t: float) -> Tuple[np.ndarray, float]:
        """Return (tip (2,), progress in [0, 1]) at time ``t`` [s] from the start."""
        if self._trajectory is None:
            return self.start.copy(), 1.0
        if t >= self.duration:
            return self.end(), 1.0
        u = float(self._trajectory.at_time(max(0.0, float(t)))[0][0])
        return self.point(u), min(max(u / self.length, 0.0), 1.0)

    def path_state(self, t: float) -> Tuple[float, float, float]:
        """Return (u, du/dt, d2u/dt2) at time ``t``."""
        if self._trajectory is None:
            return 0.0, 0.0, 0.0
        t = min(max(float(t), 0.0), self.duration)
        pos, vel, acc = self._trajectory.at_time(t)
        return float(pos[0]), float(vel[0]), float(acc[0])
