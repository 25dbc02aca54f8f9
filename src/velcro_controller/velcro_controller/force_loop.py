# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The tautness force loop: executes one motion primitive while keeping the strap taut.

Stepped once per control cycle by ``force_loop_node``
(:meth:`ForceLoop.cycle`).  The commanded tip is the Ruckig nominal
(:mod:`velcro_controller.tip_trajectory`) plus a tension-regulation offset
``o`` along the measured strap direction (away from the hinge).  ``o`` is an
integral-type correction, rate- and magnitude-limited, with a gain scheduled
on the strap stiffness ``k = EA / r`` (the loop bandwidth is
``regulation_bandwidth`` whatever r), so it stays stable from r = 5 to 55 cm
with a few cycles of delay:

    do/dt = clip(bandwidth / k * (T_target - T) + ramp, -rate, rate)
    |o| <= max_offset

plus, in rotations, a second integrator of the same error (zero at
``regulation_ramp`` x bandwidth) that tracks the ramp of the radius error
when rotating about a wrong hinge (a slack spell hands it the rate the
search needed); and, while the strap is slack, a pull-out that starts slow
and speeds up the longer it stays slack (a stiff strap turns a fast search
into an overshoot and a limit cycle).  A short rotation also starts slowly:
its angular acceleration is bounded so that the radius error of a hinge
``rotation_hinge_error`` off stays within the tension margin.

T is the low-passed, tared in-plane tension (``ArmModel.force_in_plane``,
``beta_and_tension``).  During a non-peel (rotation about the *estimated*
hinge) the target keeps the strap taut below the peel force -- a rotation
first waits at its start point until the tension has come down from the
peel force of the previous peel; during a peel the correction only pulls out
(tension rises to the peel force by itself).
The tip goes through the warm-started IK (:mod:`velcro_controller.ik`, tool
orientation held from the pretension's start) and the joint command is
limited in velocity and acceleration; a trajectory's clock waits while that
limited command trails its IK target (a posture near a singularity needs more
than the joint limit for the tip's speed), so the tip keeps to its path.  The
trajectories, the integrators and
the joint limits all advance one control period per cycle: a loop starved of
CPU (cycles coming late) moves slower in wall time, never ahead of its own
regulation.

States: idle (hold), tare (average wrench samples -> bias, unless a driver
service tared; their spread -> the sensor noise, over whose floor the
tautness threshold is raised, so that a slack strap does not read taut on
noise alone, e.g. once its end is off), pretension
(pull along alpha until the tension reaches the target), execute, retension
(after a peel, or a rotation that held the strap taut, ending slack: pull out
along the last strap direction; no tension -> detached if the strap was held
taut during the primitive or ended the one before taut, since the arm held
still in between and only its end coming off slackens it; else slack; and
``released`` when that primitive was a peel that itself held the strap taut,
or found it off from its start after a peel that ended taut: the tension fell
while peeling, the one sign of the strap's end -- a rotation that loses its
strap lost the tension, it did not reach the end),
relieve (after a force-limit stop).  Faults: invalid samples (and wrenches in
a frame the URDF lacks) are dropped and counted; stale input holds and aborts
('stale_input'; a cycle that itself ran late only holds, for a grace of
STALE_GRACE x stale_timeout, since the samples queued meanwhile arrive next);
tension over the limit (the latest sample's, unfiltered) relieves and aborts
('force_limit'); an unreachable path is refused before moving ('unreachable');
IK failure mid-way holds ('ik_failed'); cancel holds ('canceled'); a tare
whose noise floor reaches ``target_tension`` ends the pretension
('sensor_noise').
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Optional, Sequence, Tuple

import numpy as np

from velcro_controller.ik import IKSolver
from velcro_controller.peeling_loop import FORCE_LIMIT
from velcro_controller.tip_trajectory import PathLimits, TipTrajectory
from velcro_estimator.arm_kinematics import (
    ArmModel, beta_and_tension, largest_sigma, MissingJoint, noise_floor)
from velcro_estimator.hinge_track import rotate_planar
from velcro_estimator.params import check_ranges, param
from velcro_estimator.strap_stiffness import elastic_slope, StiffnessTracker

PEELING, NON_PEELING, PRETENSION = 0, 1, 2
#: The reason of a pretension whose tare found the sensor too noisy for target_tension.
SENSOR_NOISE = 'sensor_noise'
#: A late cycle holds instead of aborting on old samples, for at most this many stale_timeouts.
STALE_GRACE = 2.0
#: A peel's tension that falls below this fraction of its peak within the end hold let go.
LET_GO = 0.5
#: Over this fraction of the force limit, a peel's clock goes by the predicted tension.
PREDICT_ABOVE = 0.5
#: A trajectory's clock stops while the joint command trails its IK target by this many
#: cycles at the joint velocity limit (it slows from one cycle on).
JOINT_LAG_STOP = 3.0
IDLE, TARE, PRETENSIONING, EXECUTING, RETENSIONING, RELIEVING = (
    'idle', 'tare', 'pretension', 'execute', 'retension', 'relieve')


@dataclass(frozen=True)
class ForceLoopConfig:
    """The force loop's parameters (SI units; config/force_loop.yaml)."""

    control_rate: float = param(500.0, 'control cycles per second [Hz]', low=50.0, high=2000.0)
    tension_threshold: float = param(0.3, 'tautness threshold of the in-plane tension; the '
                                     'tare raises it over the noise it measures [N]',
                                     low=0.01, high=20.0)
    target_tension: float = param(1.5, 'regulated tension in rotations and pretension: '
                                  "over slack by the loop's tracking error, under the peel "
                                  'force of a shallow peel angle (G*w / 2) [N]', low=0.05,
                                  high=20.0)
    max_tension: float = param(30.0, 'abort above this tension (goal max_force = 0) [N]',
                               low=0.5, high=500.0)
    lowpass_cutoff: float = param(20.0, 'cutoff of the tension low-pass [Hz]', low=0.5,
                                  high=500.0)
    direction_cutoff: float = param(2.0, 'cutoff of the strap-direction low-pass the '
                                    'regulation moves along [Hz]', low=0.05, high=500.0)
    tare_samples: int = param(100, 'wrench samples averaged into the bias and the noise '
                              'estimate', low=1, high=100000)
    tare_service: str = param('', 'std_srvs/Trigger tare service of the driver (e.g. '
                              '/io_and_status_controller/zero_ftsensor); empty: average')
    stale_timeout: float = param(0.05, 'input older than this stops the primitive [s]',
                                 low=0.001, high=5.0)
    path_velocity: float = param(0.25, "tangential tip velocity limit (URScript movel's "
                                 'default) [m/s]', low=1e-4, high=1.0)
    rotation_rate: float = param(0.75, 'angular rate limit of a rotation about the hinge '
                                 '(the tautness loop tracks hinge error x rate; 1.0 failed '
                                 'a corner) [rad/s]', low=0.01, high=10.0)
    rotation_hinge_error: float = param(0.003, 'hinge error whose radius-error acceleration '
                                        'the start of a rotation keeps within the tension '
                                        'margin (slows short, stiff rotations; 0: off) [m]',
                                        low=0.0, high=0.05)
    path_acceleration: float = param(1.2, "tangential tip acceleration limit (URScript movel's "
                                     'default) [m/s^2]', low=1e-3, high=20.0)
    path_jerk: float = param(100.0, 'tangential tip jerk limit (1.2 m/s^2 within 12 ms; at '
                             '20 episodes took 5-11 % longer, no tauter) [m/s^3]', low=1e-2,
                             high=1000.0)
    pretension_speed: float = param(0.002, 'tip speed while pulling until taut [m/s]',
                                    low=1e-4, high=0.2)
    retension_speed: float = param(0.01, 'tip speed of the pull-out that looks for tension '
                                   'after a slack peel; the top speed of the search when '
                                   'slack mid-primitive, which starts slow [m/s]',
                                   low=1e-4, high=0.2)
    pretension_hold: float = param(0.02, 'the pretension ends once the tension has stayed at '
                                   'the target this long (not on one noisy sample) [s]',
                                   low=0.0, high=1.0)
    pretension_travel: float = param(0.1, 'travel limit of a pretension (goal distance 0) [m]',
                                     low=1e-3, high=1.0)
    retension_travel: float = param(0.02, 'travel limit of the pull after a slack peel [m]',
                                    low=0.0, high=0.5)
    strap_ea: float = param(4000.0, 'strap axial stiffness EA for the gain schedule; with '
                            'identify_stiffness only the guess before the first '
                            'measurement [N]', low=1.0, high=1e6)
    identify_stiffness: bool = param(True, "measure the strap's EA where it loads elastically "
                                     '(pretension, the start of a rotation) and use that')
    stiffness_min_span: float = param(0.5, 'least tension change of a window that measures '
                                      'the stiffness [N]', low=0.01, high=50.0)
    regulation_bandwidth: float = param(25.0, 'tension loop bandwidth k * gain [rad/s]',
                                        low=0.1, high=200.0)
    regulation_ramp: float = param(0.4, 'ramp-tracking integrator zero / bandwidth (0: off)',
                                   low=0.0, high=1.0)
    regulation_rate: float = param(0.02, 'largest offset rate [m/s]', low=1e-4, high=0.5)
    regulation_max_offset: float = param(0.03, 'largest |offset| from the nominal tip [m]',
                                         low=1e-4, high=0.3)
    relax_tolerance: float = param(1.0, 'a rotation starts once the tension is within this '
                                   'above the target (after a peel it is at the peel force) '
                                   '[N]', low=0.01, high=20.0)
    relax_rate: float = param(0.01, 'offset rate limit while relaxing: slow enough that the '
                              'lagging tension does not overshoot into slack [m/s]',
                              low=1e-4, high=0.5)
    relax_timeout: float = param(0.5, 'longest wait for that relaxation before rotating '
                                 'anyway [s]', low=0.0, high=10.0)
    force_limit_lag: float = param(0.03, 'sensing and actuation delay of the tension loop, '
                                   'allowed for by a peel nearing the force limit and by the '
                                   'search of a slack strap (both meet a stiff spring) [s]',
                                   low=0.0, high=1.0)
    settle_timeout: float = param(0.5, 'longest wait after the trajectory for the joint '
                                  'command to catch up and the tension to return to its band '
                                  '(then the primitive ends, taut or not) [s]',
                                  low=0.0, high=10.0)
    relief_distance: float = param(0.005, 'move towards the hinge after a force-limit stop [m]',
                                   low=0.0, high=0.05)
    joint_velocity_limit: float = param(1.0, 'joint command velocity limit [rad/s]',
                                        low=0.01, high=3.2)
    joint_acceleration_limit: float = param(10.0, 'joint command acceleration limit '
                                            '[rad/s^2]', low=0.1, high=100.0)
    ik_tolerance: float = param(1e-6, "IK position tolerance (well under the strap's "
                                'stretch) [m]', low=1e-7, high=1e-2)
    ik_angle_tolerance: float = param(1e-3, 'IK orientation tolerance [rad]', low=1e-6,
                                      high=0.1)
    ik_iterations: int = param(10, 'IK iteration cap per control cycle', low=1, high=1000)
    ik_damping: float = param(1e-3, 'IK damping lambda', low=1e-8, high=1.0)
    check_spacing: float = param(0.005, 'spacing of the reachability check of a path [m]',
                                 low=1e-4, high=0.1)

    def __post_init__(self) -> None:
        """Validate the ranges (integers where the default is), then the tension order."""
        check_ranges(self)
        if self.target_tension <= self.tension_threshold:
            raise ValueError('ForceLoopConfig.target_tension must exceed tension_threshold')
        if self.max_tension <= self.target_tension:
            raise ValueError('ForceLoopConfig.max_tension must exceed target_tension')

    @property
    def dt(self) -> float:
        """Return the control period [s]."""
        return 1.0 / self.control_rate


@dataclass(frozen=True)
class Goal:
    """One ExecutePrimitive goal (plane frame, SI units)."""

    type: int  # noqa: A003 (the MotionPrimitive field name)
    alpha: float = 0.0
    distance: float = 0.0
    delta_phi: float = 0.0
    hinge: Tuple[float, float] = (0.0, 0.0)
    max_force: float = 0.0

    def validate(self) -> Optional[str]:
        """Return why the goal is invalid, or None."""
        values = (self.alpha, self.distance, self.delta_phi, self.max_force) + tuple(self.hinge)
        if not all(math.isfinite(v) for v in values):
            return 'goal has NaN/Inf fields'
        if self.type not in (PEELING, NON_PEELING, PRETENSION):
            return f'unknown primitive type {self.type}'
        if self.distance < 0.0 or self.max_force < 0.0:
            return 'distance and max_force must be >= 0'
        if self.type == NON_PEELING and abs(self.delta_phi) > math.pi:
            return 'delta_phi must be within [-pi, pi]'
        return None


@dataclass
class Feedback:
    """Progress of the running primitive."""

    tip: np.ndarray
    tension: float
    progress: float


@dataclass
class Result:
    """Outcome of a primitive (ExecutePrimitive.Result fields, plane frame)."""

    success: bool
    reason: str
    detached: bool = False
    released: bool = False      # detached in a peel that held the strap taut itself
    tip: np.ndarray = field(default_factory=lambda: np.zeros(2))
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    torque: np.ndarray = field(default_factory=lambda: np.zeros(3))
    beta: float = 0.0
    tension: float = 0.0
    taut: bool = False
    max_tension: float = 0.0
    taut_fraction: float = 0.0
    executed: float = 1.0       # fraction of a peel's distance done before a force-limit stop
    cycles: int = 0             # control cycles of the primitive (taut_fraction's denominator)


@dataclass
class CycleOutput:
    """What one cycle produces: a joint command (None: nothing to send), a result when done."""

    q_command: Optional[np.ndarray]
    result: Optional[Result]
    feedback: Optional[Feedback]


@dataclass(frozen=True)
class WrenchSample:
    """A wrench as received: time [s], header frame, force [N] and torque [N m]."""

    stamp: float
    frame: str
    force: Sequence[float]
    torque: Sequence[float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class JointSample:
    """A joint state as received: time [s], names and positions (any order)."""

    stamp: float
    names: Sequence[str]
    positions: Sequence[float]


def joint_step(q: np.ndarray, v: np.ndarray, target: np.ndarray, target_velocity: np.ndarray,
               dt: float, v_max: float, a_max: float) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the next joint command and its velocity, moving ``q`` toward ``target``.

    Within the velocity and acceleration limits, it approaches no faster,
    relative to the target's own velocity, than lets it stop on the target
    decelerating at the limit: with e left and a dt of speed to shed per
    cycle, a dt (sqrt(1/4 + 2 |e| / (a dt^2)) - 1/2).  Without that bound a
    target that jumps (a trajectory's start, an IK step) is overshot by
    v^2 / 2a, 0.05 rad at 1 rad/s and 10 rad/s^2; a target the command keeps up
    with is tracked as before.
    """
    dv = a_max * dt
    target_velocity = np.clip(target_velocity, -v_max, v_max)
    e = target - q
    stop = dv * (np.sqrt(0.25 + 2.0 * np.abs(e) / (dv * dt)) - 0.5)
    step = target_velocity + np.clip(e / dt - target_velocity, -stop, stop)
    step = np.clip(np.clip(step, v - dv, v + dv), -v_max, v_max)
    return q + step * dt, step


def _smoothing(cutoff: float, dt: float) -> float:
    """Return the factor a of a first-order low-pass of ``cutoff`` [Hz] sampled every ``dt``."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)


class ForceLoop:
    """The tautness loop core (one instance per arm; not thread-safe)."""

    def __init__(self, config: ForceLoopConfig, arm: ArmModel) -> None:
        self.config = config
        self.arm = arm
        self.ik = IKSolver(arm, tolerance=config.ik_tolerance,
                           angle_tolerance=config.ik_angle_tolerance,
                           max_iterations=config.ik_iterations, damping=config.ik_damping)
        self.limits = PathLimits(config.path_velocity, config.path_acceleration,
                                 config.path_jerk)
        # First-order low-passes, one sample per control cycle: y += a (x - y).
        self._tension_a = _smoothing(config.lowpass_cutoff, config.dt)
        self._direction_a = _smoothing(config.direction_cutoff, config.dt)
        self.state = IDLE
        self.bias_force = np.zeros(3)
        self.bias_torque = np.zeros(3)
        self.bias_frame = ''
        self.bias_ready = False
        self.noise_std = 0.0                # in-plane sensor noise per axis, measured at the tare
        self.taut_threshold = config.tension_threshold
        self.dropped = {'wrench': 0, 'joint': 0}
        self.tool_rotation: Optional[np.ndarray] = None
        self._q_meas: Optional[np.ndarray] = None
        self._tip_meas: Optional[np.ndarray] = None   # of _q_meas, computed once per sample
        self._q_time = -math.inf
        self._wrench: Optional[WrenchSample] = None
        self._known_frame: Optional[str] = None     # the last wrench frame found in the URDF
        self._wrench_time = -math.inf
        self._force_lp: Optional[np.ndarray] = None
        self._raw_tension = 0.0             # of the latest sample, unfiltered (force limit)
        self._q_cmd: Optional[np.ndarray] = None
        self._q_ik: Optional[np.ndarray] = None
        self._v_cmd = np.zeros(arm.dof)
        self._goal: Optional[Goal] = None
        self._last_cycle = -math.inf
        self._stale_since: Optional[float] = None
        self._ended_taut = False            # the last primitive's result was taut
        self._ended_peeling = False         # ... and it was a peel
        self.stiffness = StiffnessTracker(config.strap_ea)
        self._reset_primitive()

    # ----------------------------------------------------------------- inputs
    def _take_wrench(self, sample: Optional[WrenchSample], now: float) -> None:
        if sample is None:
            return
        force = np.asarray(sample.force, dtype=float)
        torque = np.asarray(sample.torque, dtype=float)
        if force.shape != (3,) or torque.shape != (3,) or not (
                np.all(np.isfinite(force)) and np.all(np.isfinite(torque))):
            self.dropped['wrench'] += 1
            return
        if sample.frame != self._known_frame:
            if not self.arm.knows_frame(sample.frame):
                self.dropped['wrench'] += 1       # it could not be rotated into the plane
                return
            self._known_frame = sample.frame
        self._wrench = WrenchSample(sample.stamp, sample.frame, force, torque)
        self._wrench_time = float(sample.stamp)
        self._new_wrench = True

    def _take_joints(self, sample: Optional[JointSample]) -> None:
        if sample is None:
            return
        try:
            q = self.arm.from_joint_state(sample.names, sample.positions)
        except MissingJoint:
            self.dropped['joint'] += 1
            return
        self._q_meas = q
        self._tip_meas = None
        self._q_time = float(sample.stamp)

    def set_bias(self, force: Sequence[float], torque: Sequence[float], frame: str) -> None:
        """Set the tare bias (zero after a driver's tare service)."""
        self.bias_force = np.asarray(force, dtype=float).copy()
        self.bias_torque = np.asarray(torque, dtype=float).copy()
        self.bias_frame = frame
        self.bias_ready = True
        self._force_lp = None
        self._raw_tension = 0.0

    @property
    def strap_ea(self) -> float:
        """Return the strap's EA in use [N]: the identified one, else the configured."""
        return self.stiffness.ea if self.config.identify_stiffness else self.config.strap_ea

    def _load_elastic(self, direction: np.ndarray) -> None:
        """Add this cycle's tip travel along ``direction`` and raw tension to the window."""
        if self._elastic_dir is None:
            self._elastic_dir = np.asarray(direction, dtype=float).copy()
        self._elastic.append((float(self._measured_tip() @ self._elastic_dir),
                              self._raw_tension))

    def _identify(self, radius: float) -> None:
        """Close the elastic window: its slope at ``radius`` updates the stiffness."""
        window, self._elastic, self._elastic_dir = self._elastic, [], None
        if not window:
            return
        travel, tension = zip(*window)
        span = max(self.config.stiffness_min_span, 4.0 * self.noise_std)
        self.stiffness.add(elastic_slope(travel, tension, span), radius)

    # ------------------------------------------------------------ primitives
    def has_fresh_input(self, now: float) -> bool:
        """Return True when a valid wrench and joint state arrived within stale_timeout."""
        limit = self.config.stale_timeout
        return (self._q_meas is not None and self._wrench is not None
                and now - self._q_time <= limit and now - self._wrench_time <= limit)

    @property
    def busy(self) -> bool:
        """Return True while a primitive runs."""
        return self.state != IDLE

    @property
    def goal(self) -> Optional[Goal]:
        """Return what the running primitive was asked to do (None when idle)."""
        return self._goal if self.busy else None

    def _reset_primitive(self) -> None:
        self._traj: Optional[TipTrajectory] = None
        self._t0 = 0.0
        self._offset = 0.0
        self._ramp = 0.0
        self._direction: Optional[np.ndarray] = None
        self._cycles = 0
        self._taut_cycles = 0
        self._held_taut = False            # taut for a lag ('detached' evidence; see start)
        self._pulled = False               # ... within this primitive ('released' evidence)
        self._peel_tail = False
        self._elastic: list = []               # (travel, tension) of a loading window
        self._elastic_dir: Optional[np.ndarray] = None
        self._executed = 1.0
        self._max_tension = 0.0
        self._travel = 0.0
        self._start_tip = np.zeros(2)
        self._peel_radius = 0.0
        self._done_reason: Optional[str] = None
        self._new_wrench = False
        self._tare_sum = np.zeros(6)
        self._tare_planar = np.zeros((3, 3))     # moments of the in-plane force: 1, f, f f^T
        self._tare_count = 0
        self._tare_bias = True
        self._pending: Optional[Result] = None
        self._relaxing = False
        self._above = 0
        self._hold_peak = 0.0
        self._slack_since: Optional[float] = None
        self._slack_offset = 0.0                  # the offset when the slack spell began
        self._taut_since: Optional[float] = None
        self._last_good_direction: Optional[np.ndarray] = None
        self._bearing: Optional[float] = None     # of the nominal tip about the hinge
        self._hinge = np.zeros(2)
        self._clock = 0.0
        self._q_target: Optional[np.ndarray] = None   # the last IK target commanded toward

    def start(self, goal: Goal, now: float, tare: bool = True) -> Optional[Result]:
        """
        Start ``goal``; return a Result right away when it cannot start.

        ``tare`` (PRETENSION only): average wrench samples into the bias first;
        False when the node tared through a driver service (then call
        :meth:`set_bias` with zeros).
        """
        if self.busy:
            return Result(False, 'busy')
        why = goal.validate()
        if why is not None:
            return Result(False, 'invalid_goal')
        if self._q_meas is None or self._wrench is None:
            return Result(False, 'stale_input')     # nothing ever arrived
        # Old samples are judged by the next cycles (with their grace for a late cycle).
        self._last_cycle = now
        if goal.type != PRETENSION and not self.bias_ready:
            return Result(False, 'invalid_goal')
        self._reset_primitive()
        self._held_taut = self._ended_taut and goal.type != PRETENSION
        # A strap found off from the start, after a peel that ended taut, let go in that
        # peel's tail (the arm still catching up with its command in the dwell).
        self._peel_tail = self._ended_peeling and goal.type != PRETENSION
        self._goal = goal
        q = self._q_meas if self._q_cmd is None else self._q_cmd
        if goal.type == PRETENSION or self.tool_rotation is None:
            self.tool_rotation, _ = self.arm.frame_pose(self._q_meas)
        if goal.type == PRETENSION:
            self.stiffness = StiffnessTracker(self.config.strap_ea)   # perhaps a new strap
        if self._q_cmd is None:
            self._q_cmd = self._q_meas.copy()
            self._v_cmd = np.zeros(self.arm.dof)
        self._q_ik = q.copy()
        tip = self.arm.tip_plane(q)
        self._start_tip = tip
        # k = EA / r of a stuck peel (no hinge given: the stiffest strap).
        self._hinge = np.asarray(goal.hinge, dtype=float)
        radius = float(np.linalg.norm(tip - self._hinge))
        self._peel_radius = radius if 0.01 <= radius <= 2.0 else \
            max(self.arm.geometry.initial_peeled, 0.01)
        try:
            if goal.type == PEELING:
                traj = TipTrajectory.line(tip, goal.alpha, goal.distance, self.limits)
            elif goal.type == NON_PEELING:
                # The radius error of turning about a wrong hinge grows at (hinge
                # error) x (angular rate): bound the rate, not only the tip speed.
                limits = PathLimits(min(self.config.path_velocity,
                                        self.config.rotation_rate * radius),
                                    min(self.config.path_acceleration,
                                        self._rotation_acceleration(radius) * radius),
                                    self.config.path_jerk)
                traj = TipTrajectory.arc(tip, goal.hinge, goal.delta_phi, limits)
            else:
                travel = goal.distance or self.config.pretension_travel
                traj = TipTrajectory.line(tip, goal.alpha, travel, self.limits)
        except ValueError:
            self._goal = None
            return Result(False, 'invalid_goal')
        if not self._path_reachable(traj, q):
            self._goal = None
            return self._result(False, 'unreachable')
        self._traj = traj
        self._t0 = now
        if goal.type == PRETENSION:
            # The tare window also measures the sensor's noise, whoever sets the bias.
            self.state = TARE
            self._tare_bias = tare
            if not tare and not self.bias_ready:
                self.set_bias(np.zeros(3), np.zeros(3), self._wrench.frame)
        else:
            self.state = EXECUTING
            self._relaxing = goal.type == NON_PEELING
        return None

    def _path_reachable(self, traj: TipTrajectory, q: np.ndarray) -> bool:
        margin = self.config.regulation_max_offset
        points = list(traj.samples(self.config.check_spacing))
        if traj.centre is not None:
            # The regulation may move the tip radially by up to the offset limit.
            for p in traj.samples(max(self.config.check_spacing * 4, 0.02)):
                radial = p - traj.centre
                radial /= max(np.linalg.norm(radial), 1e-9)
                points.append(p + margin * radial)
        for xy in points:
            res = self.ik.solve_plane(xy, self.tool_rotation, q, max_iterations=100)
            if not res.success:
                return False
            q = res.q
        return True

    def cancel(self) -> Optional[Result]:
        """Cancel the running primitive: hold and return its result ('canceled')."""
        if not self.busy:
            return None
        return self._finish(False, 'canceled')

    # --------------------------------------------------------------- helpers
    def _tension(self, now: float) -> Tuple[Optional[np.ndarray], float]:
        """Update the low-passed tared in-plane force; return (force (2,), tension)."""
        if self._new_wrench and self._q_meas is not None and self.bias_ready:
            w = self._wrench
            raw = np.asarray(w.force) - self.bias_force
            planar = self.arm.force_in_plane(self._q_meas, w.frame, raw)
            self._raw_tension = float(np.hypot(*planar))
            if self._force_lp is None:
                self._force_lp = planar
            else:
                self._force_lp = self._force_lp + self._tension_a * (planar - self._force_lp)
        self._new_wrench = False
        if self._force_lp is None:
            return None, 0.0
        return self._force_lp, float(np.hypot(*self._force_lp))

    def set_noise(self, std: float) -> None:
        """
        Set the in-plane sensor noise per axis [N] (the tare measures it), and the threshold.

        The low-pass of white noise of sigma per sample has a sigma of
        ``sqrt(a / (2 - a))`` times that (a its smoothing factor); a slack strap
        must not read taut on it (:func:`noise_floor`).
        """
        self.noise_std = float(std)
        a = self._tension_a
        self.taut_threshold = max(self.config.tension_threshold,
                                  noise_floor(self.noise_std * math.sqrt(a / (2.0 - a))))

    def _result(self, success: bool, reason: str, detached: bool = False) -> Result:
        goal = self._goal
        peeling = goal is not None and goal.type == PEELING
        released = detached and ((self._pulled and peeling)
                                 or (not self._pulled and self._peel_tail))
        force, tension = (self._force_lp, float(np.hypot(*self._force_lp))) \
            if self._force_lp is not None else (np.zeros(2), 0.0)
        beta, _ = beta_and_tension(force)
        tip = self._measured_tip()
        torque = np.zeros(3)
        if self._wrench is not None:
            torque = np.asarray(self._wrench.torque) - self.bias_torque
        return Result(success, reason, detached, released, tip,
                      np.array([force[0], force[1], 0.0]),
                      torque, beta, tension, tension > self.taut_threshold,
                      self._max_tension,
                      self._taut_cycles / self._cycles if self._cycles else 0.0,
                      self._executed, self._cycles)

    def _finish(self, success: bool, reason: str, detached: bool = False) -> Result:
        result = self._result(success, reason, detached)
        self._ended_taut = result.taut
        self._ended_peeling = result.taut and self._goal is not None \
            and self._goal.type == PEELING
        self.state = IDLE
        self._goal = None
        self._traj = None
        self._v_cmd = np.zeros(self.arm.dof)
        return result

    def _limit_joints(self, q_target: np.ndarray) -> np.ndarray:
        cfg = self.config
        last = q_target if self._q_target is None else self._q_target
        self._q_target = q_target.copy()
        self._q_cmd, self._v_cmd = joint_step(
            self._q_cmd, self._v_cmd, q_target, (q_target - last) / cfg.dt, cfg.dt,
            cfg.joint_velocity_limit, cfg.joint_acceleration_limit)
        return self._q_cmd.copy()

    def _hold(self) -> Optional[np.ndarray]:
        self._v_cmd = np.zeros(self.arm.dof)
        self._q_target = None
        return None if self._q_cmd is None else self._q_cmd.copy()

    def _command_tip(self, xy: np.ndarray) -> Optional[np.ndarray]:
        res = self.ik.solve_plane(xy, self.tool_rotation, self._q_ik)
        if not res.success:
            return None
        self._q_ik = res.q
        return self._limit_joints(res.q)

    def _out_direction(self, force: Optional[np.ndarray], tension: float,
                       tip: np.ndarray) -> np.ndarray:
        """
        Return the unit vector hinge -> tip: the measured force's, low-passed, when taut.

        The regulation offset (millimetres) moves along this direction, so its
        noise would shake the command; the strap turns slowly, so a low cutoff
        (``direction_cutoff``) costs no tracking.  It starts from the geometry
        (the goal's hinge -> ``tip``, else along alpha) and measurements are only
        ever blended in: a first 'taut' sample may be sensor noise just over the
        threshold, pointing anywhere, and adopting it would throw the tip by the
        whole offset.  In a rotation the direction is first turned with the
        nominal tip ``tip`` about the hinge (the strap turns with it), so it
        neither lags the turn nor freezes while the strap is slack: a slack search
        then pulls along where the strap now is.
        """
        last = self._last_good_direction
        goal = self._goal
        if goal is not None and goal.type == NON_PEELING:
            d = tip - self._hinge
            bearing = math.atan2(d[1], d[0])
            if last is not None and self._bearing is not None:
                last = rotate_planar(last, bearing - self._bearing)
            self._bearing = bearing
        if last is None:
            last = self._geometric_direction(tip)
        if force is not None and tension > self.taut_threshold:
            blended = last + self._direction_a * (-force / tension - last)
            last = blended / max(np.linalg.norm(blended), 1e-12)
        self._last_good_direction = last
        return last

    def _geometric_direction(self, tip: np.ndarray) -> np.ndarray:
        """Return the goal's hinge -> ``tip`` if over a centimetre apart, else alpha's."""
        d = tip - self._hinge
        norm = float(np.linalg.norm(d))
        if self._goal is not None and self._goal.type != PRETENSION and norm >= 0.01:
            return d / norm
        alpha = self._goal.alpha if self._goal is not None else math.pi / 2
        return np.array([math.cos(alpha), math.sin(alpha)])

    # ------------------------------------------------------------------ cycle
    def cycle(self, now: float, wrench: Optional[WrenchSample] = None,
              joints: Optional[JointSample] = None) -> CycleOutput:
        """One control cycle: new samples in (None: none arrived), command and result out."""
        self._take_wrench(wrench, now)
        self._take_joints(joints)
        force, tension = self._tension(now)
        if self.state == IDLE:
            return CycleOutput(self._hold(), None, None)
        cfg = self.config
        late = now - self._last_cycle > cfg.stale_timeout
        self._last_cycle = now
        stale = (now - self._wrench_time > cfg.stale_timeout
                 or now - self._q_time > cfg.stale_timeout)
        if not stale:
            self._stale_since = None
        elif self._stale_since is None:
            self._stale_since = now
        if stale and late and now - self._stale_since <= STALE_GRACE * cfg.stale_timeout:
            # This cycle itself ran late (the process was not scheduled): the samples
            # queued meanwhile arrive next; hold now and judge the inputs then.
            return CycleOutput(self._hold(), None, None)
        if stale:
            return CycleOutput(self._hold(), self._finish(False, 'stale_input'), None)
        if self.state == TARE:
            w = self._wrench
            if wrench is not None and w is not None and w.stamp == wrench.stamp:
                self._tare_sum += np.concatenate([w.force, w.torque])
                planar = np.concatenate([[1.0], self.arm.force_in_plane(self._q_meas, w.frame,
                                                                        w.force)])
                self._tare_planar += np.outer(planar, planar)
                self._tare_count += 1
            if self._tare_count >= cfg.tare_samples:
                if self._tare_bias:
                    mean = self._tare_sum / self._tare_count
                    self.set_bias(mean[:3], mean[3:], w.frame)
                m = self._tare_planar / self._tare_count
                self.set_noise(largest_sigma(m[1:, 1:] - np.outer(m[0, 1:], m[0, 1:])))
                if self.taut_threshold >= cfg.target_tension:
                    # Noise alone would read as taut at the tension the loop regulates.
                    return CycleOutput(self._hold(), self._finish(False, SENSOR_NOISE), None)
                self.state = PRETENSIONING
                self._t0 = now
            return CycleOutput(self._hold(), None, self._feedback(0.0, tension))
        self._cycles += 1
        if tension > self.taut_threshold:
            self._taut_cycles += 1
        self._max_tension = max(self._max_tension, tension)
        limit = self._force_limit()
        if self.state != RELIEVING and self._raw_tension > limit:
            # Unfiltered: the low-pass would hide the last milliseconds of a rise.
            self._pending = Result(False, FORCE_LIMIT)
            # Toward the hinge along the measured force itself (at this tension its
            # direction is exact; the low-passed one lags a turn).
            toward = force / tension
            tip_now = self.arm.tip_plane(self._q_cmd)
            goal = self._goal
            if goal is not None and goal.type == PEELING and self.state == EXECUTING:
                # How far the peel got (the planner treats it as a partial peel).
                along = float(np.dot(tip_now - self._start_tip,
                                     (math.cos(goal.alpha), math.sin(goal.alpha))))
                self._executed = min(max(along / goal.distance, 0.0), 1.0)
            self._traj = TipTrajectory.line(tip_now, math.atan2(toward[1], toward[0]),
                                            cfg.relief_distance, self.limits)
            self._t0 = now
            self._offset = 0.0
            self.state = RELIEVING
        t = now - self._t0
        if self.state == RELIEVING:
            xy, progress = self._traj.at(t)
            q = self._command_tip(xy)
            if q is None or progress >= 1.0:
                return CycleOutput(self._hold() if q is None else q,
                                   self._finish(False, FORCE_LIMIT), None)
            return CycleOutput(q, None, self._feedback(progress, tension))
        if self.state == PRETENSIONING:
            return self._pretension_cycle(now, t, tension)
        if self.state == RETENSIONING:
            return self._retension_cycle(now, t, force, tension)
        return self._execute_cycle(now, t, force, tension)

    def _feedback(self, progress: float, tension: float) -> Feedback:
        tip = self._measured_tip()
        return Feedback(tip, tension, progress)

    def _pretension_cycle(self, now: float, t: float, tension: float) -> CycleOutput:
        cfg = self.config
        if tension > self.taut_threshold:
            # Pulled taut along alpha, nothing peels yet: an elastic loading window, the
            # last unbroken run over the threshold (noise may cross it while still slack).
            self._load_elastic(np.array([math.cos(self._goal.alpha), math.sin(self._goal.alpha)]))
        else:
            self._elastic, self._elastic_dir = [], None
        self._above = self._above + 1 if tension >= cfg.target_tension else 0
        if self._above * cfg.dt >= cfg.pretension_hold:
            self._identify(max(self.arm.geometry.initial_peeled, 0.01))
            return CycleOutput(self._hold(), self._finish(True, ''), None)
        # Slow down as the tension nears the target: the measured tension lags the pull.
        speed = cfg.pretension_speed * min(max(1.0 - tension / cfg.target_tension, 0.1), 1.0)
        self._travel = min(self._travel + speed * cfg.dt, self._traj.length)
        xy = self._traj.point(self._travel)
        q = self._command_tip(xy)
        if q is None:
            return CycleOutput(self._hold(), self._finish(False, 'ik_failed'), None)
        if self._travel >= self._traj.length:
            return CycleOutput(q, self._finish(False, 'not_taut'), None)
        return CycleOutput(q, None, self._feedback(self._travel / self._traj.length, tension))

    def _retension_cycle(self, now: float, t: float, force, tension: float) -> CycleOutput:
        cfg = self.config
        if tension > self.taut_threshold:
            # Stop pulling; taut for a hold, not on the tail of a tension letting go.
            self._above += 1
            done = self._finish(True, '') if self._above * cfg.dt >= cfg.pretension_hold \
                else None
            return CycleOutput(self._hold(), done, None if done else self._feedback(1.0, tension))
        self._above = 0
        self._travel = min(self._travel + cfg.retension_speed * cfg.dt, self._traj.length)
        q = self._command_tip(self._traj.point(self._travel))
        if q is None:
            return CycleOutput(self._hold(), self._finish(False, 'ik_failed'), None)
        if self._travel >= self._traj.length:
            # Off only if it pulled during this peel: a peel that began slack (after a
            # rotation about a wrong hinge) and found no tension is slack, not detached.
            return CycleOutput(q, self._finish(True, '', detached=self._held_taut), None)
        return CycleOutput(q, None, self._feedback(1.0, tension))

    def _execute_cycle(self, now: float, t: float, force, tension: float) -> CycleOutput:
        cfg = self.config
        goal = self._goal
        if self._relaxing:
            # A rotation first lets the tension down from the peel force to the target
            # at the start point, or it would peel as the peel angle changes.
            if self._last_good_direction is not None and tension > self.taut_threshold:
                self._load_elastic(self._last_good_direction)     # unloading: elastic
            if tension <= cfg.target_tension + cfg.relax_tolerance or t > cfg.relax_timeout:
                self._relaxing = False
                self._identify(max(float(np.linalg.norm(self._start_tip - self._hinge)), 0.01))
        if goal.type == PEELING:
            t = self._peel_clock()
        elif self._relaxing:
            t = 0.0                        # the rotation's clock starts after the relaxation
        else:
            t = self._rotation_clock()
        nominal, progress = self._traj.at(t)
        out = self._out_direction(force, tension, nominal)
        # Gain schedule on k = EA / r, r the nominal distance to the hinge.
        if goal.type == NON_PEELING:
            radius = max(float(np.linalg.norm(nominal - self._hinge)), 0.01)
        else:
            radius = max(self.arm.geometry.initial_peeled, 0.01)
        gain = cfg.regulation_bandwidth * radius / self.strap_ea
        error = cfg.target_tension - tension
        if t >= self._traj.duration:
            self._ramp = 0.0          # the rotation stopped: so did the ramp
        elif goal.type == NON_PEELING and not self._relaxing:
            # Second integrator: learns the rate at which the radius error of a
            # rotation about a wrong hinge grows (a ramp), so it is tracked
            # without a steady tension error (type-2 loop).
            zero = cfg.regulation_ramp * cfg.regulation_bandwidth
            self._ramp = min(max(self._ramp + zero * gain * error * cfg.dt,
                                 -cfg.regulation_rate), cfg.regulation_rate)
        rate = gain * error + self._ramp
        if goal.type == PEELING:
            # Peel: only pull out to keep it taut; never push back against the peel force.
            rate = max(rate, 0.0)
        limit = cfg.relax_rate if self._relaxing else cfg.regulation_rate
        rate = min(max(rate, -limit), limit)
        if tension < self.taut_threshold:
            # Slack: nothing pulls back, so the stiffness-scheduled gain is meaningless;
            # search outwards until the strap is taut again.
            self._taut_since = None
            if self._slack_since is None:
                self._slack_since = now
                self._slack_offset = self._offset
            rate = max(rate, self._slack_search_speed(radius, now - self._slack_since))
        else:
            # A slack spell ends once the strap has stayed taut for a lag, not on
            # one noisy sample.
            if self._taut_since is None:
                self._taut_since = now
                self._learn_slack_rate(now, goal)
            if now - self._taut_since >= cfg.force_limit_lag:
                self._slack_since = None
                self._held_taut = self._pulled = True
        self._offset = min(max(self._offset + rate * cfg.dt, -cfg.regulation_max_offset),
                           cfg.regulation_max_offset)
        q = self._command_tip(nominal + self._offset * out)
        if q is None:
            return CycleOutput(self._hold(), self._finish(False, 'ik_failed'), None)
        if progress >= 1.0 and t >= self._traj.duration:
            if goal.type == PEELING and tension <= self.taut_threshold:
                return self._start_retension(q, out, tension)
            # End taut, so the estimator's dwell sees a strap it can measure: a rotation
            # about a wrong hinge may end slack or pulled; the regulation goes on until the
            # tension is back in the band it tracks (a peel: merely taut).
            if goal.type == NON_PEELING:
                # Half-way between the threshold and the target at least: a strap that
                # ends barely taut goes slack in the dwell as the arm catches up.
                margin = 0.5 * (cfg.target_tension - self.taut_threshold)
                in_band = abs(tension - cfg.target_tension) <= margin
            else:
                in_band = tension > self.taut_threshold
            self._above = self._above + 1 if in_band else 0
            self._hold_peak = max(self._hold_peak, tension) if self._above > 1 else tension
            held = self._above * cfg.dt >= cfg.pretension_hold
            if goal.type == PEELING and held and tension < LET_GO * self._hold_peak:
                # The tension of a strap held at rest stays; one that falls by half
                # within the hold is letting go (the end of the strap peeled off).
                return self._start_retension(q, out, tension)
            if (self._settled() and held) or t > self._traj.duration + cfg.settle_timeout:
                if goal.type == NON_PEELING and tension <= self.taut_threshold \
                        and self._held_taut:
                    # Slack after it held the strap: its end may have peeled off in the
                    # turn (the peel angle changes under the relaxing tension).
                    return self._start_retension(q, out, tension)
                return CycleOutput(q, self._finish(True, ''), None)
        return CycleOutput(q, None, self._feedback(progress, tension))

    def _rotation_acceleration(self, radius: float) -> float:
        """
        Return the angular acceleration [rad/s^2] a rotation of ``radius`` may start with.

        About a hinge ``e`` off, the radius error accelerates at ``e dw/dt``; the
        regulation (a type-2 loop of gain K = bandwidth and ramp zero z) tracks
        that with a stretch error of ``e dw/dt / (K z)``, a tension error k times
        that (k = EA / r).  Kept within the margin between the target and the
        tautness threshold, ``dw/dt <= margin K z r / (EA e)``.  At the defaults
        a 10 cm strap starts a rotation at 2.5 rad/s^2 (0.25 m/s^2 at the tip),
        and one over 22 cm is not slowed.
        """
        cfg = self.config
        kz = cfg.regulation_bandwidth ** 2 * cfg.regulation_ramp
        if cfg.rotation_hinge_error <= 0.0 or kz <= 0.0:
            return math.inf
        # The tare keeps the threshold under the target; a floor keeps a threshold
        # raised near it by sensor noise from stalling every rotation.
        margin = max(cfg.target_tension - self.taut_threshold, 0.1 * cfg.target_tension)
        return margin * kz * radius / (self.strap_ea * cfg.rotation_hinge_error)

    def _learn_slack_rate(self, now: float, goal: Goal) -> None:
        """
        Give the ramp integrator the offset rate a rotation's slack search needed.

        Slack, the tension reads zero whatever the radius error, and the search
        (not the ramp) took the offset out until the strap was taut again: the
        mean rate of that spell is the rate at which the radius error grows.  Left
        to the integrator, which learnt it at a slack strap's fixed error, the
        loop lets the strap go slack again (measured on a stiff strap 5 mm off
        its hinge: three spells in one rotation, taut 59 % of the cycles).
        """
        cfg = self.config
        if self._slack_since is None or goal.type != NON_PEELING or self._relaxing \
                or cfg.regulation_ramp <= 0.0:
            return
        spell = now - self._slack_since
        if spell < cfg.force_limit_lag:
            return                  # a flicker of noise, not a spell the search measured
        mean_rate = (self._offset - self._slack_offset) / spell
        self._ramp = min(max(self._ramp, mean_rate), cfg.regulation_rate)

    def _start_retension(self, q: np.ndarray, out: np.ndarray, tension: float) -> CycleOutput:
        """After a peel or rotation that ended slack: pull out along the strap, or 'detached'."""
        cfg = self.config
        if cfg.retension_travel <= 0.0:
            return CycleOutput(q, self._finish(True, '', detached=self._held_taut), None)
        tip = self.arm.tip_plane(self._q_cmd)
        self._traj = TipTrajectory.line(tip, math.atan2(out[1], out[0]),
                                        cfg.retension_travel, self.limits)
        self._travel = 0.0
        self._above = 0
        self.state = RETENSIONING
        return CycleOutput(q, None, self._feedback(1.0, tension))

    def _slack_search_speed(self, radius: float, slack_for: float) -> float:
        """
        Pull-out speed of a strap slack for ``slack_for`` seconds.

        The loop sees the strap taut again ``force_limit_lag`` late, by which time
        the tension has risen by k v lag (k = EA / r): at the retension speed that
        is 8 N on a 10 cm strap, enough to start a limit cycle of slack and
        overshoot.  So the search starts at the speed that overshoots by the
        target tension and grows by that speed every lag it stays slack (a slack
        that lasts was deeper), up to the retension speed.
        """
        cfg = self.config
        if cfg.force_limit_lag <= 0.0:
            return cfg.retension_speed
        start = cfg.target_tension * radius / (self.strap_ea * cfg.force_limit_lag)
        grown = start * (1.0 + slack_for / cfg.force_limit_lag)
        return min(grown, cfg.retension_speed)

    def _peel_clock(self) -> float:
        """
        Advance a peel's trajectory clock no faster than the force limit allows.

        A strap that will not peel turns the pull into a stiff spring of
        k = EA / r (10-40 N/mm), which the whole tip speed stretches
        (:meth:`_limit_feed`); a peeling strap keeps the tension at its peel
        force, far below the limit: full speed.  The tension is the latest
        sample's, unfiltered (the low-pass would add its own lag); over half the
        limit, the predicted one (:meth:`_predicted_tension`), so that a stuck
        strap approaches the limit with the stretch already commanded counted.
        Below half, a peel goes by the measured tension: the prediction assumes a
        stuck strap, and on every peel it would cost 7 % of an episode's time.
        """
        limit = self._force_limit()
        tension = self._raw_tension
        if tension > PREDICT_ABOVE * limit:
            tension = self._predicted_tension()
        _, speed, _ = self._traj.path_state(self._clock)
        self._clock += self._limit_feed(tension, speed) * self._joint_feed() * self.config.dt
        return self._clock

    def _rotation_clock(self) -> float:
        """
        Advance a rotation's clock no faster than the force limit allows.

        About the true hinge a rotation moves the tip across the strap and
        stretches nothing; about a wrong one (centimetres off, after a lost
        track) part of its speed stretches the strap, a stiff spring that can go
        from slack past the limit within the loop's lag.  So the clock is held to
        (limit - predicted tension) / (k lag) of stretching speed, the speed's
        component along the strap (the peel's rule, :meth:`_peel_clock`, with the
        prediction always on: a rotation peels nothing to take the motion up).
        """
        feed = 1.0
        out = self._last_good_direction
        if self.config.force_limit_lag > 0.0 and out is not None:
            u, speed, _ = self._traj.path_state(self._clock)
            ahead = self._traj.point(u + 1e-4) - self._traj.point(u)   # 0.1 mm on
            norm = float(np.linalg.norm(ahead))
            stretching = speed * float(np.dot(ahead, out)) / norm if norm > 0.0 else 0.0
            if stretching > 1e-9:
                feed = self._limit_feed(self._predicted_tension(), stretching)
        self._clock += feed * self._joint_feed() * self.config.dt
        return self._clock

    def _joint_feed(self) -> float:
        """
        Return the clock rate (0-1) at which the joint command keeps up with the IK.

        The trajectories are planned at the tip; near a singular posture (the
        tool axis lying in the strap plane, a stretched wrist) the same tip speed
        needs joint rates over ``joint_velocity_limit``, the limited command falls
        behind the path and the tip leaves it (a rotation about the hinge cuts
        the corner and the strap goes slack).  So the clock slows as the command
        trails its IK target by over one cycle at the limit, and stops at
        ``JOINT_LAG_STOP`` cycles: the path is followed, only later.
        """
        if self._q_cmd is None or self._q_target is None:
            return 1.0
        step = self.config.joint_velocity_limit * self.config.dt
        behind = float(np.max(np.abs(self._q_target - self._q_cmd))) / step
        return min(max((JOINT_LAG_STOP - behind) / (JOINT_LAG_STOP - 1.0), 0.0), 1.0)

    def _limit_feed(self, tension: float, speed: float) -> float:
        """
        Return the clock rate (0.02-1) at which ``speed`` [m/s] of stretch keeps the limit.

        A strap that takes the stretch up as a spring of k = EA / r rises at k v,
        seen ``force_limit_lag`` late: v may be at most (limit - tension) / (k lag).
        """
        cfg = self.config
        if cfg.force_limit_lag <= 0.0 or speed <= 1e-9:
            return 1.0
        stiffness = self.strap_ea / self._peel_radius
        allowed = max(self._force_limit() - tension, 0.0) / (stiffness * cfg.force_limit_lag)
        return min(max(allowed / speed, 0.02), 1.0)

    def _force_limit(self) -> float:
        """Return the running goal's max_force, or the configured limit when it gives none."""
        goal = self._goal
        return goal.max_force if goal is not None and goal.max_force > 0.0 \
            else self.config.max_tension

    def _predicted_tension(self) -> float:
        """
        Return the tension once the motion already commanded has arrived, the strap stuck.

        The latest sample's tension, unfiltered, plus what the joint states still
        lag behind the commands (transport, the arm's tracking): the tip owes
        ``tip(q_command) - tip(q_measured)``, and its part along the strap
        stretches a strap that does not peel by that much more, at k = EA / r.
        Only the clocks use it (peels over half the limit, rotations): stopping
        on it would stop peels that peel (in the ROS graph, one at 3.7 N).
        """
        tension = self._raw_tension
        out = self._last_good_direction
        if out is None or self._q_cmd is None or self._q_meas is None:
            return tension
        owed = self.arm.tip_plane(self._q_cmd) - self._measured_tip()
        stretch = max(float(np.dot(owed, out)), 0.0)
        return tension + self.strap_ea / self._peel_radius * stretch

    def _measured_tip(self) -> np.ndarray:
        """Return the tip of the latest joint state (zeros before one), once per sample."""
        if self._q_meas is None:
            return np.zeros(2)
        if self._tip_meas is None:
            self._tip_meas = self.arm.tip_plane(self._q_meas)
        return self._tip_meas.copy()

    def _settled(self) -> bool:
        """Return True when the joint command has caught up with the IK solution."""
        return bool(np.max(np.abs(self._q_ik - self._q_cmd)) < 1e-5)
