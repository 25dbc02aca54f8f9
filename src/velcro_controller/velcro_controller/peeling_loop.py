# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The closed peeling loop of Algorithm 1: plan -> execute -> estimate -> terminate.

One implementation drives both the core evaluation and the planner node; only
the two injected callables differ:

* ``execute(step) -> Outcome`` runs ``step.action`` (the ideal simulator in
  :mod:`velcro_eval.episode`; an ``ExecutePrimitive`` goal to the force loop
  in the planner node);
* ``estimate(step, outcome) -> Belief`` brings the estimator up to date after
  the action (a local :func:`velcro_estimator.filter_step.filter_step` in the
  evaluation; a ``FilterStep`` request answered by the estimator node).  It is
  ``None`` for the Full-Obs baseline, which plans on ``outcome.truth``.

The energy cost E (eq. 9, paper units) integrates along ``outcome.path`` (the
true states along the motion) when the executor knows it, else along the
straight interpolation between the estimates before and after the action.

Termination: ``'success'`` only with the evidence of the strap's end (beyond
the paper, whose simulator knows it): the strap let go during a peel that held
it taut (``Outcome.released``) with the peeled length at the strap's known
length (``strap_length``; the estimate before that peel plus the peel's
distance, within ``length_tolerance``).  A strap that let go anywhere else --
in a rotation, mid-strap, or before the peel held it -- lost its tension
(slipped in the gripper, or slack further than the executor's pull-out): the
injected ``recover(belief, outcome)`` searches along the strap, re-tensions and
re-initializes the filter about its last estimate, and the episode goes on
(the planner explores next to re-triangulate the hinge), at most
``max_lost_tension`` times; without a recovery, ``'lost_tension'``.  With the
length unknown (``strap_length`` 0), a strap released in a peel ends the
episode as ``'detached'``, not as a success.  ``'forbidden_zone'`` when
``phi - theta`` after a peeling action is in the zone of Sec. IV-C (judged on
``outcome.truth`` when given, else on the estimate: a robot that believes it
is there stops); ``'max_steps'``; ``'slack'`` after ``max_slack_steps`` slack
actions in a row (the tautness assumption of Sec. III-A broke);
``'filter_diverged'`` after ``max_divergences`` reported divergences (0: never);
or the executor's own failure (``outcome.failure``, e.g. ``'unreachable'``).
An executor that knows the truth (the simulators) may say the strap came off
(``finished``); the verdict is still the rule above, so the evaluation and the
robot judge alike.

A peel that stopped at the force limit (beyond the paper: the ideal strap has
no peel force) is the one failure the loop recovers from, up to
``max_force_limit_stops`` times in a row: the strap would not follow within
the limit, so psi is steeper than the estimate says (the peel force grows as
1 / (1 + cos psi)).  The filter predicts the part of the peel that was done,
and the planner explores, turning toward shallow peel angles, before it peels
again.

The same holds before the limit (beyond the paper; ``tension_rise``, 0: off):
a peel that ends at over ``tension_rise`` times the median end tension of the
last ``TENSION_WINDOW`` peels (at least ``TENSION_MIN_PEELS`` of them) has met
a steeper psi than the estimate says, e.g. after a corner the filter has not
seen yet, and the planner explores the same way.  At 1.5 the excess over a
peel at the target psi = 80 deg means psi > 100 deg, well over the strength's
variation along a strap.  A risen peel enters the reference too, so that one
taken at a shallower psi (the blind probes) or a strap that is stronger further
on cannot keep triggering it; the median still ignores two risen peels of five.
An executor that measures no tension (``Outcome.tension`` None, the ideal
evaluation) never triggers it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
from typing import Any, Callable, List, Optional

import numpy as np
from velcro_controller.planner import forbidden_zone, PlannedStep
from velcro_estimator.strap_model import CostWeights, path_cost, PHI, R, THETA, wrap_angle

INTERPOLATION_SAMPLES = 10
FORCE_LIMIT = 'force_limit'
LOST_TENSION = 'lost_tension'
DETACHED = 'detached'
TENSION_WINDOW = 5          # peels whose median end tension is the reference of a rise
TENSION_MIN_PEELS = 3       # fewest of them before a rise is judged


@dataclass(frozen=True, eq=False)
class Outcome:
    """
    What executing one primitive gave back.

    ``path``: (K + 1, 5) true states along the motion (simulation only) for
    the cost; ``truth``: the true state after it (simulation only);
    ``finished``: no tension could be found after the action (the strap let
    go); ``released``: it let go while a peel held it taut (the evidence of the
    strap's end); ``slack``: the action left the strap slack
    (the executor has re-tensioned it); ``failure``: a non-empty reason stops
    the episode (the executor could not or must not go on); ``executed``: the
    fraction of a peel's d done before a ``'force_limit'`` stop; ``tension``:
    the strap tension at the primitive's end [N] (None: not measured).
    """

    finished: bool = False
    released: bool = False
    slack: bool = False
    failure: str = ''
    executed: float = 1.0
    tension: Optional[float] = None
    path: Optional[np.ndarray] = None
    truth: Optional[np.ndarray] = None
    info: Any = None


@dataclass(frozen=True, eq=False)
class Belief:
    """The estimator's answer: an estimate (``mean``, ``health_index``, ...) and particles."""

    estimate: Any
    particles: Optional[np.ndarray] = None


@dataclass(frozen=True)
class LoopConfig:
    """Termination and cost settings of the loop (see the module docstring)."""

    max_steps: int = 600
    max_slack_steps: int = 3
    max_force_limit_stops: int = 2
    tension_rise: float = 0.0
    max_divergences: int = 0
    forbidden_margin_deg: float = 5.0
    weights: CostWeights = field(default_factory=CostWeights)
    strap_length: float = 0.0           # [m] the strap's known length; 0: unknown
    length_tolerance: float = 0.05      # [m] of the peeled length at its end
    max_lost_tension: int = 2           # lost tensions an episode searches for

    def __post_init__(self) -> None:
        for name in ('max_steps', 'max_slack_steps'):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ValueError(f'LoopConfig.{name} must be an int >= 1, got {value!r}')
        for name in ('strap_length', 'length_tolerance'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value < 0.0:
                raise ValueError(f'LoopConfig.{name} must be a finite length >= 0 [m], '
                                 f'got {value!r}')
        for name in ('max_divergences', 'max_force_limit_stops', 'max_lost_tension'):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 0:
                raise ValueError(f'LoopConfig.{name} must be an int >= 0, got {value!r}')
        check_tension_rise(self.tension_rise)


@dataclass(frozen=True, eq=False)
class StepRecord:
    """One executed step, passed to ``on_step`` (for traces, feedback and metrics)."""

    index: int
    plan: PlannedStep
    outcome: Outcome
    belief: Optional[Belief]
    cost: float
    health_index: Optional[float]


@dataclass
class LoopResult:
    """Outcome of an episode: success, reason, E, step counts."""

    success: bool = False
    reason: str = 'max_steps'
    cost: float = 0.0
    steps: int = 0
    peel_actions: int = 0
    nonpeel_actions: int = 0
    explorations: int = 0
    divergences: int = 0
    slack_events: int = 0
    force_limit_stops: int = 0
    tension_rises: int = 0
    lost_tension: int = 0
    recoveries: int = 0
    final: Optional[Belief] = None
    records: List[StepRecord] = field(default_factory=list)


def check_tension_rise(value: float) -> None:
    """Raise ValueError unless ``value`` is 0 (off) or a finite ratio over 1."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or not (value == 0.0 or value > 1.0):
        raise ValueError(f'tension_rise must be 0 (off) or a finite ratio > 1, got {value!r}')


def _mean(belief: Optional[Belief]) -> Optional[np.ndarray]:
    if belief is None:
        return None
    return np.asarray(belief.estimate.mean, dtype=float)


def run_loop(planner, execute: Callable[[PlannedStep], Outcome],
             estimate: Optional[Callable[[PlannedStep, Outcome], Belief]],
             start: Any, config: LoopConfig = LoopConfig(),
             on_step: Optional[Callable[[StepRecord], None]] = None,
             should_stop: Optional[Callable[[], str]] = None,
             recover: Optional[Callable[[Optional[Belief], Outcome], Any]] = None
             ) -> LoopResult:
    """
    Run one episode.

    ``start`` is the initial :class:`Belief` (heuristic planner) or the true
    state (5,) (Full-Obs, ``estimate=None``).  ``should_stop()`` returning a
    non-empty reason (e.g. ``'canceled'``) ends the episode before the next
    action.  ``recover(belief, outcome)`` after a lost tension returns the new
    :class:`Belief` (Full-Obs: the true state) once the strap is taut again,
    or None when its search found nothing.  Returns a :class:`LoopResult`.
    """
    full_obs = estimate is None
    belief: Optional[Belief] = None if full_obs else start
    truth = np.asarray(start, dtype=float) if full_obs else None
    result = LoopResult()
    slack_run = stop_run = 0
    peel_tensions: List[float] = []      # end tensions of the measured peels
    while result.steps < config.max_steps:
        if should_stop is not None:
            reason = should_stop()
            if reason:
                result.reason = reason
                break
        if full_obs:
            plan = planner.next_step(truth)
        else:
            plan = planner.next_step(belief.estimate, belief.particles)
        before = _mean(belief) if belief is not None else truth
        outcome = execute(plan)
        action = plan.action
        result.steps += 1
        if int(action.s) == 0:
            result.peel_actions += 1
        else:
            result.nonpeel_actions += 1
        if plan.phase == 'explore':
            result.explorations += 1
        if (outcome.failure == FORCE_LIMIT and int(action.s) == 0
                and stop_run < config.max_force_limit_stops):
            stop_run += 1
            result.force_limit_stops += 1
            plan = replace(plan, action=replace(action, d=action.d * outcome.executed))
            outcome = replace(outcome, failure='')
            _request_exploration(planner)
        elif int(action.s) == 0:
            stop_run = 0
            if _tension_rose(outcome, peel_tensions, config.tension_rise):
                result.tension_rises += 1
                _request_exploration(planner)
        if outcome.failure:
            result.reason = outcome.failure
            break
        finished = bool(outcome.finished)
        slack = bool(outcome.slack) and not finished
        result.slack_events += int(slack)
        if outcome.truth is not None:
            truth = np.asarray(outcome.truth, dtype=float)
        health = None
        if not full_obs and not finished:
            belief = estimate(plan, outcome)
            health = belief.estimate.health_index
            if bool(getattr(belief.estimate, 'diverged', False)):
                result.divergences += 1
        after = _mean(belief) if belief is not None else truth
        step_cost = _step_cost(outcome, before, after, int(action.s), config.weights)
        result.cost += step_cost
        record = StepRecord(index=result.steps, plan=plan, outcome=outcome, belief=belief,
                            cost=step_cost, health_index=health)
        result.records.append(record)
        if on_step is not None:
            on_step(record)
        if int(action.s) == 0:
            # Without the truth, the estimate after the action (none when the strap came off).
            judged = truth if truth is not None else None if finished else _mean(belief)
            if judged is not None and forbidden_zone(
                    judged[PHI], judged[THETA], config.forbidden_margin_deg):
                result.reason = 'forbidden_zone'
                break
        if finished:
            verdict = end_verdict(plan, outcome, before, config)
            if verdict != LOST_TENSION:
                result.success, result.reason = verdict == 'success', verdict
                break
            result.lost_tension += 1
            found = None
            if recover is not None and result.lost_tension <= config.max_lost_tension:
                found = recover(belief, outcome)
            if found is None:
                result.reason = LOST_TENSION
                break
            result.recoveries += 1
            if full_obs:
                truth = np.asarray(found, dtype=float)
            else:
                belief = found
            slack_run = 0
            _request_exploration(planner)        # re-triangulate the hinge first
            continue
        slack_run = slack_run + 1 if slack else 0
        if slack_run >= config.max_slack_steps:
            result.reason = 'slack'
            break
        if config.max_divergences and result.divergences >= config.max_divergences:
            result.reason = 'filter_diverged'
            break
    result.final = belief
    return result


def end_verdict(plan: PlannedStep, outcome: Outcome, before: Optional[np.ndarray],
                config: LoopConfig) -> str:
    """
    Return what a strap that let go means: ``'success'``, ``'detached'`` or ``'lost_tension'``.

    The end of the strap shows as a release in a peel (``outcome.released``;
    the executor also reports a strap found off after a peel that ended taut)
    at the strap's length: the peeled length before the action (``before``, the
    estimate or the truth) plus a peel's executed distance reaches
    ``strap_length - length_tolerance``.  With the length unknown, a release
    in a peel is ``'detached'``.  Anything else lost the tension.
    """
    action = plan.action
    if not outcome.released or before is None:
        return LOST_TENSION
    if config.strap_length <= 0.0:
        return DETACHED
    peeled = float(action.d) * float(outcome.executed) if int(action.s) == 0 else 0.0
    reach = float(before[R]) + peeled
    return 'success' if reach >= config.strap_length - config.length_tolerance \
        else LOST_TENSION


def search_direction(hinge, tip) -> float:
    """Return the angle [rad] of the pull that looks for a lost tension: hinge -> tip."""
    delta = np.asarray(tip, dtype=float) - np.asarray(hinge, dtype=float)
    return math.atan2(float(delta[1]), float(delta[0]))


def _request_exploration(planner) -> None:
    """Ask the planner to explore toward shallow peel angles next (Full-Obs has no such step)."""
    request = getattr(planner, 'request_exploration', None)
    if request is not None:
        request()


def _tension_rose(outcome: Outcome, history: List[float], rise: float) -> bool:
    """
    Return True when a peel's end tension rose over ``rise`` times the reference.

    The reference is the median of the last ``TENSION_WINDOW`` entries of
    ``history``, to which the peel's tension is then appended.
    """
    tension = outcome.tension
    if (not rise or tension is None or outcome.failure or outcome.finished or outcome.slack
            or not math.isfinite(tension)):
        return False
    recent = history[-TENSION_WINDOW:]
    history.append(float(tension))
    return len(recent) >= TENSION_MIN_PEELS and tension > rise * float(np.median(recent))


def _step_cost(outcome: Outcome, before: Optional[np.ndarray], after: Optional[np.ndarray],
               s: int, weights: CostWeights) -> float:
    """E of one action (eq. 9): along the true path, else between the estimates."""
    if outcome.path is not None:
        return path_cost(np.asarray(outcome.path), s, weights)
    if before is None or after is None:
        return 0.0
    delta = after - before
    delta[PHI] = wrap_angle(delta[PHI])
    delta[R] = max(delta[R], 0.0)
    fractions = np.linspace(0.0, 1.0, INTERPOLATION_SAMPLES + 1)[:, None]
    return path_cost(before + fractions * delta, s, weights)
