# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Peeling controllers: Algorithm 1 of the paper and the Full-Obs baseline.

Two planners share one small interface, ``next_step(...) -> PlannedStep``, so
that a closed loop in Python and a ROS node can drive them the same way:

* :class:`HeuristicPlanner` is Algorithm 1 (Velcro Peeling Controller) acting
  on the particle filter's estimate only.  Each iteration is

  1. *reorient*: if ``|phi - theta - pi/2| > tolerance`` the non-peeling
     action ``A = [0, 0, 1, pi/2 - (phi - theta)]`` (eq. 2), then F1 and F2;
  2. *peel*: ``A = [theta + pi/4, d, 0, 0]``, then F1 only;
  3. *decide*: the health index z of that F1 update, ``s = 1`` if
     ``rand() < z`` (injected :class:`numpy.random.Generator`);
  4. *explore* (if ``s = 1``): ``A = [0, 0, 1, -pi/4]``, then F1 and F2, the
     auxiliary theta estimator and F3.

* :class:`FullObsPlanner` is the Full-Obs baseline of Sec. IV-B: the same
  fixed-length straight-line actions, computed from the true state, reorienting
  exactly to ``phi - theta = pi/2`` before every peel at ``alpha = theta +
  pi/4``.

An optional look-ahead guard (:class:`PlannerConfig` ``guard_enabled``,
beyond the paper) predicts, with the estimator's own peeling model (eq. 3,
:func:`velcro_estimator.strap_model.peel_increment`) applied to the estimate
and to every particle, whether the commanded peel would end in (or near) the
forbidden zone of Sec. IV-C -- widening eq. (3)'s prediction, which keeps
theta, by an assumed maximum surface curvature times the predicted peel
increment, and flagging run-away peels (a 1 cm tip move that peels
centimetres, as happens near phi - theta = 180 deg).  When more than
``guard_risk`` of the particles are at risk it halves the step (down to
``guard_min_step``), or explores (step 4) instead when the hinge has moved
``guard_explore_baseline`` since the last exploration.  It is off by default:
since the blind probes (below), 2700 held-out episodes at 1 and 3 deg of noise
end exactly the same with it as without it, and 900 more (5 deg, and rotations
about the estimated hinge) with the same successes and E within 0.1.

The exploration schedule (beyond the paper) explores before the first peel
until theta is measured (peeling ``blind_step``, doubled each time, in
between), then whenever the peeled length grew by
``explore_spacing`` (shorter on a curved hinge track, so that theta turns by at
most ``explore_turn`` between measurements) or the filter's theta drifted by
``explore_drift`` since the first peel after the last exploration.  The blind
start's explorations turn ``explore_dphi`` (30 deg; the one after a force-limit
stop turns it toward shallow peel angles), the later ones
``explore_dphi_measured`` (20 deg).  The schedule is most of the method's cost
above Full-Obs on a flat strap (0.7 per exploration and its turn back, 14 per
episode; 1.1 at 30 deg); it buys corner theta and robustness under noise, which
a sparser one loses.

The drift trigger and the 20 deg explorations (beyond the paper) go together.
The hinge track sees a bend only at the next exploration: on a corner of 5 cm
radius (seed 41, corner 3) theta had turned 56 deg before the first exploration
on it, 7 cm after the last.  Between explorations the filter's theta follows
the peels' beta part of the way (there, 25 of those 56 deg) and wanders by a
few degrees of noise on a straight strap, so a 10 deg drift marks a bend the
track has not seen.  Once theta is measured the hinge is known, and 20 deg
re-triangulates it for 2/3 of the cost of 30 deg; in the blind start 20 deg
loses arcs when rotations turn about the estimated hinge (below).  Measured on
seeds 41 and 43-46 (100 per shape, 1 deg noise) against 30 deg explorations
without the trigger: flat ratio 1.36-1.37 to 1.32-1.33, arc 1.43-1.44 to
1.35-1.37, corner 1.48-1.51 to 1.41-1.42, corner theta 7.7-8.0 to 7.4-7.7 deg.
Alone (seeds 45, 46), the 20 deg explorations give a flat ratio of 1.31 for
corner theta 7.8-8.0 deg, and the trigger 1.39 for 7.2-7.5 deg.  Measured and
not kept (seed 41): a trigger at 7 deg (flat 1.35), curvature that shortens the
spacing only beyond its standard error (flat 1.30 for corner theta 8.8 deg: the
cascade of short chords it stops on flat straps also tracks corners), and
explorations of 15 deg without the trigger (corner theta 9.8 deg).  Measured
on seeds 31, 5555 and 8080 (not kept): no
triangulation before the first peel takes the flat ratio from 1.41 to 1.33 but
loses 2 % of the arcs at 3 deg noise on their first peels (psi0 up to 160 deg
is then peeled blind); a 5 cm spacing costs 1.46 on flat for corner theta 7.3
instead of 7.6 deg; discounting the track curvature by half its std before it
shortens the spacing lowers the flat ratio by 0.06 and raises corner theta by
0.6-0.8 deg.  The track cannot tell a flat strap from the start of a corner: its newest
curvature's std is its prior's.  A peel's end tension
tells them apart (a run-away peel's rises as 1 / (1 + cos psi)): with the
evaluation's tension channel and the loop's ``tension_rise``, a 10 cm spacing
without health-index explorations keeps every corner at 1 and 3 deg noise and
costs 1.37 x Full-Obs on flat (docs/results.md, seed 0).  With the
direction only, two more schedules were measured and not kept (seed 31): exploring
when the filter's mean theta turned by 9 deg since the last exploration, instead of
on the track's curvature, costs 1.39 on flat for corner theta 7.5 deg (12 deg: 1.36
for 8.1), but keeps 95.8 % of 400 corners at 3 deg noise instead of 98 %; and two
blind cycles instead of three cost 1.38 on flat for 96.2 % of those corners.  Cheaper
explorations lose arcs when rotations turn about the estimated hinge (also
measured, not kept; docs/graph_vs_core.md): +20 deg out and back, or 20 deg to
the other side of the target with no turn back.

The convex margin (beyond the paper) aims steps 1 and 2 at ``phi - theta =
pi/2 - convex_margin`` instead of pi/2, peeling at ``alpha = theta + pi/4 -
convex_margin / 2`` (the paper's ``alpha = theta + (phi - theta) / 2``, which
holds phi on a flat strap).  A convex bend turns theta away from phi between
two measurements of it, toward the run-away peel near pi; the margin costs
``1 + margin^2`` per cm of eq. (9) instead of 1.
The step length (beyond the paper) is 5 mm where Algorithm 1 peels 1 cm.  A
bend turns theta under the hinge between two reorientations, so phi - theta
strays half as far before the next correction; E counts centimetres and
radians, not steps, so the shorter peel costs only the extra reorientations
that follow the estimate's noise.  Without the health-index explorations
(``explore_on_health``, which add explorations on flat straps for no theta
gain), corner theta falls from 8.1-8.3 to 7.3 deg per step and the corners at 3
deg of noise kept rise from 95 to 99 %, for a flat ratio of 1.52 instead of
1.50 (at a 5 cm spacing; held-out seeds 4242 and 6060).  On the robot an
episode takes about 1.5 times as long.
A reorientation (beyond the paper) turns ``reorient_gain`` (half) of a
correction smaller than ``reorient_full`` (10 deg), and a larger one (the turn
back from an exploration, a new theta measurement) in full.  Between
explorations nothing measures theta well, so the filter's mean theta wanders
by a few degrees on a straight strap, and full corrections chased that noise:
4.6 of a flat strap's E against 2.5 with half ones (seed 777).  On seeds 0, 41
and 42 the ratios fell from 1.41 / 1.47 / 1.52 (flat / arc / corner) to 1.36 /
1.44 / 1.49 at the same corner theta, for 1 % of the corners at 3 deg of noise
(97.3 against 98.4 % of 2000, seeds 34 and 35); a gain of 0.25 kept 95.5 %.
Blind-start explorations of 20 deg instead of 30 then reached a flat ratio of
1.34-1.35 (seeds 0, 31, 41, 42), but lost 2.3 % of the arcs when rotations
turn about the estimated hinge (300 arcs, seed 6), and were not kept.
``PlannerConfig.paper_exact()`` is Algorithm 1 exactly as written.

All angles are radians and lengths metres (REP 103).  The module never imports
rclpy, message packages or the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
from typing import Optional, Tuple

import numpy as np
from velcro_estimator.filter_step import F1, F2, F3  # noqa: F401 (re-exported)
from velcro_estimator.params import param
from velcro_estimator.strap_model import (
    Action, peel_increment, PHI, R, right_angle_theta, THETA, wrap_angle)

HALF_PI = 0.5 * math.pi
#: d of the peeling action in Algorithm 1 (1 cm), which ``PlannerConfig.paper_exact`` restores.
ALGORITHM1_STEP = 0.01


REORIENT = 'reorient'
PEEL = 'peel'
EXPLORE = 'explore'


def relative_angle(phi, theta):
    """Return ``phi - theta`` wrapped to (-pi, pi]: the peeling angle of eq. (8)."""
    return wrap_angle(np.asarray(phi, dtype=float) - np.asarray(theta, dtype=float))


def forbidden_zone(phi, theta, margin_deg: float = 5.0):
    """
    Return True where ``phi - theta`` lies in the forbidden zone (Sec. IV-C).

    The zone is ``phi - theta < margin`` or ``> 180 deg - margin`` with the
    difference wrapped to (-180, 180] degrees, so a peeled part folded back
    over the attached part (negative angles) is forbidden too.  Works on
    scalars (returns ``bool``) and arrays (returns a boolean array).
    """
    if not math.isfinite(margin_deg) or not 0.0 <= margin_deg < 90.0:
        raise ValueError(f'margin_deg must be in [0, 90), got {margin_deg!r}')
    margin = math.radians(margin_deg)
    psi = relative_angle(phi, theta)
    inside = (psi < margin) | (psi > math.pi - margin)
    if np.ndim(inside) == 0:
        return bool(inside)
    return inside


@dataclass(frozen=True)
class PlannedStep:
    """
    One commanded action and the filter work the loop must do after it.

    ``updates`` lists the filter updates in order (``'F1'`` beta, ``'F2'``
    tip, ``'F3'`` theta); ``run_theta_estimator`` asks the loop to run the
    auxiliary theta estimator before F3 and feed its result to F3.
    """

    action: Action
    updates: Tuple[str, ...]
    run_theta_estimator: bool = False
    phase: str = PEEL
    guarded: bool = False

    @property
    def is_peel(self) -> bool:
        return int(self.action.s) == 0


def _check_range(name: str, value: float, low: float, high: float,
                 low_open: bool = False, high_open: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f'PlannerConfig.{name} must be a number, got {value!r}')
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'PlannerConfig.{name} must be finite, got {value!r}')
    below = value <= low if low_open else value < low
    above = value >= high if high_open else value > high
    if below or above:
        lb = '(' if low_open else '['
        hb = ')' if high_open else ']'
        raise ValueError(
            f'PlannerConfig.{name} = {value!r} is outside {lb}{low:g}, {high:g}{hb}')


@dataclass(frozen=True)
class PlannerConfig:
    """
    Every tunable of the planners, SI units, validated on construction.

    Fields (SI units):

        step_length: d of the peeling action, metres (Algorithm 1: 1 cm; shipped: 5 mm).
        peel_offset: alpha - theta of the peeling action (Algorithm 1: pi/4).
        explore_dphi: delta phi of the exploratory action (Algorithm 1: -pi/4;
            the sign chooses the side of the strap the exploration turns to)
            until theta is measured and after a force-limit stop (negated);
            ``explore_dphi_measured`` otherwise.
        explore_drift: the drift of the filter's theta since exploring that
            explores again (0: off).
        reorient_tolerance: |phi - theta - (pi/2 - convex_margin)| above which
            the heuristic reorients (Algorithm 1's "phi - theta != pi/2" with
            estimates).
        reorient_gain: the fraction of a correction under ``reorient_full``
            a reorientation turns (Algorithm 1: 1).
        reorient_full: the correction from which a reorientation turns it
            in full (the turn back from an exploration, a new theta).
        convex_margin: how far below pi/2 the heuristic keeps phi - theta
            (the module docstring says why).
        full_obs_tolerance: the same threshold for the Full-Obs baseline.
        forbidden_margin_deg: half-width of the forbidden zone (5 deg).
        guard_enabled: switch the look-ahead guard on or off.
        guard_margin_deg: extra margin the guard keeps from the zone.
        guard_risk: largest particle weight fraction predicted inside the
            guarded zone that the guard accepts for a peel.
        guard_min_step: shortest peel the guard may shorten a step to, m.
        guard_explore_baseline: when the full step is at risk and the
            estimated peeled length grew by at least this much (m) since the
            last exploration, explore (F1, F2, theta estimator, F3: the hinge
            track is then long enough for the theta fit) instead of peeling a
            shortened step; 0 disables these explorations.
        guard_samples: particles (every k-th) the guard predicts; the risk
            is a fraction, so a few hundred resolve ``guard_risk`` well.
        guard_curvature: largest |surface curvature| (1/m) the guard assumes
            when it widens eq. (3)'s prediction (theta is kept by eq. 3): a
            particle peeling dr may end with phi - theta off by up to
            ``guard_curvature * dr`` either way.
        guard_max_peel: largest peel increment dr (m) a particle may predict
            for the step: eq. (3) assumes a locally straight surface, and the
            increment grows as 1 / (1 + cos(phi - theta)), so near 180 deg a
            1 cm tip move can peel decimetres at once.
        explore_on_divergence: explore when the estimate says the filter
            diverged or was re-initialized (beyond Algorithm 1).
    """

    step_length: float = param(0.005, 'd of the peeling action (Algorithm 1: 1 cm; 5 mm halves '
                               'how far phi - theta strays on a bend before the next '
                               'reorientation) [m]', low=0.0, high=0.1)
    peel_offset: float = param(math.pi / 4.0, 'alpha - theta of the peeling action '
                               '(Algorithm 1: 45 deg), less half the convex margin', deg=True)
    explore_dphi: float = param(math.pi / 6.0, 'delta phi of the explorations until theta is '
                                'measured and after a force-limit stop (Algorithm 1: -45 '
                                'deg; 30 deg triangulates the hinge to '
                                '~2 mm at 60 % of the cost, and turns toward steep peel '
                                'angles, where a real strap holds more: a turn toward small '
                                'ones peels it by accident near G w / 2)', deg=True)
    explore_dphi_measured: float = param(math.radians(20.0), 'delta phi of the explorations '
                                         'once theta is measured: the hinge is then known, and '
                                         '20 deg re-triangulates it for 2/3 of the cost (the '
                                         'blind start keeps explore_dphi: 20 deg there loses '
                                         'arcs) (Algorithm 1: -45 deg)', deg=True)
    reorient_tolerance: float = param(math.radians(0.5), 'reorient when phi - theta is off its '
                                      'target (90 deg - convex_margin) by more than this',
                                      deg=True)
    reorient_gain: float = param(0.5, 'fraction of a small correction a reorientation turns: '
                                 "between explorations the filter's theta moves mostly by "
                                 'noise (Algorithm 1: 1)', low=0.0, high=1.0)
    reorient_full: float = param(math.radians(10.0), 'corrections at least this large are '
                                 'turned in full (the turn back from an exploration, a new '
                                 'theta measurement)', deg=True)
    convex_margin: float = param(math.radians(10.0), 'peel at phi - theta = 90 deg minus this, '
                                 'a margin from the run-away peel a convex bend turns the '
                                 'strap into (beyond the paper; 0: Algorithm 1)', deg=True)
    full_obs_tolerance: float = param(1e-9, 'reorient threshold of the Full-Obs baseline [rad]',
                                      low=0.0, high=math.pi / 4.0)
    forbidden_margin_deg: float = param(5.0, 'forbidden zone: phi - theta < margin or > 180 - '
                                        'margin (Sec. IV-C) [deg]', low=0.0, high=45.0)
    guard_enabled: bool = param(False, 'look-ahead guard: eq. (3) on the particles before a peel '
                                '(beyond the paper; off: since the blind probes it changes '
                                'no outcome, see the module docstring)')
    guard_margin_deg: float = param(10.0, 'extra margin the guard keeps from the zone [deg]',
                                    low=0.0, high=45.0)
    guard_risk: float = param(0.05, 'largest particle fraction at risk accepted for a peel',
                              low=0.0, high=1.0)
    guard_min_step: float = param(0.001, 'shortest step the guard may shorten a peel to [m]',
                                  low=0.0)
    guard_explore_baseline: float = param(0.03, 'explore instead of a risky peel once r grew '
                                          'this much since exploring [m]', low=0.0, high=1.0)
    guard_samples: int = param(250, 'particles (every k-th) the guard predicts', low=1)
    guard_curvature: float = param(10.0, 'assumed max |surface curvature| widening eq. (3) '
                                   '[1/m]', low=0.0, high=1000.0)
    guard_max_peel: float = param(0.03, 'a particle predicting a larger peel increment is at '
                                  'risk [m]', low=0.0, high=1.0)
    explore_on_divergence: bool = param(True, 'explore when the filter reports divergence '
                                        '(beyond the paper)')
    explore_spacing: float = param(0.07, 'explore once the estimated r grew this much since the '
                                   'last exploration (0: off; beyond Algorithm 1; a sparser one '
                                   'loses corners under noise, see the module docstring) [m]',
                                   low=0.0, high=1.0)
    explore_spacing_min: float = param(0.01, 'shortest spacing on a bend [m]', low=0.0,
                                       high=1.0)
    explore_turn: float = param(math.radians(3.0), 'theta turn the track curvature may '
                                'accumulate between explorations', low=0.0, high=math.pi,
                                deg=True)
    explore_drift: float = param(math.radians(10.0), "explore once the filter's theta drifted "
                                 'this much since the first peel after the last exploration: '
                                 'a bend the hinge track has not seen yet (0: off)', low=0.0,
                                 high=math.pi, deg=True)
    explore_on_health: bool = param(False, "Algorithm 1's exploration with probability z (off: "
                                    'only the schedule explores, beyond the paper: z adds '
                                    'explorations on flat straps for no theta gain)')
    explore_until_theta: bool = param(True, 'explore before the first peel and after each peel '
                                      'until the filter has a theta measurement (beyond '
                                      'Algorithm 1)')
    blind_step: float = param(0.005, 'the first peel while theta is unmeasured, doubled on each '
                              'next one up to step_length, unguarded: short enough not to run '
                              'away from phi - theta = 150 deg (10 mm loses arcs), long enough '
                              'to move the hinge (3 mm: theta RMSE 0.3-0.4 deg higher) (0: '
                              'step_length, guarded; beyond Algorithm 1) [m]',
                              low=0.0, high=0.1)

    def __post_init__(self) -> None:
        _check_range('step_length', self.step_length, 0.0, 0.1, low_open=True)
        _check_range('peel_offset', self.peel_offset, 0.0, HALF_PI,
                     low_open=True, high_open=True)
        _check_range('explore_dphi', self.explore_dphi, -HALF_PI, HALF_PI)
        _check_range('explore_dphi_measured', self.explore_dphi_measured, -HALF_PI, HALF_PI)
        for name in ('explore_dphi', 'explore_dphi_measured'):
            if getattr(self, name) == 0.0:
                raise ValueError(f'PlannerConfig.{name} must be non-zero')
        _check_range('reorient_tolerance', self.reorient_tolerance, 0.0, math.pi / 4.0)
        _check_range('reorient_gain', self.reorient_gain, 0.0, 1.0, low_open=True)
        _check_range('reorient_full', self.reorient_full, 0.0, math.pi)
        _check_range('convex_margin', self.convex_margin, 0.0, math.pi / 4.0, high_open=True)
        if self.convex_margin / 2.0 >= self.peel_offset:
            raise ValueError('PlannerConfig: convex_margin / 2 must be below peel_offset')
        _check_range('full_obs_tolerance', self.full_obs_tolerance, 0.0, math.pi / 4.0)
        _check_range('forbidden_margin_deg', self.forbidden_margin_deg, 0.0, 45.0,
                     high_open=True)
        _check_range('guard_margin_deg', self.guard_margin_deg, 0.0, 45.0)
        if self.forbidden_margin_deg + self.guard_margin_deg >= 90.0:
            raise ValueError('PlannerConfig: forbidden_margin_deg + guard_margin_deg must be '
                             '< 90')
        _check_range('guard_risk', self.guard_risk, 0.0, 1.0, high_open=True)
        _check_range('guard_min_step', self.guard_min_step, 0.0, self.step_length,
                     low_open=True)
        _check_range('guard_curvature', self.guard_curvature, 0.0, 1000.0)
        _check_range('guard_max_peel', self.guard_max_peel, 0.0, 1.0, low_open=True)
        for name in ('guard_enabled', 'explore_on_divergence', 'explore_on_health',
                     'explore_until_theta'):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise TypeError(f'PlannerConfig.{name} must be a bool, got '
                                f'{getattr(self, name)!r}')
        _check_range('guard_explore_baseline', self.guard_explore_baseline, 0.0, 1.0)
        _check_range('explore_spacing', self.explore_spacing, 0.0, 1.0)
        _check_range('explore_spacing_min', self.explore_spacing_min, 0.0, 1.0)
        _check_range('explore_turn', self.explore_turn, 0.0, math.pi)
        _check_range('explore_drift', self.explore_drift, 0.0, math.pi)
        _check_range('blind_step', self.blind_step, 0.0, self.step_length)
        if (isinstance(self.guard_samples, bool)
                or not isinstance(self.guard_samples, (int, np.integer))
                or self.guard_samples < 1):
            raise ValueError(
                f'PlannerConfig.guard_samples must be an int >= 1, got {self.guard_samples!r}')

    def paper_exact(self) -> 'PlannerConfig':
        """Return this config as Algorithm 1 exactly (every addition beyond the paper off)."""
        return replace(self, step_length=ALGORITHM1_STEP,
                       guard_min_step=min(self.guard_min_step, ALGORITHM1_STEP),
                       blind_step=min(self.blind_step, ALGORITHM1_STEP),
                       explore_dphi=-math.pi / 4.0, explore_dphi_measured=-math.pi / 4.0,
                       reorient_gain=1.0, guard_enabled=False, explore_drift=0.0,
                       explore_on_divergence=False, explore_spacing=0.0,
                       explore_until_theta=False, explore_on_health=True, convex_margin=0.0)

    @classmethod
    def from_dict(cls, params: dict) -> 'PlannerConfig':
        """
        Build from a flat dict (e.g. the ``ros__parameters`` of planner.yaml).

        Keys ending in ``_deg`` that have a radian field (``peel_offset_deg``,
        ``explore_dphi_deg``, ``reorient_tolerance_deg``) are converted.
        Unknown keys raise ``ValueError``.
        """
        names = set(cls.__dataclass_fields__)
        kwargs = {}
        for key, value in dict(params).items():
            if key in names:
                kwargs[key] = value
            elif key.endswith('_deg') and key[:-4] in names:
                kwargs[key[:-4]] = math.radians(float(value))
            else:
                raise ValueError(f'PlannerConfig: unknown parameter {key!r}')
        return cls(**kwargs)


def load_planner_yaml(path: str, node: str = 'velcro_planner') -> PlannerConfig:
    """Read a ROS 2 parameter file (``node: ros__parameters: {...}``)."""
    import yaml

    with open(path, 'r', encoding='utf-8') as stream:
        data = yaml.safe_load(stream) or {}
    try:
        params = data[node]['ros__parameters']
    except (KeyError, TypeError):
        raise ValueError(f'{path}: expected "{node}: ros__parameters: {{...}}"') from None
    try:
        return PlannerConfig.from_dict(params)
    except (TypeError, ValueError) as err:
        raise ValueError(f'{path}: {err}') from None


def estimate_std(estimate, column: int) -> float:
    """Return ``estimate.std[column]`` (0 when the estimate carries no finite std)."""
    std = getattr(estimate, 'std', None)
    if std is None:
        return 0.0
    value = float(np.asarray(std, dtype=float).reshape(-1)[column])
    return value if math.isfinite(value) else 0.0


def _weighted_fraction(mask: np.ndarray, weights: Optional[np.ndarray]) -> float:
    if weights is None:
        return float(np.mean(mask))
    w = np.asarray(weights, dtype=float)
    total = float(np.sum(w))
    if not math.isfinite(total) or total <= 0.0:
        return float(np.mean(mask))
    return float(np.sum(w[mask]) / total)


@dataclass
class GuardStats:
    """Counters of what the look-ahead guard did during an episode."""

    checks: int = 0
    shortened: int = 0
    explorations: int = 0
    gave_up: int = 0


class HeuristicPlanner:
    """
    Algorithm 1 as a state machine on filter estimates.

    Usage: ``step = planner.next_step(estimate, particles, weights)``; execute
    ``step.action``; run the filter updates ``step.updates`` (with the theta
    estimator before F3 when ``step.run_theta_estimator``); repeat with the new
    estimate.  ``estimate`` needs ``mean`` (5,) and ``health_index``; optional
    ``diverged``/``reinitialized`` flags are honoured when
    ``explore_on_divergence``.  ``particles`` (N, 5) and ``weights`` (N,) feed
    the look-ahead guard only; without them the guard uses the mean alone.
    """

    def __init__(self, config: Optional[PlannerConfig] = None,
                 rng: Optional[np.random.Generator] = None) -> None:
        self.config = config if config is not None else PlannerConfig()
        if rng is None:
            raise ValueError('HeuristicPlanner needs an injected numpy Generator (rng)')
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator')
        self._rng = rng
        self.guard_stats = GuardStats()
        self.reset()

    def reset(self) -> None:
        """Start a new episode at the top of Algorithm 1's loop."""
        self._phase = REORIENT
        self._r_at_explore: Optional[float] = None
        self._theta_at_explore: Optional[float] = None
        self._blind_explorations = 0
        self._undo_blind = False
        self._explored_since_peel = False
        self._exploration_requested = False
        self.guard_stats = GuardStats()
        self.last_z: Optional[float] = None
        self.last_draw: Optional[float] = None

    @property
    def phase(self) -> str:
        """Return the phase the next call starts from."""
        return self._phase

    def request_exploration(self) -> None:
        """Explore next (the loop asks after a peel stopped at the force limit)."""
        self._exploration_requested = True

    # -- Algorithm 1 -----------------------------------------------------------------
    def next_step(self, estimate, particles: Optional[np.ndarray] = None,
                  weights: Optional[np.ndarray] = None) -> PlannedStep:
        """Return the next action of Algorithm 1 given the current estimate."""
        mean = np.array(estimate.mean, dtype=float)
        if mean.shape != (5,) or not np.isfinite(mean).all():
            raise ValueError(f'estimate.mean must be a finite (5,) vector, got {mean!r}')
        step = self._next_step(estimate, mean, particles, weights)
        if step.phase == EXPLORE:
            self._explored_since_peel = True
        elif step.action.s == 0:
            self._explored_since_peel = False
        return step

    def _next_step(self, estimate, mean: np.ndarray, particles: Optional[np.ndarray],
                   weights: Optional[np.ndarray]) -> PlannedStep:
        cfg = self.config
        if self._r_at_explore is None:
            self._r_at_explore = float(mean[R])
        if self._exploration_requested:
            # A peel stopped at the force limit: psi is steeper than estimated, so
            # this exploration turns toward shallow peel angles and is not undone.
            self._exploration_requested = False
            self._undo_blind = False
            return self._explore(mean, dphi=-abs(float(cfg.explore_dphi)))
        blind = (cfg.explore_until_theta and getattr(estimate, 'theta_fit', None) is None
                 and self._blind_explorations < 3)
        if blind:
            if not self._explored_since_peel:
                self._blind_explorations += 1
                self._undo_blind = True
                return self._explore(mean, dphi=float(cfg.explore_dphi))
            if self._undo_blind:
                # Rotate back: psi is unknown, so the exploration may have
                # turned the strap towards the surface.
                self._undo_blind = False
                return PlannedStep(Action(0.0, 0.0, 1, -float(cfg.explore_dphi)), (F1, F2),
                                   False, REORIENT)
            # theta is not measured yet: do not reorient on the prior; peel
            # as Algorithm 1 would on the prior's centre theta (phi - 90 deg; until
            # the hinge moves, the filter's mean theta is that prior's, drifted by
            # resampling), then triangulate the hinge again.
            self._phase = EXPLORE
            prior = mean.copy()
            prior[THETA] = right_angle_theta(mean[PHI])
            if cfg.blind_step > 0.0:
                return self._blind_probe(prior)
            step = self._peel(prior, particles, weights)
            if step.phase == EXPLORE:
                self._phase = REORIENT
            return step
        if self._phase == EXPLORE:
            # Decide s from the health index z of the F1 update after the peel.
            z = float(getattr(estimate, 'health_index', 0.0))
            z = min(max(z if math.isfinite(z) else 1.0, 0.0), 1.0)
            draw = float(self._rng.random())
            self.last_z, self.last_draw = z, draw
            flagged = cfg.explore_on_divergence and (
                bool(getattr(estimate, 'diverged', False))
                or bool(getattr(estimate, 'reinitialized', False)))
            self._phase = REORIENT
            by_health = draw < z and cfg.explore_on_health
            if (by_health or flagged or self._spacing_due(estimate, mean)
                    or self._drift_due(estimate, mean)):
                return self._explore(mean)
        if self._phase == REORIENT:
            self._phase = PEEL
            dpsi = float(wrap_angle(HALF_PI - cfg.convex_margin - (mean[PHI] - mean[THETA])))
            if abs(dpsi) > cfg.reorient_tolerance:
                if abs(dpsi) < cfg.reorient_full:
                    dpsi *= cfg.reorient_gain
                return PlannedStep(Action(0.0, 0.0, 1, dpsi), (F1, F2), False, REORIENT)
        # Peel phase.
        step = self._peel(mean, particles, weights)
        if step.phase == PEEL:
            self._phase = EXPLORE
        return step

    def _spacing_due(self, estimate, mean: np.ndarray) -> bool:
        """Return True when r grew by the curvature-dependent spacing since exploring."""
        cfg = self.config
        if cfg.explore_spacing <= 0.0:
            return False
        if self._r_at_explore is None:
            self._r_at_explore = float(mean[R])
        fit = getattr(estimate, 'theta_fit', None)
        kappa = abs(float(getattr(fit, 'curvature', 0.0) or 0.0)) if fit is not None else 0.0
        spacing = cfg.explore_spacing
        if kappa > 0.0 and cfg.explore_turn > 0.0:
            spacing = min(spacing, max(cfg.explore_spacing_min, cfg.explore_turn / kappa))
        return float(mean[R]) - self._r_at_explore >= spacing

    def _drift_due(self, estimate, mean: np.ndarray) -> bool:
        """
        Return True when the filter's theta drifted by ``explore_drift`` since exploring.

        The reference is the theta of the first decision after an exploration
        (its F3 and the first peel are in); without a theta fit there is none.
        """
        cfg = self.config
        if cfg.explore_drift <= 0.0 or getattr(estimate, 'theta_fit', None) is None:
            return False
        if self._theta_at_explore is None:
            self._theta_at_explore = float(mean[THETA])
            return False
        return abs(float(wrap_angle(mean[THETA] - self._theta_at_explore))) > cfg.explore_drift

    def _blind_probe(self, prior: np.ndarray) -> PlannedStep:
        """
        Peel ``blind_step * 2**(k - 1)`` in the k-th blind cycle (at most ``step_length``).

        Not guarded: the particles' theta is still the prior's, thinned by
        resampling (it let a full step run away from phi - theta = 148 deg on an
        arc), and guarding against all of it shortens every probe to
        ``guard_min_step``, which moves the hinge too little for a theta fit.
        """
        cfg = self.config
        d = min(cfg.step_length, cfg.blind_step * 2.0 ** (self._blind_explorations - 1))
        return PlannedStep(Action(self._peel_alpha(prior), d, 0, 0.0), (F1,), False, PEEL)

    def _peel_alpha(self, mean: np.ndarray) -> float:
        """Return alpha of the peeling action: theta + peel_offset - convex_margin / 2."""
        cfg = self.config
        return float(wrap_angle(mean[THETA] + cfg.peel_offset - 0.5 * cfg.convex_margin))

    def _explore(self, mean: np.ndarray, guarded: bool = False,
                 dphi: Optional[float] = None) -> PlannedStep:
        self._phase = REORIENT
        self._r_at_explore = float(mean[R])
        self._theta_at_explore = None
        dphi = float(self.config.explore_dphi_measured) if dphi is None else dphi
        return PlannedStep(Action(0.0, 0.0, 1, dphi), (F1, F2, F3), True, EXPLORE, guarded)

    def _peel(self, mean: np.ndarray, particles: Optional[np.ndarray],
              weights: Optional[np.ndarray]) -> PlannedStep:
        cfg = self.config
        alpha = self._peel_alpha(mean)
        d = cfg.step_length
        if not cfg.guard_enabled:
            return PlannedStep(Action(alpha, d, 0, 0.0), (F1,), False, PEEL)
        self.guard_stats.checks += 1
        if self._r_at_explore is None:
            self._r_at_explore = float(mean[R])
        shortened = False
        while True:
            if self.peel_risk(mean, particles, weights, alpha, d) <= cfg.guard_risk:
                if shortened:
                    self.guard_stats.shortened += 1
                return PlannedStep(Action(alpha, d, 0, 0.0), (F1,), False, PEEL, shortened)
            baseline = cfg.guard_explore_baseline
            if (not shortened and baseline > 0.0
                    and float(mean[R]) - self._r_at_explore >= baseline):
                # Gather information on theta (the hinge moved enough for the
                # theta fit) instead of peeling blind, then reorient.
                self.guard_stats.explorations += 1
                return self._explore(mean, guarded=True)
            if d <= cfg.guard_min_step * (1.0 + 1e-9):
                break
            d = max(0.5 * d, cfg.guard_min_step)
            shortened = True
        self.guard_stats.gave_up += 1
        return PlannedStep(Action(alpha, d, 0, 0.0), (F1,), False, PEEL, True)

    # -- look-ahead guard -------------------------------------------------------------
    def peel_risk(self, mean: np.ndarray, particles: Optional[np.ndarray],
                  weights: Optional[np.ndarray], alpha: float, d: float) -> float:
        """
        Return the probability that peel ``(alpha, d)`` ends near the forbidden zone.

        Uses eq. (3) in closed form (``peel_increment``, the estimator's own model)
        on the mean and on every ``k``-th particle (``guard_samples`` of them).
        Eq. (3) keeps theta (its change is the random walk of eq. 7), so the
        predicted ``phi - theta`` of a particle that peels ``dr`` is widened by
        ``+- guard_curvature * dr`` (a surface turning at most that fast).  A
        particle is at risk when that interval reaches the forbidden zone
        widened by ``guard_margin_deg``, or when it predicts a peel increment
        above ``guard_max_peel`` (a run-away peel near 180 deg).  Returns the
        weight fraction of particles at risk, or 1 when the mean is.
        """
        mean = np.asarray(mean, dtype=float)[None, :]
        parts = None if particles is None else np.asarray(particles, dtype=float)
        if parts is None or parts.ndim != 2 or parts.shape[1] != 5 or len(parts) == 0:
            return 1.0 if self._at_risk(mean, alpha, d)[0] else 0.0
        stride = max(1, len(parts) // self.config.guard_samples)
        # The mean (row 0) and the sampled particles in one call: the prediction is
        # per row, and numpy's per-call overhead would dominate a call on the mean.
        risky = self._at_risk(np.concatenate((mean, parts[::stride])), alpha, d)
        if risky[0]:
            return 1.0
        if weights is not None:
            weights = np.asarray(weights, dtype=float)[::stride]
        return _weighted_fraction(risky[1:], weights)

    def _at_risk(self, states: np.ndarray, alpha: float, d: float) -> np.ndarray:
        """Return the mask of the states whose predicted peel is at risk (peel_risk)."""
        cfg = self.config
        low = math.radians(cfg.forbidden_margin_deg + cfg.guard_margin_deg)
        high = math.pi - low
        # Eq. (3) in closed form (the estimator's peel_increment): dr and the new
        # tip relative to the old hinge v; phi' = angle of v - dr u(theta).
        dr, vx, vy = peel_increment(states, alpha, d)
        r = states[:, R]
        cth = np.cos(states[:, THETA])
        sth = np.sin(states[:, THETA])
        psi = wrap_angle(np.arctan2(vy - dr * sth, vx - dr * cth) - states[:, THETA])
        # Eq. (3) keeps theta; the surface may turn by up to kappa * dr either way.
        spread = cfg.guard_curvature * dr
        # The closed form's degenerate case: the tip moves away (|v| > r) but
        # v . u(theta) + r <= 0, so no finite peel satisfies eq. (3) -- the
        # model returns dr = 0, physically the whole strap shears off.
        runaway = (vx * vx + vy * vy > r * r) & (vx * cth + vy * sth + r <= 1e-9 * (r + d))
        with np.errstate(invalid='ignore'):
            risky = (psi - spread < low) | (psi + spread > high) | (dr > cfg.guard_max_peel)
        return risky | runaway | ~np.isfinite(psi)


class FullObsPlanner:
    """
    The Full-Obs baseline: Algorithm 1's fixed actions on the true state.

    ``next_step(true_state)`` reorients exactly to ``phi - theta = pi/2`` with
    the true theta (when off by more than ``full_obs_tolerance``), otherwise
    peels ``d`` at ``alpha = theta + pi/4``.  No filter updates are requested.
    """

    def __init__(self, config: Optional[PlannerConfig] = None) -> None:
        self.config = config if config is not None else PlannerConfig()

    def reset(self) -> None:
        """Nothing to reset: the baseline is memoryless."""

    def next_step(self, true_state) -> PlannedStep:
        state = np.asarray(true_state, dtype=float)
        if state.shape != (5,) or not np.isfinite(state).all():
            raise ValueError(f'true_state must be a finite (5,) vector, got {state!r}')
        dpsi = float(wrap_angle(HALF_PI - (state[PHI] - state[THETA])))
        if abs(dpsi) > self.config.full_obs_tolerance:
            return PlannedStep(Action(0.0, 0.0, 1, dpsi), (), False, REORIENT)
        alpha = float(wrap_angle(state[THETA] + self.config.peel_offset))
        return PlannedStep(Action(alpha, self.config.step_length, 0, 0.0), (), False, PEEL)
