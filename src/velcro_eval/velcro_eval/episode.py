# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
One closed-loop peeling episode: simulator + estimator + planner.

The loop follows the paper's evaluation (Sec. IV): the simulator
(:class:`velcro_sim.strap_sim.StrapSim`) is the ground truth and executes
every action ideally -- a peeling action is a straight tip move
``move_tip(alpha, d)``, a non-peeling action a rotation about the true hinge
``rotate_about_hinge(dphi)``.  After each action the loop observes, runs the
filter updates the planner asked for (F1 beta, F2 tip, auxiliary theta
estimator + F3), and adds the energy cost E of eq. (9) integrated along the
*true* motion path (``strap_model.path_cost``, paper units).

Termination: success when the whole strap is peeled (judged as the robot
judges it, :func:`velcro_controller.peeling_loop.end_verdict`: the strap came
off in a peel with the estimated peeled length at its length); failure reasons
``'forbidden_zone'`` (true ``phi - theta`` < 5 deg or > 175 deg after a peeling
action, Sec. IV-C, including the action that detaches the strap's end),
``'max_steps'``, ``'slack'`` (an action leaves the tip closer to the hinge than
taut -- the loop then re-tensions it, as the paper's separate tautness
controller would -- for ``max_slack_steps`` actions in a row: the tautness
assumption of Sec. III-A broke) and ``'filter_diverged'`` (the filter reported
divergence ``max_divergences`` times; off by default).

The tension channel (``EpisodeConfig.tension``, beyond the paper's protocol,
which measures the force's direction only): a peel reports its end tension,
the strap's peel force at the end state (:class:`velcro_sim.peel_law.PeelLaw`
with the ROS simulator's strap strengths, times ``1 + tension_noise * N(0, 1)``),
the loop's tension-rise rule (:func:`velcro_controller.peeling_loop.run_loop`,
the planner node's ``tension_rise``) explores after a peel whose tension rose,
and F1's peel-force bound gets the tension as the estimator node's does
(``FilterConfig.peel_force_bound``, off by default).

Determinism: :func:`episode_seeds` derives independent streams (scenario
configuration, simulator noise, filter, planner, and the tension channel's
strap) from ``(seed, shape, index)`` with :class:`numpy.random.SeedSequence`,
so both methods see the same configuration and the same sensor noise stream
for a given episode.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
from typing import Any, Dict, List, Optional
import zlib

import numpy as np
from velcro_controller.peeling_loop import (
    Belief, check_tension_rise, LoopConfig, Outcome, run_loop, StepRecord)
from velcro_controller.planner import FullObsPlanner, HeuristicPlanner, PlannerConfig
from velcro_controller.planner_config import PlannerNodeConfig
from velcro_estimator.estimator_core import EstimatorNodeConfig
from velcro_estimator.filter_step import filter_step, initialize, StepObservation
from velcro_estimator.hinge_track import executed_rotation, rotate_planar, signed_angle
from velcro_estimator.strap_model import CostWeights, HX, HY, PHI, R, THETA, wrap_angle

METHODS = ('full_obs', 'pf_heuristic')
#: Diagnostic oracles (never part of the method): what of the truth the filter
#: is given after a step.  'theta_f3': theta, only where F3 runs (after an
#: exploration); 'theta_all': theta after every action; 'hinge': the hinge
#: position and r after every action.
ORACLES = ('none', 'theta_f3', 'theta_all', 'hinge')
PATH_SIGMA = EstimatorNodeConfig().path_sigma
#: How a rotation is executed: about the true hinge (the paper's ideal action), or about
#: the estimated hinge with the strap kept taut (what the force loop does on an arm; the
#: filter still models a rotation about the true hinge).
EXECUTIONS = ('ideal', 'estimated_hinge')
FAILURE_REASONS = ('forbidden_zone', 'max_steps', 'slack', 'filter_diverged')
STREAMS = ('scenario', 'sim', 'filter', 'planner', 'strap')


@dataclass(frozen=True)
class EpisodeConfig:
    """
    Settings of one episode (SI units except ``noise_deg``).

    Fields:

        noise_deg: standard deviation of the beta noise (paper: 1 deg).
        num_particles: particles of the filter (None: the filter's default).
        planner: the planners' configuration (guard on/off lives there).
        weights: c1 per cm and c2 per rad of eq. (9).
        max_steps: actions before the episode fails with 'max_steps'.
        max_slack_steps: consecutive slack actions that fail an episode.
        max_divergences: filter divergences that fail an episode (0: never).
        record_trace: keep per-step true state, estimate and some particles.
        trace_particles: particles kept per step in the trace.
        sim_overrides: extra ``SimConfig`` fields (e.g. tip noise).
        filter_overrides: extra ``FilterConfig`` fields.
        oracle: a diagnostic of :data:`ORACLES` ('none' for the method).
        sigma_beta_from_noise: the filter's sigma_1 (eq. 5) is the simulated
            sensor's beta noise ``noise_deg`` (when > 0), as a deployment sets
            it to its sensor's specification; False keeps the filter
            parameters' value.
        execution: how rotations are executed, one of :data:`EXECUTIONS`.
        path_fit: with 'estimated_hinge', measure the executed angle from the tip
            path as the estimator node does (``EstimatorNodeConfig.rotation_path_fit``).
        path_noise: radial scatter of that path [m] (the tautness loop's error).
        path_samples: tips of a rotation's path that the fit sees (the estimator
            node keeps them at 200 Hz: a median 164 per exploration in
            ``loop_sim``'s default flat episode; the sim's 5-10 sub-steps leave 4-9,
            too few to estimate the fit's own scatter).
        tension: the tension channel (module docstring; beyond the paper's protocol).
        tension_rise: the rise that makes the loop explore (the planner node's).
        tension_noise: relative std of a measured end tension.
    """

    noise_deg: float = 1.0
    num_particles: Optional[int] = None
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    weights: CostWeights = field(default_factory=CostWeights)
    max_steps: int = 600
    max_slack_steps: int = 3
    max_divergences: int = 0
    record_trace: bool = False
    trace_particles: int = 60
    sim_overrides: Dict[str, Any] = field(default_factory=dict)
    filter_overrides: Dict[str, Any] = field(default_factory=dict)
    oracle: str = 'none'
    sigma_beta_from_noise: bool = True
    execution: str = 'ideal'
    path_fit: bool = True
    path_noise: float = 1e-4
    path_samples: int = 100
    tension: bool = False
    tension_rise: float = PlannerNodeConfig().tension_rise
    tension_noise: float = 0.05

    def __post_init__(self) -> None:
        if self.execution not in EXECUTIONS:
            raise ValueError(f'EpisodeConfig.execution must be one of {EXECUTIONS}, '
                             f'got {self.execution!r}')
        if self.oracle not in ORACLES:
            raise ValueError(f'EpisodeConfig.oracle must be one of {ORACLES}, '
                             f'got {self.oracle!r}')
        if not math.isfinite(self.noise_deg) or self.noise_deg < 0.0 or self.noise_deg > 45.0:
            raise ValueError(f'EpisodeConfig.noise_deg must be in [0, 45], got {self.noise_deg!r}')
        if self.num_particles is not None and (
                isinstance(self.num_particles, bool) or int(self.num_particles) < 1
                or int(self.num_particles) != self.num_particles):
            raise ValueError(
                f'EpisodeConfig.num_particles must be a positive int, got {self.num_particles!r}')
        for name in ('max_steps', 'max_slack_steps', 'trace_particles', 'path_samples'):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ValueError(f'EpisodeConfig.{name} must be an int >= 1, got {value!r}')
        if int(self.max_divergences) != self.max_divergences or self.max_divergences < 0:
            raise ValueError('EpisodeConfig.max_divergences must be an int >= 0')
        check_tension_rise(self.tension_rise)
        if not math.isfinite(self.tension_noise) or not 0.0 <= self.tension_noise <= 1.0:
            raise ValueError(f'EpisodeConfig.tension_noise must be in [0, 1], '
                             f'got {self.tension_noise!r}')


@dataclass
class EpisodeResult:
    """Outcome of one episode; ``cost`` is E of eq. (9) in the paper's units."""

    method: str
    shape: str
    index: int
    success: bool
    reason: str
    cost: float
    steps: int
    peel_actions: int
    nonpeel_actions: int
    explorations: int = 0
    guard_interventions: int = 0
    rmse_hinge_cm: Optional[float] = None
    rmse_theta_deg: Optional[float] = None
    #: theta's RMSE with each step weighted by the length it peeled: per metre of
    #: strap, so a shorter step_length cannot improve it by sampling more often
    rmse_theta_peeled_deg: Optional[float] = None
    rmse_phi_deg: Optional[float] = None
    rmse_r_cm: Optional[float] = None
    min_angle_deg: float = float('nan')
    max_angle_deg: float = float('nan')
    divergences: int = 0
    slack_events: int = 0
    tension_rises: int = 0
    peeled: float = 0.0
    initial_angle_deg: float = float('nan')
    failure_stage: str = ''
    trace: Optional[Dict[str, np.ndarray]] = None

    def summary(self) -> Dict[str, Any]:
        """Return the JSON-friendly fields (no trace)."""
        out = {k: v for k, v in self.__dict__.items() if k != 'trace'}
        for key, value in out.items():
            if isinstance(value, float) and not math.isfinite(value):
                out[key] = None
        return out


def shape_code(shape: str) -> int:
    """Stable integer for a shape key (so adding shapes never reseeds others)."""
    return zlib.crc32(shape.encode('utf-8'))


def episode_seeds(seed: int, shape: str, index: int) -> Dict[str, np.random.SeedSequence]:
    """Return the independent seed streams (:data:`STREAMS`) of episode ``index`` of ``shape``."""
    root = np.random.SeedSequence(entropy=int(seed), spawn_key=(shape_code(shape), int(index)))
    return dict(zip(STREAMS, root.spawn(len(STREAMS))))


def make_rngs(seed: int, shape: str, index: int) -> Dict[str, np.random.Generator]:
    """Return one :class:`numpy.random.Generator` per stream of :func:`episode_seeds`."""
    return {k: np.random.default_rng(v) for k, v in episode_seeds(seed, shape, index).items()}


def _sim_modules():
    from velcro_sim import strap_sim
    return strap_sim


def _filter_module():
    from velcro_estimator import particle_filter
    return particle_filter


#: Length of the simulator's sub-steps of a peel [m]: the hinge is solved and E
#: integrated every millimetre (10 sub-steps of Algorithm 1's 1 cm peel), whatever d.
SUBSTEP_LENGTH = 0.001


def make_sim(scenario, config: EpisodeConfig, rng: np.random.Generator):
    """Build the ground-truth simulator with the configured beta noise and sub-steps."""
    strap_sim = _sim_modules()
    kwargs = dict(config.sim_overrides)
    kwargs['beta_noise_std'] = math.radians(config.noise_deg)
    kwargs.setdefault('substeps', max(1, round(config.planner.step_length / SUBSTEP_LENGTH)))
    return strap_sim.StrapSim(scenario, strap_sim.SimConfig(**kwargs), rng)


def make_filter(config: EpisodeConfig, rng: np.random.Generator):
    """Build the particle filter (it owns the auxiliary theta estimator)."""
    particle_filter = _filter_module()
    kwargs = dict(config.filter_overrides)
    if config.num_particles is not None:
        kwargs['num_particles'] = int(config.num_particles)
    if config.sigma_beta_from_noise and config.noise_deg > 0.0:
        kwargs.pop('sigma_beta', None)
        kwargs['sigma_beta_deg'] = float(config.noise_deg)
    fcfg = particle_filter.FilterConfig.from_mapping(kwargs, source='filter_overrides')
    return particle_filter.ParticleFilter(fcfg, rng)


class _Trace:
    """Per-step records of an episode (only when asked)."""

    def __init__(self, keep: int, rng: Optional[np.random.Generator]) -> None:
        self.keep = keep
        self.rows: Dict[str, List[Any]] = {k: [] for k in (
            'true', 'mean', 'std', 's', 'phase', 'z', 'cost', 'particles')}

    def add(self, true, mean, std, s, phase, z, cost, particles) -> None:
        self.rows['true'].append(np.array(true, dtype=float))
        self.rows['mean'].append(np.full(5, np.nan) if mean is None else np.array(mean))
        self.rows['std'].append(np.full(5, np.nan) if std is None else np.array(std))
        self.rows['s'].append(int(s))
        self.rows['phase'].append(phase)
        self.rows['z'].append(np.nan if z is None else float(z))
        self.rows['cost'].append(float(cost))
        if particles is None:
            self.rows['particles'].append(np.full((self.keep, 5), np.nan))
        else:
            parts = np.asarray(particles)
            stride = max(1, len(parts) // self.keep)
            sub = parts[::stride][:self.keep]
            if len(sub) < self.keep:
                sub = np.vstack([sub, np.full((self.keep - len(sub), 5), np.nan)])
            self.rows['particles'].append(np.array(sub))

    def arrays(self) -> Dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.rows.items()}


def run_episode(scenario, method: str, rngs: Dict[str, np.random.Generator],
                config: EpisodeConfig = EpisodeConfig(), shape: str = '',
                index: int = 0) -> EpisodeResult:
    """
    Run one episode of ``method`` ('full_obs' or 'pf_heuristic') on ``scenario``.

    The loop is :func:`velcro_controller.peeling_loop.run_loop` (the same as
    the planner node's) with the simulator as executor and a local filter
    step as estimator.  ``rngs`` holds the generators ``'sim'``, ``'filter'``
    and ``'planner'`` (:func:`make_rngs`), and ``'strap'`` with the tension
    channel.  Returns an :class:`EpisodeResult`.
    """
    if method not in METHODS:
        raise ValueError(f'unknown method {method!r}; expected one of {METHODS}')
    sim = make_sim(scenario, config, rngs['sim'])
    start = np.asarray(sim.true_state(), dtype=float)
    use_pf = method == 'pf_heuristic'
    pf = None
    if use_pf:
        pf = make_filter(config, rngs['filter'])
        obs = sim.observe()
        first = initialize(pf, StepObservation(np.asarray(obs.tip, dtype=float),
                                               float(obs.beta), bool(obs.taut)))
        planner = HeuristicPlanner(config.planner, rngs['planner'])
        begin = Belief(first, pf.particles)
    else:
        planner = FullObsPlanner(config.planner)
        begin = start
    trace = _Trace(config.trace_particles, None) if config.record_trace else None
    if trace is not None:
        first = pf.estimate() if use_pf else None
        trace.add(start, None if first is None else first.mean,
                  None if first is None else first.std, 1, 'start', None, 0.0,
                  pf.particles if use_pf else None)

    belief = {'last': begin if use_pf else None, 'path': np.zeros((0, 2))}
    about_estimate = use_pf and config.execution != 'ideal'
    path_rng = np.random.default_rng(rngs['sim'].integers(2 ** 32)) if about_estimate else None
    law = None
    if config.tension:
        from velcro_sim.elastic_strap import ElasticStrapConfig
        from velcro_sim.peel_law import PeelLaw
        law = PeelLaw.from_config(ElasticStrapConfig(), rngs['strap'])

    def execute(plan) -> Outcome:
        action = plan.action
        if action.s == 0:
            motion = sim.move_tip(action.alpha, action.d)
        elif about_estimate:
            centre = np.asarray(belief['last'].estimate.mean, dtype=float)[[HX, HY]]
            motion = sim.rotate_about_hinge(
                rotation_about(np.asarray(sim.tip, dtype=float), centre,
                               np.asarray(sim.hinge, dtype=float), action.dphi),
                samples=config.path_samples)
            tips = np.asarray(motion.tips, dtype=float)[1:-1]
            belief['path'] = tips + config.path_noise * path_rng.standard_normal(tips.shape)
        else:
            motion = sim.rotate_about_hinge(action.dphi)
        finished = bool(motion.finished) or bool(sim.finished)
        slack = bool(getattr(motion, 'slack', False)) and not finished
        if slack:
            # The separate tautness controller (Sec. I) pulls the tip straight out
            # until taut again; nothing peels, so it adds no cost (eq. 9).
            sim.retension()
        truth = np.asarray(sim.true_state(), dtype=float)
        tension = None
        if law is not None and action.s == 0 and not (finished or slack):
            noise = 1.0 + config.tension_noise * float(rngs['strap'].standard_normal())
            tension = max(noise, 0.0) * law.peel_force(
                float(wrap_angle(truth[PHI] - truth[THETA])), float(truth[R]))
        # The kinematic strap comes off only where the hinge reaches its end, in a peel.
        return Outcome(finished=finished, released=finished and action.s == 0, slack=slack,
                       tension=tension, path=np.asarray(motion.path), truth=truth)

    def estimate(plan, outcome: Outcome) -> Belief:
        obs = sim.observe()
        tip = np.asarray(obs.tip, dtype=float)
        taut = bool(getattr(obs, 'taut', True))
        executed = executed_std = None
        if about_estimate and config.path_fit and not plan.action.is_peeling and taut \
                and pf.last_tip is not None:
            executed, executed_std = executed_rotation(
                belief['path'], pf.last_tip, tip, plan.action.dphi, PATH_SIGMA)
        filter_step(pf, plan.action, plan.updates, plan.run_theta_estimator,
                    StepObservation(tip, float(obs.beta), taut, executed,
                                    executed_dphi_std=executed_std,
                                    peel_tension=outcome.tension))
        _apply_oracle(pf, config.oracle, plan, outcome.truth)
        belief['last'] = Belief(pf.estimate(), pf.particles)
        return belief['last']

    err_h: List[float] = []
    err_th: List[float] = []
    err_phi: List[float] = []
    err_r: List[float] = []
    peeled: List[float] = []
    last_r = [None]
    angles: List[float] = []

    def on_step(record: StepRecord) -> None:
        true = record.outcome.truth
        mean = std = None
        if use_pf and record.belief is not None and not record.outcome.finished:
            mean = np.asarray(record.belief.estimate.mean)
            std = np.asarray(record.belief.estimate.std)
            err_h.append(math.hypot(mean[HX] - true[HX], mean[HY] - true[HY]))
            err_th.append(float(wrap_angle(mean[THETA] - true[THETA])))
            err_phi.append(float(wrap_angle(mean[PHI] - true[PHI])))
            err_r.append(float(mean[R] - true[R]))
            peeled.append(0.0 if last_r[0] is None else max(float(true[R]) - last_r[0], 0.0))
        last_r[0] = float(true[R])
        if record.plan.action.s == 0:
            angles.append(float(wrap_angle(true[PHI] - true[THETA])))
        if trace is not None:
            trace.add(true, mean, std, record.plan.action.s, record.plan.phase,
                      record.health_index, sum_cost[0] + record.cost,
                      pf.particles if use_pf else None)
        sum_cost[0] += record.cost

    sum_cost = [0.0]
    loop = LoopConfig(max_steps=config.max_steps, max_slack_steps=config.max_slack_steps,
                      max_divergences=config.max_divergences,
                      tension_rise=config.tension_rise if config.tension else 0.0,
                      forbidden_margin_deg=config.planner.forbidden_margin_deg,
                      weights=config.weights, strap_length=float(scenario.strap_length))
    out = run_loop(planner, execute, estimate if use_pf else None, begin, loop, on_step)
    guard = getattr(planner, 'guard_stats', None)
    result = EpisodeResult(
        method=method, shape=shape, index=int(index), success=out.success, reason=out.reason,
        cost=float(out.cost), steps=out.steps, peel_actions=out.peel_actions,
        nonpeel_actions=out.nonpeel_actions, explorations=out.explorations,
        guard_interventions=0 if guard is None else guard.shortened + guard.explorations
        + guard.gave_up,
        divergences=out.divergences, slack_events=out.slack_events,
        tension_rises=out.tension_rises,
        peeled=float(np.asarray(sim.true_state())[R]),
        initial_angle_deg=math.degrees(wrap_angle(start[PHI] - start[THETA])))
    if not out.success:
        # Where it failed: on one of the first two peels, on the peel that
        # detached the strap's end (a run-away peel), or in between.
        if out.reason == 'forbidden_zone' and bool(sim.finished):
            result.failure_stage = 'detach'
        elif out.peel_actions <= 2:
            result.failure_stage = 'start'
        else:
            result.failure_stage = 'middle'
    if err_h:
        result.rmse_hinge_cm = 100.0 * _rms(err_h)
        result.rmse_theta_deg = math.degrees(_rms(err_th))
        result.rmse_phi_deg = math.degrees(_rms(err_phi))
        result.rmse_r_cm = 100.0 * _rms(err_r)
        if sum(peeled) > 0.0:
            result.rmse_theta_peeled_deg = math.degrees(_rms(err_th, peeled))
    if angles:
        result.min_angle_deg = math.degrees(min(angles))
        result.max_angle_deg = math.degrees(max(angles))
    if trace is not None:
        result.trace = trace.arrays()
    return result


def _apply_oracle(pf, oracle: str, plan, truth) -> None:
    """Overwrite particle columns with the truth (diagnostic ladder, :data:`ORACLES`)."""
    if oracle == 'none' or truth is None:
        return
    if oracle == 'theta_f3' and not (plan.run_theta_estimator and 'F3' in plan.updates):
        return
    X = np.array(pf.particles)
    if oracle in ('theta_f3', 'theta_all'):
        X[:, THETA] = truth[THETA]
    else:
        X[:, HX] = truth[HX]
        X[:, HY] = truth[HY]
        X[:, R] = truth[R]
    pf.set_particles(X)


def rotation_about(tip, centre, hinge, dphi: float) -> float:
    """
    Return the angle about ``hinge`` of turning ``tip`` by ``dphi`` about ``centre``.

    The tautness loop keeps the strap taut, so the tip ends on the ray from the
    true hinge through the nominal end point centre + Rot(dphi) (tip - centre).
    """
    end = centre + rotate_planar(tip - centre, dphi)
    return signed_angle(tip - hinge, end - hinge)


def _rms(values: List[float], weights: Optional[List[float]] = None) -> float:
    arr = np.asarray(values, dtype=float)
    return float(np.sqrt(np.average(arr * arr, weights=weights)))


def with_guard(config: EpisodeConfig, enabled: bool) -> EpisodeConfig:
    """Return ``config`` with the look-ahead guard switched on or off."""
    return replace(config, planner=replace(config.planner, guard_enabled=bool(enabled)))
