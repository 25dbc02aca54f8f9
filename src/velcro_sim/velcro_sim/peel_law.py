# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The peel force of a strap: Kendall's thin-film law with a random strength.

F(psi, s) = k * (1 + v(s)) * G*w / (1 + cos psi), with psi = phi - theta the
angle between the peeled part and the attached direction (this plane's
convention: G*w at 90 deg, rising without bound as psi -> 180 deg); k is a
per-strap strength factor drawn uniformly in 1 +- ``strength_spread``, v(s) a
smooth variation along the strap of amplitude ``variation_amplitude`` (two
sines with random phases and incommensurate wavelengths).  The elastic strap
of the ROS simulator peels where its tension reaches F
(:mod:`velcro_sim.elastic_strap`); the kinematic evaluation reads F as a
peel's end tension when its tension channel is on (:mod:`velcro_eval.episode`).
"""

from __future__ import annotations

import math

import numpy as np

# 1 + cos(psi) is floored here so F stays finite at psi = 180 deg (F <= G*w * 1e6).
_MIN_PEEL_DENOMINATOR = 1e-6
# Wavelength ratio of the second sine of the spatial variation (irrational: no common period).
_SECOND_WAVELENGTH = 1.0 / 1.618033988749895


class PeelLaw:
    """One strap's peel force F(psi, s); draws its strength k and phases from ``rng``."""

    def __init__(self, peel_force: float, strength_spread: float, variation_amplitude: float,
                 variation_wavelength: float, rng: np.random.Generator) -> None:
        """Draw k uniform in 1 +- ``strength_spread``, then the two phases of v(s)."""
        self._peel_force = float(peel_force)
        self._amplitude = float(variation_amplitude)
        self._wavelength = float(variation_wavelength)
        self._strength = float(rng.uniform(1.0 - strength_spread, 1.0 + strength_spread))
        self._phases = rng.uniform(0.0, 2.0 * math.pi, 2)

    @classmethod
    def from_config(cls, config, rng: np.random.Generator) -> 'PeelLaw':
        """Build from a config with the peel fields of ``elastic_strap.ElasticStrapConfig``."""
        return cls(config.peel_force, config.strength_spread, config.variation_amplitude,
                   config.variation_wavelength, rng)

    @property
    def strength(self) -> float:
        """Return this strap's random strength factor k."""
        return self._strength

    def strength_at(self, s: float) -> float:
        """Return k * (1 + v(s)): the strength factor of the strap at arc length s."""
        u = 2.0 * math.pi * s / self._wavelength
        wave = 0.5 * (math.sin(u + self._phases[0])
                      + math.sin(u / _SECOND_WAVELENGTH + self._phases[1]))
        return self._strength * (1.0 + self._amplitude * wave)

    def peel_force(self, psi: float, s: float) -> float:
        """Return F(psi, s) = k (1 + v(s)) G*w / (1 + cos psi) [N]."""
        denominator = max(1.0 + math.cos(psi), _MIN_PEEL_DENOMINATOR)
        return self.strength_at(s) * self._peel_force / denominator
