# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Ground-truth strap simulator: exact hinge advance on the true surface, slack, noisy sensing.

The strap lies on the scenario's surface C(s) from arc length 0 (its free
end, held by the gripper) to L = ``strap_length``. The hinge is at arc length
s_h; the part from 0 to s_h is peeled and, when taut, straight from the hinge
H = C(s_h) to the tip E, so |E - H| = r = s_h (inextensible strap).

The true state is the paper's eq. (1), X = [h_x, h_y, θ, φ, r], with
θ = tangent angle of the surface at the hinge (towards the attached part,
continuous along s) and φ = world angle from the hinge to the tip. φ is kept
continuous over the whole episode (unwrapped against its previous value), so
a caller can integrate |dφ| along ``Motion.path`` without 2π jumps;
``relative_angle()`` gives φ - θ wrapped to (-π, π].

A tip motion moves E; the new hinge is the solution of |E - C(s)| = s for
s in [s_h, L]. g(s) = |E - C(s)| - s is non-increasing (C is 1-Lipschitz), so:
g(s_h) <= 0 means no peeling (taut if = 0, slack if < 0); g(L) >= 0 means the
whole strap comes off; otherwise the root is found by safeguarded Newton
(``hinge_root``). This is the exact counterpart, on the true curve, of the paper's
local constraint eq. (3); it does not use the estimator's model. Peeling is
irreversible: s_h never decreases.

When the strap comes off, the motion stops at the exact tip position where
|E - C(L)| = L (found by ``brentq`` along the sub-step), the hinge is at the
strap's end and ``finished`` is set; later actions are no-ops.

Observations follow eqs. (4)-(6): the tip with N(0, tip_noise_std²) per axis
and, when taut, the tension (magnitude ``tension`` times 1 + N(0,
force_noise_rel²), clipped at 0) along the unit vector from the tip to the
hinge, rotated by N(0, beta_noise_std²); β is the angle of that force, so
β = φ + π + noise (eq. 5). Slack (or finished): zero force, β = NaN.
All randomness comes from the injected ``numpy.random.Generator``; each
``observe()`` draws exactly four normals, taut or not.
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional, Tuple

import numpy as np
from scipy.optimize import brentq
from velcro_estimator.strap_model import wrap_angle

from velcro_sim.scenarios import Scenario

HX, HY, THETA, PHI, R = range(5)

SLACK_TOLERANCE = 1e-9        # m: |E - H| < r - SLACK_TOLERANCE is slack
ROOT_XTOL = 1e-14             # m: absolute tolerance of the hinge and detach roots
_ROOT_RTOL = 4.0 * np.finfo(float).eps
_MAX_ROOT_ITERATIONS = 200   # bisection alone halves [s_h, L] to ROOT_XTOL in ~50


def _finite(value, name: str) -> float:
    """Return ``value`` as a float, or raise ValueError when it is not a finite number."""
    if isinstance(value, bool):
        raise ValueError(f'{name} must be a finite number, got {value!r}')
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a finite number, got {value!r}') from None
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return value


def first_root(func: Callable[[float], float], low: float, high: float,
               step: float) -> float:
    """
    Return a root of ``func`` in [low, high], given func(low) > 0 >= func(high).

    The bracket is walked up from ``low`` by ``step``, growing fourfold, until
    ``func`` is <= 0 (the first sign change on that grid: the hinge nearest to
    the current one), then refined with ``brentq`` (tolerance ``ROOT_XTOL``).
    """
    while low + step < high:
        candidate = low + step
        if func(candidate) <= 0.0:
            high = candidate
            break
        low = candidate
        step *= 4.0
    return brentq(func, low, high, xtol=ROOT_XTOL, rtol=_ROOT_RTOL)


def hinge_root(pose: Callable[[float], Tuple[float, float, float]], tip: Tuple[float, float],
               low: float, pose_low: Tuple[float, float, float], high: float):
    """
    Return the hinge s in (low, high) with |E - C(s)| = s, and the pose (x, y, θ) there.

    Requires g(low) > 0 > g(high) for g(s) = |E - C(s)| - s; ``pose_low`` is
    pose(low). Safeguarded Newton from ``low``: g' = -(E - C)·C'/|E - C| - 1 lies in
    [-2, 0] (C is unit-speed), so g is monotone and a step that would leave the
    bracket bisects it instead. Converges quadratically from the previous sub-step's
    hinge; stops when the step is below ``ROOT_XTOL`` + 4 eps s (brentq's test).
    """
    ex, ey = tip
    s = low
    x, y, theta = pose_low
    for _ in range(_MAX_ROOT_ITERATIONS):
        dx, dy = ex - x, ey - y
        dist = math.hypot(dx, dy)
        g = dist - s
        if g > 0.0:
            low = s
        elif g < 0.0:
            high = s
        else:
            break
        slope = -(dx * math.cos(theta) + dy * math.sin(theta)) / dist - 1.0
        nxt = s - g / slope if slope < 0.0 else high
        if not low < nxt < high:
            nxt = 0.5 * (low + high)
        done = abs(nxt - s) <= ROOT_XTOL + _ROOT_RTOL * abs(nxt)
        s = nxt
        x, y, theta = pose(s)
        if done:
            break
    else:
        raise RuntimeError(f'hinge_root: no convergence in [{low!r}, {high!r}]')
    return s, (x, y, theta)


@dataclass(frozen=True)
class SimConfig:
    """
    Simulator noise and discretization (SI units: m, rad, N).

    ``substeps``: sub-steps per action at which the hinge is solved and the
    true state recorded in ``Motion.path`` (K = substeps, K + 1 rows).
    """

    beta_noise_std: float = math.radians(1.0)
    tip_noise_std: float = 0.0005
    force_noise_rel: float = 0.05
    tension: float = 5.0
    substeps: int = 10

    def __post_init__(self) -> None:
        """Validate: finite and non-negative noise, positive tension, integer substeps >= 1."""
        for name in ('beta_noise_std', 'tip_noise_std', 'force_noise_rel', 'tension'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise ValueError(f'SimConfig.{name} must be a number, got {value!r}')
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f'SimConfig.{name} must be finite and >= 0, got {value!r}')
            object.__setattr__(self, name, float(value))
        if self.tension <= 0.0:
            raise ValueError(f'SimConfig.tension must be > 0, got {self.tension!r}')
        substeps = self.substeps
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) \
                or substeps < 1:
            raise ValueError(f'SimConfig.substeps must be an integer >= 1, got {substeps!r}')
        object.__setattr__(self, 'substeps', int(substeps))


@dataclass(frozen=True, eq=False)
class Observation:
    """One noisy observation, eq. (4): tip (2,) [m], force (2,) [N], β [rad], taut."""

    tip: np.ndarray
    force: np.ndarray
    beta: float
    taut: bool


@dataclass(frozen=True, eq=False)
class Motion:
    """
    The outcome of one action.

    ``path``: (K + 1, 5) true states [h_x, h_y, θ, φ, r] at the start and
    after each sub-step (rows after the strap came off repeat the final
    state); ``peeled``: arc length peeled by the action (m); ``slack``:
    |E - H| < r - 1e-9 at the end; ``finished``: the whole strap is peeled;
    ``tips``: (K + 1, 2) true tip positions along the motion.
    """

    path: np.ndarray
    peeled: float
    slack: bool
    finished: bool
    tips: Optional[np.ndarray] = None


class SurfaceStrap:
    """
    The state both ground-truth straps share: hinge arc length, unwrapped φ, tip, finished.

    ``StrapSim`` (geometric hinge) and ``velcro_sim.elastic_strap.ElasticStrap``
    (force balance) derive from it; each places the tip and advances the hinge
    its own way. φ is kept continuous (unwrapped against its previous value).
    """

    #: Hinge-to-tip distance (m) below which the direction, hence φ, is left as it was.
    PHI_MIN_DISTANCE = 1e-15

    def __init__(self, scenario: Scenario, config, rng: np.random.Generator,
                 config_type: type) -> None:
        """Check the arguments (``None`` -> ``config_type()``); hinge at ``initial_peeled``."""
        if not isinstance(scenario, Scenario):
            raise TypeError('scenario must be a velcro_sim.scenarios.Scenario')
        if config is None:
            config = config_type()
        if not isinstance(config, config_type):
            name = config_type.__name__
            article = 'an' if name[0] in 'AEIOU' else 'a'
            raise TypeError(f'config must be {article} {name} or None')
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator')
        self._scenario = scenario
        self._config = config
        self._rng = rng
        self._surface = scenario.surface()
        self._length = scenario.strap_length
        self._s = scenario.initial_peeled
        self._phi = scenario.initial_phi
        self._finished = False
        self._tip = (math.nan, math.nan)

    def _place_tip(self, reach: float) -> None:
        """Put the tip at distance ``reach`` (m) from the hinge along φ."""
        hx, hy, _ = self._surface.pose(self._s)
        self._tip = (hx + reach * math.cos(self._phi), hy + reach * math.sin(self._phi))

    # --- read-only views -------------------------------------------------------------------

    @property
    def scenario(self) -> Scenario:
        """Return the scenario."""
        return self._scenario

    @property
    def config(self):
        """Return the configuration."""
        return self._config

    @property
    def surface(self):
        """Return the true surface."""
        return self._surface

    @property
    def strap_length(self) -> float:
        """Return the strap length L (m)."""
        return self._length

    @property
    def tip(self) -> np.ndarray:
        """Return the true tip position E (2,) (m)."""
        return np.array(self._tip)

    @property
    def hinge_s(self) -> float:
        """Return the hinge's arc length s_h (m), the peeled length r."""
        return self._s

    @property
    def hinge(self) -> np.ndarray:
        """Return the true hinge position H = C(s_h) (2,) (m)."""
        x, y, _ = self._surface.pose(self._s)
        return np.array([x, y])

    @property
    def finished(self) -> bool:
        """Return True once the whole strap is peeled (its end came off)."""
        return self._finished

    def true_state(self) -> np.ndarray:
        """Return the true state [h_x, h_y, θ, φ, r] (5,), eq. (1) (φ unwrapped)."""
        return np.array(self._state_at(self._surface.pose(self._s)))

    def relative_angle(self) -> float:
        """Return the true φ - θ wrapped to (-π, π] (the forbidden-zone quantity)."""
        _, _, theta = self._surface.pose(self._s)
        return wrap_angle(self._phi - theta)

    # --- internals -------------------------------------------------------------------------

    def _gap(self, s: Optional[float] = None, tip=None) -> float:
        """Return |E - C(s)| (m); by default at the hinge and for the current tip."""
        tip = self._tip if tip is None else tip
        x, y, _ = self._surface.pose(self._s if s is None else s)
        return math.hypot(tip[0] - x, tip[1] - y)

    def _state_at(self, hinge: Tuple[float, float, float]) -> Tuple[float, ...]:
        """Return the true state as a tuple, given the surface pose (x, y, θ) at the hinge."""
        return (hinge[0], hinge[1], hinge[2], self._phi, self._s)

    def _update_phi(self, hinge: Optional[Tuple[float, float, float]] = None) -> None:
        """
        Set φ to the direction hinge -> tip, unwrapped against the previous φ.

        ``hinge``: the surface pose (x, y, θ) at the hinge, when the caller has it.
        """
        x, y, _ = self._surface.pose(self._s) if hinge is None else hinge
        dx, dy = self._tip[0] - x, self._tip[1] - y
        if math.hypot(dx, dy) > self.PHI_MIN_DISTANCE:
            self._phi += wrap_angle(math.atan2(dy, dx) - self._phi)


class StrapSim(SurfaceStrap):
    """The ground-truth strap on a scenario's surface (see the module docstring)."""

    def __init__(self, scenario: Scenario, config: Optional[SimConfig],
                 rng: np.random.Generator) -> None:
        """Place the strap: hinge at ``initial_peeled``, peeled part at ``initial_phi``."""
        super().__init__(scenario, config, rng, SimConfig)
        self._place_tip(self._s)

    @property
    def slack(self) -> bool:
        """Return True when the tip is closer to the hinge than r (zero tension)."""
        return self._gap() < self._s - SLACK_TOLERANCE

    @property
    def taut(self) -> bool:
        """Return True when the strap is attached and its peeled part is taut."""
        return not self._finished and not self.slack

    def true_beta(self) -> float:
        """Return the noise-free β = φ + π wrapped to (-π, π], eq. (5) without noise."""
        return wrap_angle(self._phi + math.pi)

    # --- actions -------------------------------------------------------------------------

    def move_tip(self, alpha: float, d: float) -> Motion:
        """
        Move the tip by ``d`` >= 0 (m) along world angle ``alpha`` (rad): a peeling action.

        The hinge is solved exactly at each of the K sub-steps; see the module
        docstring. After the strap is finished this is a no-op.
        """
        alpha = _finite(alpha, 'alpha')
        d = _finite(d, 'd')
        if d < 0.0:
            raise ValueError(f'd must be >= 0, got {d!r}')
        count = self._config.substeps
        if self._finished:
            return self._idle_motion()
        s_start = self._s
        ex0, ey0 = self._tip
        ux, uy = math.cos(alpha), math.sin(alpha)
        path = np.empty((count + 1, 5))
        tips = np.empty((count + 1, 2))
        path[0] = self.true_state()
        tips[0] = self._tip
        # The surface pose (x, y, θ) at the hinge, evaluated again only when the hinge moves.
        hinge = self._surface.pose(self._s)
        end_x, end_y, _ = self._surface.pose(self._length)
        for k in range(1, count + 1):
            if not self._finished:
                t = d * k / count
                tip = (ex0 + t * ux, ey0 + t * uy)
                g_hinge = math.hypot(tip[0] - hinge[0], tip[1] - hinge[1]) - self._s
                if g_hinge > 0.0:
                    if math.hypot(tip[0] - end_x, tip[1] - end_y) >= self._length:
                        tip = self._detach_point(ex0, ey0, ux, uy, d * (k - 1) / count, t)
                        self._s = self._length
                        self._finished = True
                        hinge = self._surface.pose(self._s)
                    else:
                        self._s, hinge = hinge_root(self._surface.pose, tip, self._s, hinge,
                                                    self._length)
                self._tip = tip
                self._update_phi(hinge)
            path[k] = self._state_at(hinge)
            tips[k] = self._tip
        return Motion(path=path, peeled=self._s - s_start, slack=self.slack,
                      finished=self._finished, tips=tips)

    def rotate_about_hinge(self, dphi: float, samples: Optional[int] = None) -> Motion:
        """
        Rotate the tip about the true hinge by ``dphi`` (rad): the ideal non-peeling action.

        The tip keeps its distance to the hinge (r when taut), so nothing
        peels (g(s_h) = 0 and g is non-increasing). A slack strap stays slack;
        see ``retension``. After the strap is finished this is a no-op.
        ``samples`` sub-steps the arc (default ``substeps``): nothing peels on
        it, so they only sample the tip path more densely.
        """
        dphi = _finite(dphi, 'dphi')
        count = self._config.substeps if samples is None else int(samples)
        if count < 1:
            raise ValueError(f'rotate_about_hinge: samples must be >= 1, got {samples!r}')
        if self._finished:
            return self._idle_motion()
        hx, hy, theta = self._surface.pose(self._s)
        radius = self._gap()
        phi0 = self._phi
        fractions = np.arange(count + 1) / count
        phis = phi0 + dphi * fractions
        path = np.empty((count + 1, 5))
        path[:, HX], path[:, HY], path[:, THETA] = hx, hy, theta
        path[:, PHI], path[:, R] = phis, self._s
        tips = np.stack([hx + radius * np.cos(phis), hy + radius * np.sin(phis)], axis=-1)
        self._phi = phi0 + dphi
        self._tip = (hx + radius * math.cos(self._phi), hy + radius * math.sin(self._phi))
        tips[-1] = self._tip
        return Motion(path=path, peeled=0.0, slack=self.slack, finished=False, tips=tips)

    def retension(self) -> Motion:
        """
        Move a slack tip straight away from the hinge until taut (|E - H| = r); no peeling.

        A no-op (K + 1 identical rows) when already taut or finished.
        """
        count = self._config.substeps
        if self._finished or not self.slack:
            return self._idle_motion()
        hx, hy, theta = self._surface.pose(self._s)
        gap0 = self._gap()
        gaps = gap0 + (self._s - gap0) * np.arange(count + 1) / count
        cos_phi, sin_phi = math.cos(self._phi), math.sin(self._phi)
        path = np.empty((count + 1, 5))
        path[:] = (hx, hy, theta, self._phi, self._s)
        tips = np.stack([hx + gaps * cos_phi, hy + gaps * sin_phi], axis=-1)
        self._tip = (hx + self._s * cos_phi, hy + self._s * sin_phi)
        tips[-1] = self._tip
        return Motion(path=path, peeled=0.0, slack=self.slack, finished=False, tips=tips)

    # --- sensing ---------------------------------------------------------------------------

    def observe(self) -> Observation:
        """Return a noisy observation, eqs. (4)-(6); zero force and β = NaN when not taut."""
        cfg = self._config
        noise = self._rng.normal(0.0, 1.0, 4)
        tip = np.array(self._tip) + cfg.tip_noise_std * noise[:2]
        if not self.taut:
            return Observation(tip=tip, force=np.zeros(2), beta=math.nan, taut=False)
        hx, hy, _ = self._surface.pose(self._s)
        direction = math.atan2(hy - self._tip[1], hx - self._tip[0])
        beta = wrap_angle(direction + cfg.beta_noise_std * noise[3])
        magnitude = max(0.0, cfg.tension * (1.0 + cfg.force_noise_rel * noise[2]))
        force = magnitude * np.array([math.cos(beta), math.sin(beta)])
        return Observation(tip=tip, force=force, beta=beta, taut=True)

    # --- internals -------------------------------------------------------------------------

    def _detach_point(self, ex0: float, ey0: float, ux: float, uy: float,
                      t_low: float, t_high: float):
        """Return the tip position along the motion where |E - C(L)| = L (strap comes off)."""
        end_x, end_y, _ = self._surface.pose(self._length)

        def excess(t: float) -> float:
            return math.hypot(ex0 + t * ux - end_x, ey0 + t * uy - end_y) - self._length

        if excess(t_low) >= 0.0:
            t_star = t_low
        else:
            t_star = brentq(excess, t_low, t_high, xtol=ROOT_XTOL, rtol=_ROOT_RTOL)
        return (ex0 + t_star * ux, ey0 + t_star * uy)

    def _idle_motion(self) -> Motion:
        """Return a motion that changes nothing (K + 1 identical rows)."""
        count = self._config.substeps
        path = np.tile(self.true_state(), (count + 1, 1))
        tips = np.tile(np.array(self._tip), (count + 1, 1))
        return Motion(path=path, peeled=0.0, slack=self.slack, finished=self._finished,
                      tips=tips)
