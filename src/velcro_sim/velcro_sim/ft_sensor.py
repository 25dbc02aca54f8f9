# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Simulated wrist force/torque sensor: the strap's pull on the tip, in the tool frame.

Per sample: the true in-plane force (tension times the unit vector from the
tip to the hinge), rotated in the plane by a direction error delta, becomes a
3-D vector in ``base_frame`` (``PlaneFrame.vector_to_base``) and then in the
tool frame (R_tool^T f, R_tool from FK); it is multiplied by ``force_sign``
(GeometryConfig: +1 reports the force the strap exerts on the tool). The
torque is that of the force applied at ``tool_offset`` about the tool frame's
origin, offset x f. On top: white noise N(0, sigma^2) per sample on every
force and torque axis, and a constant bias (default a small non-zero force,
so the force loop's tare matters).

The direction error delta ~ N(0, ``direction_error_std``^2) models what
averaging cannot remove (gripper compliance, misalignment over a motion). It
is constant during a motion and redrawn when the tip starts moving after
having been at rest (speed below ``rest_speed`` for ``rest_duration``): the
sim cannot see primitives, only motion.

Two optional per-sample errors of the in-plane force (both off by default)
model noise that follows the pull rather than the sensor axes: a fresh
direction noise eps ~ N(0, ``direction_noise_std``^2) added to delta (unlike
delta, dwell averaging of beta, eq. (5), reduces it), and a magnitude noise
N(0, ``magnitude_noise_std``^2) along the (rotated) force direction. Each is
drawn only when its std is > 0, so with both off the random stream is that
of the sensor without them.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Tuple

import numpy as np
from velcro_estimator.geometry import GeometryConfig, PlaneFrame
from velcro_estimator.params import check_ranges, param


@dataclass(frozen=True)
class FTSensorConfig:
    """Noise model of the F/T sensor (SI units: N, N m, m/s, s, rad)."""

    force_noise_std: float = param(0.2, 'white noise per sample on each force axis [N]',
                                   low=0.0, high=100.0)
    torque_noise_std: float = param(0.01, 'white noise per sample on each torque axis [N m]',
                                    low=0.0, high=10.0)
    direction_error_std: float = param(math.radians(1.0), 'in-plane force direction error, '
                                       'redrawn per motion', low=0.0, high=math.radians(45.0),
                                       deg=True)
    direction_noise_std: float = param(0.0, 'in-plane force direction noise, drawn per sample '
                                       '(on top of the per-motion error; 0: off)', low=0.0,
                                       high=math.radians(45.0), deg=True)
    magnitude_noise_std: float = param(0.0, 'white noise per sample along the in-plane force '
                                       'direction (0: off) [N]', low=0.0, high=100.0)
    force_bias: Tuple[float, float, float] = param(
        (0.3, -0.2, 0.4), 'constant force bias in the tool frame [N]')
    torque_bias: Tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), 'constant torque bias in the tool frame [N m]')
    rest_speed: float = param(0.002, 'tip speed below which the tip is at rest [m/s]',
                              low=0.0, high=10.0)
    rest_duration: float = param(0.05, 'time at rest after which a new motion redraws the '
                                 'direction error [s]', low=0.0, high=100.0)

    def __post_init__(self) -> None:
        """Validate: finite scalars in range, biases three finite numbers."""
        check_ranges(self)
        for name in ('force_bias', 'torque_bias'):
            value = getattr(self, name)
            vector = tuple(float(v) for v in value)
            if len(vector) != 3 or not all(math.isfinite(v) for v in vector):
                raise ValueError(f'FTSensorConfig.{name} must be 3 finite numbers, '
                                 f'got {value!r}')
            object.__setattr__(self, name, vector)


class FTSensor:
    """The sensor model (see the module docstring); all randomness from ``rng``."""

    def __init__(self, config: FTSensorConfig, geometry: GeometryConfig,
                 rng: np.random.Generator) -> None:
        """Build the sensor for the strap plane and tool offset of ``geometry``."""
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator')
        self.config = config
        self._plane = PlaneFrame.from_geometry(geometry)
        self._offset = np.asarray(geometry.tool_offset, dtype=float)
        self._sign = float(geometry.force_sign)
        self._force_bias = np.asarray(config.force_bias, dtype=float)
        self._torque_bias = np.asarray(config.torque_bias, dtype=float)
        self._rng = rng
        self._rest_time = math.inf        # the tip starts at rest
        self._moving = False
        self._delta = 0.0
        self.motions = 0                  # direction errors drawn

    @property
    def direction_error(self) -> float:
        """Return the current in-plane direction error delta [rad]."""
        return self._delta

    def _track_motion(self, tip_speed: float, dt: float) -> None:
        cfg = self.config
        if tip_speed < cfg.rest_speed:
            self._rest_time += dt
            self._moving = False
            return
        if not self._moving and self._rest_time >= cfg.rest_duration:
            self._delta = float(self._rng.normal(0.0, cfg.direction_error_std))
            self.motions += 1
        self._moving = True
        self._rest_time = 0.0

    def sample(self, force_plane, tool_rotation: np.ndarray, tip_speed: float,
               dt: float) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return one (force (3,), torque (3,)) sample in the tool frame.

        ``force_plane`` (2,): the true in-plane force of the strap on the tip
        [N]; ``tool_rotation`` (3, 3): the tool frame in ``base_frame`` (FK);
        ``tip_speed`` [m/s] and ``dt`` [s] drive the motion detection.
        """
        fx, fy = float(force_plane[0]), float(force_plane[1])
        if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(tip_speed)
                and math.isfinite(dt) and dt >= 0.0):
            raise ValueError('FTSensor.sample needs a finite force, tip speed and dt >= 0')
        self._track_motion(tip_speed, dt)
        cfg = self.config
        angle = self._delta
        if cfg.direction_noise_std > 0.0:
            angle += float(self._rng.normal(0.0, cfg.direction_noise_std))
        c, s = math.cos(angle), math.sin(angle)
        rotated = (c * fx - s * fy, s * fx + c * fy)
        if cfg.magnitude_noise_std > 0.0:
            extra = float(self._rng.normal(0.0, cfg.magnitude_noise_std))
            norm = math.hypot(fx, fy)
            if norm > 0.0:         # no direction to add it along for a zero force
                rotated = (rotated[0] * (1.0 + extra / norm), rotated[1] * (1.0 + extra / norm))
        force = self._sign * (tool_rotation.T @ self._plane.vector_to_base(rotated))
        torque = np.cross(self._offset, force)
        noise = self._rng.normal(0.0, 1.0, 6)
        force = force + self._force_bias + cfg.force_noise_std * noise[:3]
        torque = torque + self._torque_bias + cfg.torque_noise_std * noise[3:]
        return force, torque
