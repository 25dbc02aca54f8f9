# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Elastic ground-truth strap driven continuously by the tip (one call per sim tick).

The surface, scenario, state layout and irreversible hinge are those of
:mod:`velcro_sim.strap_sim`; the difference is that the peeled part is an
elastic band of axial stiffness EA and natural length s_h (the arc length
peeled), so the hinge advances by a force balance instead of geometry:

- tension T = EA * max(0, |E - C(s_h)| - s_h) / s_h; the strap is slack
  (T = 0) when the tip is closer to the hinge than r = s_h;
- peel force F(psi, s): Kendall's law with the strap's random strength
  (:class:`velcro_sim.peel_law.PeelLaw`);
- when T(s_h) >= F the strap peels: the new hinge is the first s > s_h with
  T(s) = F(psi(s), s), i.e. the root of h(s) = |E - C(s)| - s - F s / EA
  (``brentq`` through ``strap_sim.first_root``). As EA -> inf this is
  StrapSim's |E - C(s)| = s (eq. 3 on the true curve). If h(L) >= 0 the
  strap's end comes off: ``finished``, no tension after that.

Per tick it also integrates the true energy cost E of eq. (9) with
``velcro_estimator.strap_model.path_cost`` on the previous and the new true
state (s = 0 when the tick peeled, else s = 1), and latches ``forbidden``
when a tick peels with phi - theta in the planner's forbidden zone
(``velcro_controller.planner.forbidden_zone``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np
from velcro_controller.planner import forbidden_zone
from velcro_estimator.params import check_ranges, param
from velcro_estimator.strap_model import CostWeights, NON_PEELING, path_cost, PEELING
from velcro_sim.peel_law import PeelLaw
from velcro_sim.scenarios import Scenario
from velcro_sim.strap_sim import _finite, first_root, SurfaceStrap


@dataclass(frozen=True)
class ElasticStrapConfig:
    """Strap physics of the ROS simulator (SI units: N, m, rad)."""

    stiffness: float = param(4000.0, 'axial stiffness EA of the strap (nylon webbing: kN) '
                             '[N]', low=1.0, high=1e15)
    peel_force: float = param(4.0, 'nominal peel force G*w at phi - theta = 90 deg [N]',
                              low=0.01, high=1e4)
    strength_spread: float = param(0.2, 'per-strap strength factor uniform in 1 +- this',
                                   low=0.0, high=0.9)
    variation_amplitude: float = param(0.1, 'smooth variation of the strength along s '
                                       '(relative amplitude)', low=0.0, high=0.9)
    variation_wavelength: float = param(0.08, 'wavelength of the strength variation [m]',
                                        low=0.001, high=100.0)
    initial_slack: float = param(0.003, 'the tip starts this much closer to the hinge than r '
                                 '[m] (an episode starts slack)', low=0.0, high=0.05)
    forbidden_margin: float = param(math.radians(5.0), 'forbidden zone: phi - theta below '
                                    'this or above 180 deg minus this', low=0.0,
                                    high=math.radians(89.0), deg=True)
    c1_per_cm: float = param(1.0, 'cost weight c1 of eq. (9), per cm peeled', low=0.0,
                             high=1e6)
    c2_per_rad: float = param(1.0, 'cost weight c2 of eq. (9), per rad rotated', low=0.0,
                              high=1e6)

    def __post_init__(self) -> None:
        """Validate every field against its range (ValueError naming it)."""
        check_ranges(self)

    @property
    def weights(self) -> CostWeights:
        """Return the cost weights of eq. (9)."""
        return CostWeights(self.c1_per_cm, self.c2_per_rad)


@dataclass(frozen=True)
class StrapTick:
    """Outcome of one tick: peeled arc length [m], cost increment, tension and peel force [N]."""

    peeled: float
    cost: float
    tension: float
    peel_force: float
    taut: bool
    finished: bool


class ElasticStrap(SurfaceStrap):
    """The elastic strap on a scenario's surface (see the module docstring)."""

    PHI_MIN_DISTANCE = 1e-12

    def __init__(self, scenario: Scenario, config: Optional[ElasticStrapConfig],
                 rng: np.random.Generator) -> None:
        """Place the strap: hinge at ``initial_peeled``, tip ``initial_slack`` short of taut."""
        super().__init__(scenario, config, rng, ElasticStrapConfig)
        config = self._config
        self._weights = config.weights
        if config.initial_slack >= self._s:
            raise ValueError(f'initial_slack {config.initial_slack!r} m must be shorter than '
                             f'the initial peeled length {self._s!r} m')
        self._law = PeelLaw.from_config(config, rng)
        self._place_tip(self._s - config.initial_slack)
        self._forbidden = False
        self._cost = 0.0
        self._state = self.true_state()

    # --- read-only views -------------------------------------------------------------------

    @property
    def strength(self) -> float:
        """Return this strap's random strength factor k."""
        return self._law.strength

    @property
    def forbidden(self) -> bool:
        """Return True once a tick peeled with phi - theta in the forbidden zone."""
        return self._forbidden

    @property
    def cost(self) -> float:
        """Return the true energy cost E of eq. (9) so far (paper units)."""
        return self._cost

    @property
    def tension(self) -> float:
        """Return the tension of the peeled part [N] (0 when slack or finished)."""
        if self._finished:
            return 0.0
        return self._config.stiffness * max(0.0, self._gap(self._s) - self._s) / self._s

    @property
    def taut(self) -> bool:
        """Return True when attached and under tension."""
        return self.tension > 0.0

    @property
    def slack(self) -> bool:
        """Return True when attached and the tip is closer to the hinge than r."""
        return not self._finished and self._gap(self._s) < self._s

    def strength_at(self, s: float) -> float:
        """Return k * (1 + v(s)): the strength factor of the strap at arc length s."""
        return self._law.strength_at(s)

    def peel_force(self, psi: float, s: float) -> float:
        """Return F(psi, s) [N] (:class:`velcro_sim.peel_law.PeelLaw`)."""
        return self._law.peel_force(psi, s)

    def current_peel_force(self) -> float:
        """Return the peel force at the current hinge and tip direction [N]."""
        return self.peel_force(self._psi_at(self._s, self._tip), self._s)

    # --- the tick --------------------------------------------------------------------------

    def step(self, tip) -> StrapTick:
        """Move the tip to ``tip`` (2,) [m]: solve the hinge, update cost and forbidden flag."""
        tip = (_finite(tip[0], 'tip x'), _finite(tip[1], 'tip y'))
        self._tip = tip
        s_old = self._s
        if not self._finished:
            if self._excess(self._s, tip) > 0.0:
                if self._excess(self._length, tip) >= 0.0:
                    self._s = self._length
                    self._finished = True
                else:
                    self._s = max(self._s, self._solve_hinge(tip))
            self._update_phi()
        peeled = self._s - s_old
        state = self.true_state()
        cost = 0.0
        if not np.array_equal(state, self._state):
            kind = PEELING if peeled > 0.0 else NON_PEELING
            cost = path_cost(np.stack([self._state, state]), kind, self._weights)
        self._cost += cost
        self._state = state
        if peeled > 0.0 and forbidden_zone(state[3], state[2],
                                           math.degrees(self._config.forbidden_margin)):
            self._forbidden = True
        return StrapTick(peeled=peeled, cost=cost, tension=self.tension,
                         peel_force=self.current_peel_force(), taut=self.taut,
                         finished=self._finished)

    # --- internals -------------------------------------------------------------------------

    def _psi_at(self, s: float, tip) -> float:
        """Return psi = phi - theta for a hinge at s and the tip (phi: direction C(s) -> E)."""
        x, y, theta = self._surface.pose(s)
        return math.atan2(tip[1] - y, tip[0] - x) - theta

    def _excess(self, s: float, tip) -> float:
        """Return h(s) = |E - C(s)| - s - F(psi(s), s) s / EA: > 0 where the strap peels at s."""
        stretch = self._gap(s, tip) - s
        return stretch - self.peel_force(self._psi_at(s, tip), s) * s / self._config.stiffness

    def _solve_hinge(self, tip) -> float:
        """Return the first root of h above s_h, given h(s_h) > 0 > h(L)."""
        low = self._s
        slope = max(1.0 + math.cos(self._psi_at(low, tip)), 1e-3)
        return first_root(lambda s: self._excess(s, tip), low, self._length,
                          2.0 * self._excess(low, tip) / slope + 1e-9)
