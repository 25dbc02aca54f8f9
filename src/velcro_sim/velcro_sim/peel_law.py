# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The peel force of a strap: an angle law times a random strength along the strap.

F(psi, s) = k * (1 + v(s)) * m(s) * G*w * f(psi), with psi = phi - theta the
angle between the peeled part and the attached direction. The angle law
f(psi) (``peel_law``) is

- ``'kendall'`` (default): Kendall's thin-film law f = 1 / (1 + cos psi)
  (this plane's convention: G*w at 90 deg, rising without bound as
  psi -> 180 deg);
- ``'constant'``: f = 1, a peel force independent of the angle (the
  strengths of hook-and-loop straps measured at one angle);
- ``'table'``: f linearly interpolated in ``table_psi`` -> ``table_factor``
  and held at the table's end values outside it (a measured peel curve).
  The table is read at |psi| wrapped to [0, pi], as Kendall's law depends
  on cos psi only.

The strength: k is a per-strap factor drawn uniformly in 1 +- ``strength_spread``,
v(s) a smooth variation along the strap of amplitude ``variation_amplitude``
(two sines with random phases and incommensurate wavelengths), and m(s) an
optional stick-slip sawtooth of amplitude ``stick_slip_amplitude`` and period
``stick_slip_spacing``: over each period it rises linearly from 1 - a to 1 + a
and then drops, so the hinge sticks while the resistance builds up and slips
to the next period (random phase; m = 1 when a = 0). The random draws are k,
the two phases of v, then the stick-slip phase only when a > 0, so a strap
without stick-slip consumes the random stream exactly as before.

The elastic strap of the ROS simulator peels where its tension reaches F
(:mod:`velcro_sim.elastic_strap`); the kinematic evaluation reads F as a
peel's end tension when its tension channel is on (:mod:`velcro_eval.episode`).
"""

from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

import numpy as np
from velcro_estimator.strap_model import wrap_angle

# 1 + cos(psi) is floored here so F stays finite at psi = 180 deg (F <= G*w * 1e6).
_MIN_PEEL_DENOMINATOR = 1e-6
# Wavelength ratio of the second sine of the spatial variation (irrational: no common period).
_SECOND_WAVELENGTH = 1.0 / 1.618033988749895
# The angle laws of ``peel_law``.
PEEL_LAWS = ('kendall', 'constant', 'table')
# Fraction of a stick-slip period short of a drop at which the rising branch is read.
_DROP_MARGIN = 1e-9


def check_peel_table(psi: Sequence[float], factor: Sequence[float],
                     where: str = 'peel table') -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
    """
    Return the peel table (psi [rad], factor) as float tuples, or raise ValueError.

    Same length >= 2, psi strictly increasing within [0, pi], every factor
    finite and > 0. ``where`` names the fields in the message.
    """
    try:
        psi = tuple(float(v) for v in psi)
        factor = tuple(float(v) for v in factor)
    except (TypeError, ValueError):
        raise ValueError(f'{where}: psi and factor must be sequences of numbers, '
                         f'got {psi!r} and {factor!r}') from None
    if len(psi) < 2 or len(psi) != len(factor):
        raise ValueError(f'{where}: psi and factor need the same length >= 2, '
                         f'got {len(psi)} and {len(factor)}')
    if not all(math.isfinite(v) and 0.0 <= v <= math.pi for v in psi) \
            or any(b <= a for a, b in zip(psi, psi[1:])):
        raise ValueError(f'{where}: psi must increase strictly within [0, 180] deg, got '
                         f'{[round(math.degrees(v), 6) for v in psi]} deg')
    if not all(math.isfinite(v) and v > 0.0 for v in factor):
        raise ValueError(f'{where}: every factor must be finite and > 0, got {list(factor)}')
    return psi, factor


class PeelLaw:
    """One strap's peel force F(psi, s); draws its strength k and phases from ``rng``."""

    def __init__(self, peel_force: float, strength_spread: float, variation_amplitude: float,
                 variation_wavelength: float, rng: np.random.Generator, *,
                 law: str = 'kendall', table_psi: Optional[Sequence[float]] = None,
                 table_factor: Optional[Sequence[float]] = None,
                 stick_slip_amplitude: float = 0.0, stick_slip_spacing: float = 0.005) -> None:
        """
        Draw k uniform in 1 +- ``strength_spread``, the two phases of v(s), the stick-slip phase.

        ``law`` is one of :data:`PEEL_LAWS`; ``'table'`` needs ``table_psi``
        [rad] and ``table_factor`` (:func:`check_peel_table`). The stick-slip
        phase is drawn only when ``stick_slip_amplitude`` > 0.
        """
        if law not in PEEL_LAWS:
            raise ValueError(f'peel law must be one of {PEEL_LAWS}, got {law!r}')
        if law == 'table':
            if table_psi is None or table_factor is None:
                raise ValueError("peel law 'table' needs table_psi and table_factor")
            table_psi, table_factor = check_peel_table(table_psi, table_factor)
            self._table = (np.array(table_psi), np.array(table_factor))
        self._law = law
        self._peel_force = float(peel_force)
        self._amplitude = float(variation_amplitude)
        self._wavelength = float(variation_wavelength)
        self._stick_amplitude = float(stick_slip_amplitude)
        self._stick_spacing = float(stick_slip_spacing)
        if self._stick_amplitude > 0.0 and not self._stick_spacing > 0.0:
            raise ValueError(f'stick_slip_spacing must be > 0, got {stick_slip_spacing!r}')
        self._strength = float(rng.uniform(1.0 - strength_spread, 1.0 + strength_spread))
        self._phases = rng.uniform(0.0, 2.0 * math.pi, 2)
        self._stick_phase = float(rng.uniform(0.0, 1.0)) if self._stick_amplitude > 0.0 else 0.0

    @classmethod
    def from_config(cls, config, rng: np.random.Generator) -> 'PeelLaw':
        """Build from a config with the peel fields of ``elastic_strap.ElasticStrapConfig``."""
        return cls(config.peel_force, config.strength_spread, config.variation_amplitude,
                   config.variation_wavelength, rng, law=config.peel_law,
                   table_psi=config.peel_table_psi, table_factor=config.peel_table_factor,
                   stick_slip_amplitude=config.stick_slip_amplitude,
                   stick_slip_spacing=config.stick_slip_spacing)

    @property
    def strength(self) -> float:
        """Return this strap's random strength factor k."""
        return self._strength

    @property
    def law(self) -> str:
        """Return the angle law: one of :data:`PEEL_LAWS`."""
        return self._law

    @property
    def stick_slip(self) -> bool:
        """Return True when the strength has a stick-slip sawtooth (amplitude > 0)."""
        return self._stick_amplitude > 0.0

    def stick_slip_at(self, s: float) -> float:
        """Return the stick-slip multiplier m(s) in [1 - a, 1 + a) (1 without stick-slip)."""
        if not self._stick_amplitude > 0.0:
            return 1.0
        u = s / self._stick_spacing + self._stick_phase
        return 1.0 + self._stick_amplitude * (2.0 * (u - math.floor(u)) - 1.0)

    def before_next_drop(self, s: float) -> float:
        """
        Return a point just short of the first stick-slip drop above s [m] (inf without).

        Between s and that point m(s) is continuous (the rising branch);
        the point lies a fraction ``_DROP_MARGIN`` of a period short of the
        drop, safely on the rising side despite rounding.
        """
        if not self._stick_amplitude > 0.0:
            return math.inf
        u = s / self._stick_spacing + self._stick_phase
        end = math.floor(u) + 1.0 - _DROP_MARGIN
        if end <= u:               # s is within the margin of the drop: the next period
            end += 1.0
        return (end - self._stick_phase) * self._stick_spacing

    def strength_at(self, s: float) -> float:
        """Return k * (1 + v(s)) * m(s): the strength factor of the strap at arc length s."""
        u = 2.0 * math.pi * s / self._wavelength
        wave = 0.5 * (math.sin(u + self._phases[0])
                      + math.sin(u / _SECOND_WAVELENGTH + self._phases[1]))
        strength = self._strength * (1.0 + self._amplitude * wave)
        if self._stick_amplitude > 0.0:
            strength *= self.stick_slip_at(s)
        return strength

    def angle_factor(self, psi: float) -> float:
        """Return f(psi) of the angle law: F = k (1 + v) m G*w f(psi)."""
        if self._law == 'kendall':
            return 1.0 / max(1.0 + math.cos(psi), _MIN_PEEL_DENOMINATOR)
        if self._law == 'constant':
            return 1.0
        psi_table, factor = self._table
        return float(np.interp(abs(wrap_angle(psi)), psi_table, factor))

    def peel_force(self, psi: float, s: float) -> float:
        """Return F(psi, s) = k (1 + v(s)) m(s) G*w f(psi) [N] (the module docstring)."""
        if self._law == 'kendall':
            # Kept as the original expression: bit-identical to the Kendall-only law.
            denominator = max(1.0 + math.cos(psi), _MIN_PEEL_DENOMINATOR)
            return self.strength_at(s) * self._peel_force / denominator
        return self.strength_at(s) * self._peel_force * self.angle_factor(psi)
