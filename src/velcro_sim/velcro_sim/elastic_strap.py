# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Elastic ground-truth strap driven continuously by the tip (one call per sim tick).

The surface, scenario, state layout and irreversible hinge are those of
:mod:`velcro_sim.strap_sim`; the difference is that the peeled part is an
elastic band of natural length s_h (the arc length peeled), so the hinge
advances by a force balance instead of geometry:

- tension T of the stretch e = |E - C(s_h)| - s_h: T = EA * max(0, e) / s_h
  (an axial stiffness EA: the band softens as it gets longer), or, when
  ``spring_rate`` k_s > 0, T = k_s * max(0, e) whatever its length (a spring
  of constant rate, e.g. a compliant gripper or a stand-in model); the strap
  is slack (T = 0) when the tip is closer to the hinge than r = s_h;
- peel force F(psi, s): Kendall's, a constant or a tabulated angle law with
  the strap's random strength and optional stick-slip
  (:class:`velcro_sim.peel_law.PeelLaw`);
- when T(s_h) >= F the strap peels: the new hinge is the first s > s_h with
  T(s) = F(psi(s), s), i.e. the root of h(s) = |E - C(s)| - s - F c(s) with
  the compliance c(s) = s / EA (or 1 / k_s) (``brentq`` through
  ``strap_sim.first_root``; with stick-slip the search runs one sawtooth
  period at a time, so it stops in the first period that holds). As the
  stiffness -> inf this is StrapSim's |E - C(s)| = s (eq. 3 on the true
  curve). If h(L) >= 0 the strap's end comes off: ``finished``, no tension
  after that;
- a grip that slips (``grip_slip_at``, a fault to test against): once the
  hinge reaches that arc length the strap slides ``grip_slip_length`` through
  the gripper, and from then on the free part is that much longer than the
  length peeled (the tension drops; the state's r stays the length peeled).

Per tick it also integrates the true energy cost E of eq. (9) with
``velcro_estimator.strap_model.path_cost`` on the previous and the new true
state (s = 0 when the tick peeled, else s = 1), and latches ``forbidden``
when a tick peels with phi - theta in the planner's forbidden zone
(``velcro_controller.planner.forbidden_zone``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np
from velcro_controller.planner import forbidden_zone
from velcro_estimator.params import check_ranges, param
from velcro_estimator.strap_model import CostWeights, NON_PEELING, path_cost, PEELING
from velcro_sim.peel_law import check_peel_table, PEEL_LAWS, PeelLaw
from velcro_sim.scenarios import Scenario
from velcro_sim.strap_sim import _finite, first_root, SurfaceStrap


@dataclass(frozen=True)
class ElasticStrapConfig:
    """Strap physics of the ROS simulator (SI units: N, m, rad)."""

    stiffness: float = param(4000.0, 'axial stiffness EA of the strap (nylon webbing: kN) '
                             '[N]', low=1.0, high=1e15)
    spring_rate: float = param(0.0, 'when > 0: the peeled part is a spring of this constant '
                               'rate, T = rate * stretch whatever r (0: EA * stretch / r) '
                               '[N/m]', low=0.0, high=1e15)
    peel_law: str = param('kendall', "angle law of the peel force: 'kendall' (G*w / (1 + cos "
                          "psi)), 'constant' (G*w) or 'table' (G*w * f(psi) from the table)")
    peel_table_psi: Tuple[float, ...] = param(
        (0.0, math.pi), "peel_law 'table': phi - theta of the table points, increasing in "
        '[0, 180] deg', deg=True)
    peel_table_factor: Tuple[float, ...] = param(
        (1.0, 1.0), "peel_law 'table': f(psi) > 0 at the table points (linear in between, "
        'held beyond the ends)')
    peel_force: float = param(4.0, 'nominal peel force G*w at phi - theta = 90 deg [N]',
                              low=0.01, high=1e4)
    strength_spread: float = param(0.2, 'per-strap strength factor uniform in 1 +- this',
                                   low=0.0, high=0.9)
    variation_amplitude: float = param(0.1, 'smooth variation of the strength along s '
                                       '(relative amplitude)', low=0.0, high=0.9)
    variation_wavelength: float = param(0.08, 'wavelength of the strength variation [m]',
                                        low=0.001, high=100.0)
    stick_slip_amplitude: float = param(0.0, 'stick-slip: sawtooth of the strength along s '
                                        'from 1 - this to 1 + this per period (0: off)',
                                        low=0.0, high=0.9)
    stick_slip_spacing: float = param(0.005, 'period of the stick-slip sawtooth along s [m]',
                                      low=1e-4, high=100.0)
    grip_slip_at: float = param(0.0, 'the strap slips through the gripper once the hinge '
                                'reaches this arc length (0: never) [m]', low=0.0, high=100.0)
    grip_slip_length: float = param(0.03, 'how far it slips: the free part is that much longer, '
                                    'the tension lost [m]', low=0.0, high=1.0)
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
        """Validate the ranges, the peel law and its table (ValueError naming the field)."""
        check_ranges(self)
        if self.peel_law not in PEEL_LAWS:
            raise ValueError(f'ElasticStrapConfig.peel_law must be one of {PEEL_LAWS}, '
                             f'got {self.peel_law!r}')
        psi, factor = check_peel_table(
            self.peel_table_psi, self.peel_table_factor,
            'ElasticStrapConfig.peel_table_psi / peel_table_factor')
        object.__setattr__(self, 'peel_table_psi', psi)
        object.__setattr__(self, 'peel_table_factor', factor)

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
        self._slip = 0.0                  # how far the strap slipped through the gripper
        self._slipped = False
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
        free = self._s + self._slip
        stretch = max(0.0, self._gap(self._s) - free)
        if self._config.spring_rate > 0.0:
            return self._config.spring_rate * stretch
        return self._config.stiffness * stretch / free

    @property
    def taut(self) -> bool:
        """Return True when attached and under tension."""
        return self.tension > 0.0

    @property
    def slack(self) -> bool:
        """Return True when attached and the tip is closer to the hinge than r."""
        return not self._finished and self._gap(self._s) < self._s + self._slip

    def strength_at(self, s: float) -> float:
        """Return k * (1 + v(s)) * m(s): the strength factor of the strap at arc length s."""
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
        slip_at = self._config.grip_slip_at
        if 0.0 < slip_at <= self._s and not self._slipped:
            self._slip, self._slipped = self._config.grip_slip_length, True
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
        """
        Return h(s) = |E - C(s)| - s - F(psi(s), s) c(s): > 0 where the strap peels at s.

        The compliance c(s) is s / EA, or 1 / ``spring_rate`` when that is > 0:
        h = 0 is T = F under the tension law of :attr:`tension`.
        """
        free = s + self._slip
        stretch = self._gap(s, tip) - free
        force = self.peel_force(self._psi_at(s, tip), s)
        if self._config.spring_rate > 0.0:
            return stretch - force / self._config.spring_rate
        return stretch - force * free / self._config.stiffness

    def _solve_hinge(self, tip) -> float:
        """
        Return the first root of h above s_h, given h(s_h) > 0 > h(L).

        With stick-slip, h jumps up at every drop of the sawtooth (F falls), so
        the search runs over one rising branch at a time: the first branch
        whose end (just short of its drop) has h <= 0 holds the root; h > 0
        there stays > 0 across the drop, so the next branch is bracketed too.
        """
        low = self._s
        high = self._length
        if self._law.stick_slip:
            end = self._law.before_next_drop(low)
            while end < high and self._excess(end, tip) > 0.0:
                low = end
                end = self._law.before_next_drop(end)
            high = min(end, high)
        slope = max(1.0 + math.cos(self._psi_at(low, tip)), 1e-3)
        return first_root(lambda s: self._excess(s, tip), low, high,
                          2.0 * self._excess(low, tip) / slope + 1e-9)
