# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The estimator node's logic without ROS: sensor samples in, filter steps out.

The particle filter runs once per primitive (paper, Algorithm 1). When the
planner reports that a primitive has ended (a ``FilterStep`` request), the
estimator averages the tip (Pinocchio FK of the joint positions) and the
in-plane force (the wrench rotated out of its frame into the strap plane,
minus the force loop's tare) over a short quasi-static dwell, then runs
:func:`velcro_estimator.filter_step.filter_step` -- predict with the executed
action and the listed updates -- or initializes the filter.  Averaging the
dwell removes the sensor's white noise; a direction error that persists over
the primitive is what the filter's sigma_1 (eq. 5) models.

A dwell starts at the primitive's end (the request's stamp), usually a few
milliseconds before the request arrives: the samples since then, kept at the
path's rate, count toward it.

Between steps (while a primitive executes) it keeps the taut tips: the force
loop turns a rotation about the estimated hinge while it keeps the strap taut,
so that path is an arc about the true hinge, and a circle fit to it gives the
angle actually turned there (``rotation_path_fit``, beyond the paper).

A taut strap stretches (beyond the paper, ``strap_ea``, or once the force loop
has measured it, the EA it identified, :mod:`velcro_estimator.strap_stiffness`):
under the tension T
the tip is ``r (1 + T / EA)`` from the hinge, where eqs. (3) and (6) put it at
``r``.  The dwell's tip and the path are mapped onto the inextensible strap
(:func:`velcro_estimator.strap_model.unstretched`, about the estimated hinge),
and a peel is predicted with the mapped tip's own move rather than the
commanded one: a rotation ends at the tautness loop's tension and a peel at the
peel force, so part of each commanded d only stretches the strap.  On a strap
of EA = 300 N the commanded d made the filter read that shortfall as the peel
gain of a wrong theta, until theta was over 90 deg off (docs/graph_vs_core.md).

Samples with NaN/Inf, or joint states missing a configured joint, are dropped
and counted, never used.  A dwell that collects too few samples within
``dwell_timeout`` fails (:class:`DwellTimeout`): no estimate is invented.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
import math
from typing import Deque, Dict, Optional, Sequence

import numpy as np

from velcro_estimator.arm_kinematics import (
    ArmModel, beta_and_tension, largest_sigma, MissingJoint, noise_floor)
from velcro_estimator.filter_step import (
    check_updates, filter_step, initialize, reinitialize, StepObservation)
from velcro_estimator.hinge_track import executed_rotation
from velcro_estimator.params import check_ranges, param
from velcro_estimator.particle_filter import Estimate, ParticleFilter
from velcro_estimator.strap_model import Action, unstretched

INITIALIZE, UPDATE, REINITIALIZE = 0, 1, 2
PATH_RATE = 200.0        # [Hz] tip samples kept for a rotation's path fit
PATH_SECONDS = 30.0      # [s] the longest primitive whose path is kept whole
RECENT_SECONDS = 0.5     # [s] samples kept for a dwell that starts before its request arrives
PEEL_TENSION_PERCENTILE = 90.0   # a peel's tension: robust to its rise and relaxation
PEEL_TENSION_MIN_SAMPLES = 5    # fewer taut path samples: no peel tension reported


@dataclass(frozen=True)
class EstimatorNodeConfig:
    """Settings of the estimator node beyond the filter's and the geometry's."""

    dwell_duration: float = param(0.05, 'quasi-static averaging window after a primitive [s]',
                                  low=0.0, high=5.0)
    dwell_min_samples: int = param(10, 'fewest wrench samples a dwell averages', low=1,
                                   high=100000)
    dwell_timeout: float = param(2.0, 'a dwell without enough samples by then fails [s]',
                                 low=0.01, high=60.0)
    tension_threshold: float = param(0.3, 'tension below which the strap counts as slack '
                                     "(F1/F2 skipped; as the force loop's), or below the "
                                     "dwell mean's noise floor [N]", low=0.0,
                                     high=100.0)
    seed: int = param(0, 'seed of the filter random stream (-1: from the OS)', low=-1,
                      high=2 ** 31 - 1)
    rotation_path_fit: bool = param(True, 'measure the angle a rotation turned about the true '
                                    'hinge from its taut tip path (the force loop turns '
                                    'about the estimated hinge)')
    strap_ea: float = param(4000.0, 'strap axial stiffness EA: tips under tension are mapped '
                            "to the inextensible strap's (0: inextensible, the paper) [N]",
                            low=0.0, high=1e7)
    use_identified_ea: bool = param(True, 'map with the EA the force loop measured '
                                    '(/velcro/strap_stiffness) once it arrives; strap_ea is '
                                    'the guess before that')
    path_sigma: float = param(2e-4, "radial scatter of a taut tip path (the tautness loop's "
                              'tension error over the strap stiffness) [m]', low=1e-6,
                              high=0.01)

    def __post_init__(self) -> None:
        """Validate the ranges; the timeout must outlast the dwell."""
        check_ranges(self)
        if self.dwell_timeout <= self.dwell_duration:
            raise ValueError(f'EstimatorNodeConfig.dwell_timeout ({self.dwell_timeout!r} s) '
                             f'must be longer than dwell_duration ({self.dwell_duration!r} s)')


class DwellTimeout(RuntimeError):
    """A dwell did not collect enough valid samples in time."""


@dataclass
class Request:
    """A pending filter step (from the planner's FilterStep)."""

    seq: int
    mode: int
    action: Optional[Action]
    updates: tuple
    run_theta_estimator: bool
    start: float
    forces: list = field(default_factory=list)
    tips: list = field(default_factory=list)
    path: list = field(default_factory=list)     # taut (tip x, tip y, tension) before it


@dataclass(frozen=True, eq=False)
class Completed:
    """
    A finished filter step: its sequence number, estimate, particles and the dwell.

    ``action`` is the one handed to the filter step (a peel's: the mapped tip's
    move when ``strap_ea`` is set); None at INITIALIZE.
    """

    seq: int
    estimate: Estimate
    particles: np.ndarray
    observation: StepObservation
    tension: float
    action: Optional[Action] = None


class EstimatorCore:
    """Sensor bookkeeping, dwell averaging and the filter step (see the module docstring)."""

    def __init__(self, arm: ArmModel, pf: ParticleFilter, config: EstimatorNodeConfig) -> None:
        self.arm = arm
        self.pf = pf
        self.config = config
        self.q: Optional[np.ndarray] = None
        self.bias: Dict[str, np.ndarray] = {}
        self.pending: Optional[Request] = None
        self.dropped = {'wrench': 0, 'joint_state': 0}
        self.last_seq = 0
        self.strap_ea = float(config.strap_ea)     # the mapping's EA (see on_strap_ea)
        # Taut tips while no step is pending (a primitive executes), for the rotation's
        # path fit; at most PATH_RATE per second, the last PATH_SECONDS.
        self._path: Deque[np.ndarray] = deque(maxlen=int(PATH_RATE * PATH_SECONDS))
        self._path_time = -math.inf
        # Every sample computed while no dwell runs: (stamp, in-plane force, tip).
        self._recent: Deque[tuple] = deque(maxlen=int(PATH_RATE * RECENT_SECONDS))
        self._newest = -math.inf         # stamp of the newest dwell sample

    # -- inputs ----------------------------------------------------------------------------
    def on_joint_state(self, names: Sequence[str], positions: Sequence[float]) -> bool:
        """Store the configured joints' positions; False (dropped, counted) when invalid."""
        try:
            self.q = self.arm.from_joint_state(names, positions)
        except MissingJoint:
            self.dropped['joint_state'] += 1
            return False
        return True

    def on_strap_ea(self, ea: float) -> bool:
        """
        Use the EA [N] the force loop identified for the stretch mapping; False if ignored.

        Ignored with ``strap_ea`` 0 (an inextensible strap, the paper's) or
        ``use_identified_ea`` off, and for a value that is not a finite EA > 0.
        """
        ea = float(ea)
        if self.config.strap_ea <= 0.0 or not self.config.use_identified_ea \
                or not (math.isfinite(ea) and ea > 0.0):
            return False
        self.strap_ea = ea
        return True

    def on_bias(self, frame: str, force: Sequence[float]) -> None:
        """Store the force loop's tare (the bias it subtracts) for wrenches in ``frame``."""
        force = np.asarray(force, dtype=float)
        if force.shape == (3,) and np.all(np.isfinite(force)):
            self.bias[frame] = force

    def on_wrench(self, now: float, frame: str, force: Sequence[float]) -> bool:
        """
        Add a wrench sample stamped ``now`` [s]; False (dropped, counted) when invalid.

        Samples stamped from a pending step's start on belong to its dwell; earlier
        ones (and all while no step is pending) to the primitive's path.
        """
        force = np.asarray(force, dtype=float)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            self.dropped['wrench'] += 1
            return False
        request = self.pending
        if self.q is None or not self.wants_sample(now):
            return True
        in_dwell = request is not None and now >= request.start
        try:
            plane_force = self.arm.force_in_plane(
                self.q, frame, force - self.bias.get(frame, np.zeros(3)))
        except ValueError:
            self.dropped['wrench'] += 1
            return False
        tip = self.arm.tip_plane(self.q)
        if in_dwell:
            request.forces.append(plane_force)
            request.tips.append(tip)
            self._newest = max(self._newest, now)
        else:
            self._recent.append((now, plane_force, tip))
            tension = float(np.hypot(*plane_force))
            if tension >= self.config.tension_threshold:
                # (A sample stamped before a pending step's start arrived late: it is still
                # the primitive's.)
                (self._path if request is None else request.path).append(
                    np.array([tip[0], tip[1], tension]))
                self._path_time = now
        return True

    def wants_sample(self, now: float) -> bool:
        """Return True if a wrench sample stamped ``now`` would be used (dwell or path)."""
        request = self.pending
        if request is not None and now >= request.start:
            return True
        return (self.config.rotation_path_fit or self.pf.config.peel_force_bound) and \
            now - self._path_time >= 1.0 / PATH_RATE

    # -- requests --------------------------------------------------------------------------
    def request(self, now: float, seq: int, mode: int, action: Optional[Action],
                updates: Sequence[str] = (), run_theta_estimator: bool = False) -> None:
        """Start the dwell of a filter step from ``now`` [s] on (replaces a pending one)."""
        if mode not in (INITIALIZE, UPDATE, REINITIALIZE):
            raise ValueError(f'unknown FilterStep mode {mode!r}')
        if mode == UPDATE and action is None:
            raise ValueError('an UPDATE needs the executed action')
        if mode != INITIALIZE and not self.pf.initialized:
            raise ValueError(f'mode {mode} before INITIALIZE: the filter is not initialized')
        path = list(self._path)
        self._path.clear()
        self.pending = Request(seq=int(seq), mode=mode, action=action,
                               updates=check_updates(updates),
                               run_theta_estimator=bool(run_theta_estimator), start=now,
                               path=path)
        for stamp, force, tip in self._recent:
            if stamp >= now:
                self.pending.forces.append(force)
                self.pending.tips.append(tip)
                self._newest = max(self._newest, stamp)
        self._recent.clear()

    def poll(self, now: float) -> Optional[Completed]:
        """
        Finish the pending step once its dwell is complete; raise DwellTimeout if late.

        ``now`` is the clock [s] for the timeout; completeness goes by sample stamps.
        """
        request = self.pending
        if request is None:
            return None
        cfg = self.config
        # The dwell is complete when samples stamped over its whole window have arrived
        # (sensor stamps: a backlog under load delivers them late, never out of window).
        covered = self._newest - request.start
        if covered < cfg.dwell_duration or len(request.forces) < cfg.dwell_min_samples:
            elapsed = now - request.start
            if elapsed > cfg.dwell_timeout:
                self.pending = None
                raise DwellTimeout(
                    f'filter step {request.seq}: {len(request.forces)} valid wrench samples '
                    f'in {elapsed:.2f} s (need {cfg.dwell_min_samples}); is the sensor '
                    'publishing and the joint state complete?')
            return None
        self.pending = None
        forces = np.asarray(request.forces)
        force = np.mean(forces, axis=0)
        tip = np.mean(np.asarray(request.tips), axis=0)
        beta, tension = beta_and_tension(force)
        # The mean's direction error: the spread across it over sqrt(N), over the tension.
        across = forces @ np.array([-math.sin(beta), math.cos(beta)])
        beta_std = float(np.std(across) / math.sqrt(len(forces)) / max(tension, 1e-9))
        # Taut over the threshold and over the noise floor of the mean (a slack strap's
        # noise must not read taut).
        spread = largest_sigma(np.cov(forces.T)) if len(forces) > 1 else 0.0
        taut = tension >= max(cfg.tension_threshold,
                              noise_floor(spread / math.sqrt(len(forces))))
        executed = executed_std = peel_tension = None
        action = request.action
        before = self.pf.last_tip if self.pf.initialized else None
        path = np.reshape(request.path, (-1, 3))
        if self.strap_ea > 0.0:
            hinge = self.pf.estimate().hinge if self.pf.initialized else \
                tip + self.pf.config.prior_r_mean * np.array([math.cos(beta), math.sin(beta)])
            tip = unstretched(tip, hinge, tension, self.strap_ea)
            path = np.column_stack((unstretched(path[:, :2], hinge, path[:, 2], self.strap_ea),
                                    path[:, 2]))
            if request.mode == UPDATE and action.is_peeling and taut and before is not None:
                action = Action.peel(*beta_and_tension(tip - before))   # its angle and length
        if (cfg.rotation_path_fit and request.mode == UPDATE and not action.is_peeling
                and taut and before is not None):
            executed, executed_std = executed_rotation(path[:, :2], before, tip, action.dphi,
                                                       cfg.path_sigma)
        if (request.mode == UPDATE and action.is_peeling
                and len(path) >= PEEL_TENSION_MIN_SAMPLES):
            peel_tension = float(np.percentile(path[:, 2], PEEL_TENSION_PERCENTILE))
        obs = StepObservation(tip=tip, beta=beta, taut=taut, executed_dphi=executed,
                              beta_std=min(beta_std, math.pi), executed_dphi_std=executed_std,
                              peel_tension=peel_tension)
        if request.mode == INITIALIZE:
            initialize(self.pf, obs)
        elif request.mode == REINITIALIZE:
            reinitialize(self.pf, obs)
        else:
            filter_step(self.pf, action, request.updates,
                        request.run_theta_estimator, obs)
        self.last_seq = request.seq
        return Completed(seq=request.seq, estimate=self.pf.estimate(),
                         particles=np.array(self.pf.particles), observation=obs,
                         tension=tension, action=action)
