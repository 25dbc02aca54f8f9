# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The force loop core against a small elastic strap and a perfect (delayed) arm.

The strap lies on a flat surface along +x from the origin (theta = 0); the
peeled part of length r hangs from the hinge (r, 0); its tension is
EA / r * stretch, and it peels (r grows) while the tension exceeds the Kendall
peel force Gw / (1 + cos psi), psi = phi - theta.  The arm follows the joint
command exactly, ``delay`` cycles late; the wrench is the strap force in tool0
plus a constant bias.
"""

from collections import deque
import math

import numpy as np
import pytest

from velcro_controller.force_loop import (
    ForceLoop, ForceLoopConfig, Goal, joint_step, JointSample, NON_PEELING, PEELING,
    PRETENSION, WrenchSample)
from velcro_controller.ik import seed_configuration
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig

EA = 400.0          # a soft strap (the loop's hardest case for peeling); see the stiff test
GW = 4.0
BIAS = np.array([0.3, -0.2, 1.5])


class Strap:
    """Elastic strap peeled off a flat surface (the test's ground truth)."""

    def __init__(self, r: float = 0.1, ea: float = EA) -> None:
        self.r = r
        self.ea = ea

    @property
    def hinge(self) -> np.ndarray:
        return np.array([self.r, 0.0])

    def tension_at(self, tip, r) -> float:
        return self.ea / r * max(0.0, float(np.hypot(tip[0] - r, tip[1])) - r)

    def peel_force(self, tip, r) -> float:
        psi = math.atan2(tip[1], tip[0] - r)
        return GW / (1.0 + math.cos(psi))

    def update(self, tip) -> float:
        if self.tension_at(tip, self.r) > self.peel_force(tip, self.r):
            lo, hi = self.r, self.r + 0.2
            for _ in range(50):
                mid = 0.5 * (lo + hi)
                if self.tension_at(tip, mid) > self.peel_force(tip, mid):
                    lo = mid
                else:
                    hi = mid
            self.r = hi
        return self.tension_at(tip, self.r)


class Rig:
    """
    The loop, the strap and a perfect arm with ``delay`` cycles of latency.

    ``period``: wall time between cycles in control periods (> 1: a starved loop).
    """

    def __init__(self, slack=0.002, delay=2, config=None, r=0.1, lag=0.0, ea=EA, period=1.0,
                 noise=0.0):
        self.lag = lag          # s: first-order lag of the joints after the delay
        self.period = period
        self.noise = noise      # N: white noise per force axis (seeded)
        self.rng = np.random.default_rng(5)
        self.arm = ArmModel(GeometryConfig())
        self.config = config or ForceLoopConfig(strap_ea=ea)
        self.loop = ForceLoop(self.config, self.arm)
        self.strap = Strap(r, ea)
        tip = np.array([r, r - slack])
        self.q = seed_configuration(self.arm, tip)
        self.queue = deque([self.q.copy()] * delay)
        self.t = 0.0
        self.commands = []
        self.tensions = []

    def wrench(self):
        tip = self.arm.tip_plane(self.q)
        tension = self.strap.update(tip)
        self.tensions.append(tension)
        d = self.strap.hinge - tip
        f_plane = tension * d / max(np.linalg.norm(d), 1e-12)
        rotation, _ = self.arm.frame_pose(self.q)
        return (rotation.T @ self.arm.plane.vector_to_base(f_plane) + BIAS
                + self.rng.normal(0.0, self.noise, 3))

    def step(self, wrench=True, joints=True, bad=None):
        self.t += self.config.dt * self.period
        w = WrenchSample(self.t, 'tool0', self.wrench()) if wrench else None
        j = JointSample(self.t, self.arm.geometry.joints, self.q) if joints else None
        if bad == 'wrench':
            w = WrenchSample(self.t, 'tool0', [math.nan, 0.0, 0.0])
        elif bad == 'frame':
            w = WrenchSample(self.t, 'ft_sensor_link', self.wrench())     # not in the URDF
        out = self.loop.cycle(self.t, w, j)
        if out.q_command is not None:
            assert np.all(np.isfinite(out.q_command))
            self.commands.append(out.q_command.copy())
            self.queue.append(out.q_command.copy())
            target = self.queue.popleft()
            blend = 1.0 if self.lag <= 0.0 else \
                1.0 - math.exp(-self.config.dt * self.period / self.lag)
            self.q = self.q + blend * (target - self.q)
        return out

    def run(self, goal, tare=True, max_cycles=20000, **kw):
        # A first sample so the loop has fresh input.
        self.step()
        assert self.loop.start(goal, self.t, tare=tare) is None
        return self.finish(max_cycles, **kw)

    def finish(self, max_cycles=20000, **kw):
        # Step the running primitive to its result.
        for _ in range(max_cycles):
            out = self.step(**kw)
            if out.result is not None:
                return out.result
        raise AssertionError('primitive did not finish')


def _pretension(rig):
    result = rig.run(Goal(PRETENSION, alpha=math.pi / 2))
    assert result.success, result.reason
    # The mean of tare_samples noisy samples: within 4 standard errors.
    tol = 1e-9 + 4.0 * rig.noise / math.sqrt(rig.config.tare_samples)
    np.testing.assert_allclose(rig.loop.bias_force, BIAS, atol=tol)
    return result


def test_pretension_tares_and_pulls_until_taut():
    rig = Rig(slack=0.003)
    result = _pretension(rig)
    assert result.tension >= rig.config.target_tension and result.taut
    assert rig.strap.r - 0.1 < 1e-4            # no peel
    assert abs(result.beta - (-math.pi / 2)) < 0.05


@pytest.mark.parametrize('delay', [1, 3])
@pytest.mark.parametrize('offset', [(0.01, 0.0), (0.0, -0.01), (-0.007, 0.007)])
def test_rotation_about_a_wrong_hinge_stays_taut_without_peeling(delay, offset):
    rig = Rig(delay=delay)
    _pretension(rig)
    r0 = rig.strap.r
    hinge = rig.strap.hinge + np.asarray(offset)
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(-45.0), hinge=tuple(hinge)))
    assert result.success, result.reason
    assert result.taut_fraction >= 0.99
    assert rig.strap.r - r0 <= 0.002
    assert result.max_tension < 0.8 * GW / 2.0 + 1.0
    phi = math.atan2(result.tip[1] - rig.strap.hinge[1], result.tip[0] - rig.strap.hinge[0])
    assert abs(math.degrees(phi) - 45.0) < 6.0   # the 1 cm hinge error turns phi too


@pytest.mark.parametrize('period', [2.0, 3.0])
def test_a_starved_loop_rotates_slower_and_stays_taut(period):
    """
    Cycles that come 2-3 periods apart (a loaded CPU) slow the rotation down with them.

    The rotation's trajectory runs on the loop's clock like its regulation, so
    it cannot outrun the regulation it relies on.
    """
    rig = Rig(period=period, lag=0.01)
    _pretension(rig)
    r0 = rig.strap.r
    hinge = rig.strap.hinge + np.array([0.01, 0.0])
    start = rig.t
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(-45.0), hinge=tuple(hinge)))
    assert result.success, result.reason
    assert result.taut_fraction >= 0.99
    assert rig.strap.r - r0 <= 0.002
    # At least period x the time at full rate (45 deg at rotation_rate).
    assert rig.t - start >= period * math.radians(45.0) / rig.config.rotation_rate


@pytest.mark.parametrize('offset', [(0.01, 0.0), (0.0, -0.01)])
def test_a_starved_loop_keeps_a_stiff_strap_as_taut_as_at_full_rate(offset):
    """
    Starvation costs a stiff strap (EA 4000 N, 40 N/mm) almost no tautness in a rotation.

    The rig is deterministic. Its arm lags 10 ms in wall time, and the hinge is 1 cm off.
    Cycles 2 periods apart lose less than 2 points of the taut fraction at full rate
    (1.2 points at most here). A trajectory on wall time lost 3.8-4.5.
    """
    fractions = []
    for period in (1.0, 2.0):
        rig = Rig(config=ForceLoopConfig(strap_ea=4000.0), ea=4000.0, lag=0.01, period=period)
        _pretension(rig)
        hinge = rig.strap.hinge + np.asarray(offset)
        result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(-30.0), hinge=tuple(hinge)))
        assert result.success, result.reason
        fractions.append(result.taut_fraction)
    full, starved = fractions
    assert starved >= full - 0.02, fractions


@pytest.mark.parametrize('slowing', [True, False])
@pytest.mark.parametrize('offset, dphi_deg', [((0.03, 0.0), -45.0), ((-0.03, 0.0), 45.0)])
def test_a_rotation_about_a_far_hinge_slows_down_before_the_force_limit(slowing, offset,
                                                                        dphi_deg):
    """
    A rotation about a hinge 3 cm off stretches a stiff, stuck strap (40 N/mm).

    Its clock is held to the stretching speed the 10 N limit allows: measured
    peak 8.2 N; without it (force_limit_lag 0) the strap reached 19-32 N
    before the loop, 22 ms behind its arm, could stop.
    """
    # rotation_hinge_error 0: the rotation starts at full acceleration either way.
    config = ForceLoopConfig(strap_ea=4000.0, force_limit_lag=0.03 if slowing else 0.0,
                             rotation_hinge_error=0.0)
    rig = Rig(delay=6, lag=0.01, ea=4000.0, config=config)
    _pretension(rig)
    rig.strap.peel_force = lambda tip, r: 1000.0          # stuck: nothing peels
    n0 = len(rig.tensions)
    hinge = rig.strap.hinge + np.asarray(offset)
    rig.run(Goal(NON_PEELING, delta_phi=math.radians(dphi_deg), hinge=tuple(hinge),
                 max_force=10.0))
    peak = max(rig.tensions[n0:])
    if slowing:
        assert peak < 10.3, peak
    else:
        assert peak > 15.0, peak


@pytest.mark.parametrize('stiff_r', [0.05, 0.55])
def test_regulation_is_stable_over_the_stiffness_range(stiff_r):
    # k = EA / r from 8000 N/m (r = 5 cm) to 730 N/m (r = 55 cm), 3 cycles delay.
    rig = Rig(delay=3, r=stiff_r, slack=0.001)
    _pretension(rig)
    hinge = rig.strap.hinge + np.array([0.0, 0.005])
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(-20.0), hinge=tuple(hinge)))
    assert result.success and result.taut_fraction >= 0.99
    tail = np.asarray(rig.tensions[-100:])
    assert np.all(tail < 2.5) and np.std(tail) < 0.4


@pytest.mark.parametrize('dphi_deg', [-45.0, 30.0])
def test_rotation_after_a_peel_relaxes_first_and_does_not_peel(dphi_deg):
    """After a peel the tension is at the peel force; turning at that tension would peel."""
    rig = Rig(delay=3, lag=0.01)
    _pretension(rig)
    assert rig.run(Goal(PEELING, alpha=math.radians(45.0), distance=0.01)).success
    assert rig.tensions[-1] > 0.8 * GW
    r0 = rig.strap.r
    hinge = rig.strap.hinge + np.array([0.007, -0.007])
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(dphi_deg), hinge=tuple(hinge)))
    assert result.success, result.reason
    assert rig.strap.r - r0 <= 0.002
    assert result.taut_fraction >= 0.99


@pytest.mark.parametrize('offset', [(0.0, 0.0), (0.01, 0.0), (0.0, -0.01), (-0.007, 0.007)])
def test_stiff_strap_rotation_never_peels(offset):
    """
    The default, stiff strap (EA = 4 kN: 0.1 mm of stretch is 4 N at r = 10 cm).

    About the true hinge it stays taut; about a hinge 1 cm off it never peels,
    but it is not kept taut throughout (measured 0.77-0.97 of the cycles,
    depending on the direction of the error; 0.28-0.97 before the slow start
    and the learnt slack rate below): a known limit of regulating a stiff strap
    by position.
    """
    rig = Rig(delay=3, lag=0.01, ea=4000.0)
    _pretension(rig)
    r0 = rig.strap.r
    hinge = rig.strap.hinge + np.asarray(offset)
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(-45.0), hinge=tuple(hinge)))
    assert result.success
    assert rig.strap.r - r0 <= 0.002
    if offset == (0.0, 0.0):
        assert result.taut_fraction >= 0.99


def _slack_spells(tensions, threshold):
    taut = np.asarray(tensions) > threshold
    return int(np.sum(taut[:-1] & ~taut[1:]))


@pytest.mark.parametrize('dphi_deg', [30.0, -30.0])
@pytest.mark.parametrize('error, taut', [(0.003, 0.9), (-0.003, 0.9), (0.005, 0.8), (-0.005, 0.8)])
def test_a_short_stiff_strap_turns_taut_about_a_hinge_millimetres_off(error, taut, dphi_deg):
    """
    The first rotation of an episode: r = 10 cm (40 N/mm), the hinge off across the strap.

    Its error is the direction error of the beta it came from (1 deg is 1.7 mm at
    10 cm; the ROS graph's first rotations measured 2.3 and 3.4 mm).  With the start
    slowed for ``rotation_hinge_error`` (3 mm) and the learnt slack rate, noise-free:
    0.92-1.00 of the cycles taut at 3 mm, 0.85-0.92 at 5 mm; before them, for the
    sign of the error that turns the tip toward the hinge first, 0.79 and 0.58.
    """
    rig = Rig(delay=3, lag=0.01, ea=4000.0)
    _pretension(rig)
    r0 = rig.strap.r
    hinge = rig.strap.hinge + np.array([error, 0.0])
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(dphi_deg), hinge=tuple(hinge)))
    assert result.success, result.reason
    assert result.taut_fraction >= taut
    assert rig.strap.r - r0 <= 0.001


def test_only_short_rotations_start_slower():
    """The slow start scales with k = EA / r: at r = 30 cm a rotation is not slowed."""
    durations = {}
    for r in (0.1, 0.3):
        for error in (0.0, 0.003):
            rig = Rig(config=ForceLoopConfig(strap_ea=4000.0, rotation_hinge_error=error),
                      ea=4000.0, r=r)
            _pretension(rig)
            start = rig.t
            rig.run(Goal(NON_PEELING, delta_phi=math.radians(30.0), hinge=tuple(rig.strap.hinge)))
            durations[r, error] = rig.t - start
    assert durations[0.1, 0.003] > durations[0.1, 0.0] + 0.1
    assert durations[0.3, 0.003] == pytest.approx(durations[0.3, 0.0], abs=0.01)


def test_a_slack_spell_teaches_the_ramp_the_rate_the_hinge_error_grows_at():
    """
    Slack, the tension reads zero: the ramp integrator cannot learn the radius error's rate.

    The slack search's mean rate over the spell is that rate; given to the ramp, the
    strap stays taut after the first spell.  Measured (full acceleration, hinge 5 mm
    off, 30 deg): one spell and 0.81 of the cycles taut; without it, three spells, 0.59.
    """
    config = ForceLoopConfig(strap_ea=4000.0, rotation_hinge_error=0.0)
    rig = Rig(delay=3, lag=0.01, ea=4000.0, config=config)
    _pretension(rig)
    n0 = len(rig.tensions)
    hinge = rig.strap.hinge + np.array([0.005, 0.0])
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(30.0), hinge=tuple(hinge)))
    assert result.success, result.reason
    assert _slack_spells(rig.tensions[n0:], config.tension_threshold) == 1
    assert result.taut_fraction >= 0.75


def test_a_slack_stiff_strap_is_taken_up_without_a_limit_cycle():
    """
    Slack mid-rotation on the stiff strap, 6 cycles of delay and a 10 ms arm lag.

    A pull-out at the full retension speed lands k v lag = 8 N of tension before
    the loop sees the strap taut, and the loop's back-off then slackens it again
    (measured before the slow-start search: taut in 77 % of the cycles after the
    first contact).
    """
    rig = Rig(delay=6, lag=0.01, ea=4000.0, slack=0.001)
    _pretension(rig)
    rig.strap.r += 0.0005                    # the strap goes 0.5 mm slack
    r0, n0 = rig.strap.r, len(rig.tensions)
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(-10.0),
                          hinge=tuple(rig.strap.hinge)))
    assert result.success, result.reason
    tensions = np.asarray(rig.tensions[n0:])
    taut = np.flatnonzero(tensions > rig.config.tension_threshold)
    assert taut.size and taut[0] * rig.config.dt < 0.25       # taken up within 0.25 s
    assert np.mean(tensions[taut[0]:] > rig.config.tension_threshold) >= 0.99
    assert rig.strap.r - r0 <= 0.001


def test_peel_advances_and_stays_taut():
    rig = Rig()
    _pretension(rig)
    result = rig.run(Goal(PEELING, alpha=math.radians(45.0), distance=0.01))
    assert result.success and not result.detached
    assert rig.strap.r > 0.1 + 0.003
    assert result.taut


def test_joint_commands_respect_velocity_and_acceleration_limits():
    rig = Rig()
    _pretension(rig)
    rig.commands.clear()
    rig.run(Goal(NON_PEELING, delta_phi=math.radians(-60.0), hinge=tuple(rig.strap.hinge)))
    q = np.asarray(rig.commands)
    dt = rig.config.dt
    v = np.diff(q, axis=0) / dt
    a = np.diff(v, axis=0) / dt
    assert np.max(np.abs(v)) <= rig.config.joint_velocity_limit + 1e-9
    assert np.max(np.abs(a)) <= rig.config.joint_acceleration_limit + 1e-6


@pytest.mark.parametrize('jump', [0.1, -0.02, 0.001])
def test_a_jumping_joint_target_is_approached_without_overshoot(jump):
    """
    A target that jumps by ``jump`` rad is reached within the limits, never passed.

    The plain velocity and acceleration clip overshot these jumps by 0.048,
    0.018 and 0.00044 rad (v^2 / 2a).  The bound stops exactly on a lattice of
    whole cycles; off it the acceleration clip may leave up to a dt^2 (4e-5 rad,
    20 um at half a metre), the tolerance.
    """
    dt, v_max, a_max = 0.002, 1.0, 10.0
    q, v = np.zeros(2), np.zeros(2)
    target = np.array([jump, 0.0])
    positions, velocities = [], []
    for _ in range(500):
        q, v = joint_step(q, v, target, np.zeros(2), dt, v_max, a_max)
        positions.append(q[0])
        velocities.append(v[0])
    positions, velocities = np.asarray(positions), np.asarray(velocities)
    assert np.max(np.sign(jump) * (positions - jump)) <= a_max * dt ** 2
    assert abs(positions[-1] - jump) <= 1e-9 and q[1] == 0.0
    assert np.max(np.abs(velocities)) <= v_max + 1e-12
    accelerations = np.diff(np.concatenate([[0.0], velocities])) / dt
    assert np.max(np.abs(accelerations)) <= a_max + 1e-6


def test_a_moving_joint_target_the_command_keeps_up_with_is_tracked_exactly():
    dt = 0.002
    velocity = np.array([0.4, -0.3])
    q, v = np.zeros(2), velocity.copy()
    for k in range(1, 200):
        target = velocity * k * dt
        q, v = joint_step(q, v, target, velocity, dt, 1.0, 10.0)
        np.testing.assert_allclose(q, target, rtol=0.0, atol=1e-12)


def test_stale_wrench_holds_and_aborts():
    rig = Rig()
    _pretension(rig)
    rig.step()
    assert rig.loop.start(Goal(NON_PEELING, delta_phi=-0.5, hinge=(0.1, 0.0)), rig.t) is None
    for _ in range(10):
        rig.step()
    held = rig.commands[-1].copy()
    result = None
    for k in range(40):
        out = rig.step(wrench=False)
        if out.result is not None:
            result = out.result
            break
    assert result is not None and result.reason == 'stale_input' and not result.success
    assert (k + 1) * rig.config.dt > rig.config.stale_timeout - 2 * rig.config.dt
    # Holding: no further motion is commanded.
    before = rig.commands[-1].copy()
    for _ in range(5):
        rig.step(wrench=False)
    np.testing.assert_allclose(rig.commands[-1], before, atol=0.0)
    assert np.max(np.abs(before - held)) < 0.05


def test_missing_joint_state_is_stale():
    rig = Rig()
    _pretension(rig)
    rig.step()
    assert rig.loop.start(Goal(NON_PEELING, delta_phi=-0.5, hinge=(0.1, 0.0)), rig.t) is None
    for _ in range(40):
        out = rig.step(joints=False)
        if out.result is not None:
            break
    assert out.result.reason == 'stale_input'


def test_force_limit_relieves_and_aborts():
    config = ForceLoopConfig(max_tension=2.0, strap_ea=EA)
    rig = Rig(config=config)
    _pretension(rig)
    # A peel at psi = 90 deg needs 4 N, over the 2 N limit.
    result = rig.run(Goal(PEELING, alpha=math.radians(90.0), distance=0.02))
    assert not result.success and result.reason == 'force_limit'
    assert 1.9 < max(rig.tensions) < 2.1     # stopped at the limit
    assert rig.tensions[-1] < 2.0            # relieved towards the hinge
    # It stopped within the 1 N of stretch to the limit (0.25 mm at 4 N/mm) and the
    # loop's lag: a few per cent of the 2 cm, which the planner predicts as a partial peel.
    assert 0.0 < result.executed * 0.02 < 0.002


@pytest.mark.parametrize('delay, arm_lag', [(2, 0.0), (6, 0.01)])
@pytest.mark.parametrize('lag', [0.03, 0.0])
def test_a_stuck_peel_slows_down_before_the_force_limit(delay, arm_lag, lag):
    # The stiff strap (4 kN at r = 0.1 m: 40 N/mm) with its peel force raised to
    # 40 N over a 10 N limit, so nothing peels: the pull is a stiff spring. Near the
    # limit the peel's clock counts the stretch already commanded, so the peak stays
    # within 3 % of the limit with a transport delay and a lagging arm (on the
    # low-passed tension it reached 28 % over). At full speed (lag 0: no slowing)
    # the latency overshoots.
    config = ForceLoopConfig(max_tension=10.0, strap_ea=4000.0, force_limit_lag=lag)
    rig = Rig(config=config, ea=4000.0, delay=delay, lag=arm_lag)
    rig.strap.peel_force = lambda tip, r: 40.0
    _pretension(rig)
    result = rig.run(Goal(PEELING, alpha=math.radians(90.0), distance=0.02,
                          hinge=tuple(rig.strap.hinge)))
    assert not result.success and result.reason == 'force_limit'
    peak = max(rig.tensions) / config.max_tension
    if lag > 0.0:
        assert 0.95 < peak < 1.03
    else:
        assert peak > 1.2


def test_goal_max_force_overrides_the_limit():
    rig = Rig()
    _pretension(rig)
    result = rig.run(Goal(PEELING, alpha=math.radians(90.0), distance=0.02, max_force=2.5))
    assert result.reason == 'force_limit'


@pytest.mark.parametrize('bad', ['wrench', 'frame'])
def test_an_invalid_wrench_is_dropped_and_counted(bad):
    # NaN, or in a frame the URDF lacks (it cannot be rotated into the plane): the loop
    # goes on with the good samples between, and stops on stale input without them.
    rig = Rig()
    _pretension(rig)
    rig.step()
    assert rig.loop.start(Goal(NON_PEELING, delta_phi=-0.3, hinge=(0.1, 0.0)), rig.t) is None
    for k in range(2000):
        out = rig.step(bad=bad if k % 5 == 0 else None)
        if out.result is not None:
            break
    assert out.result.success, out.result.reason
    assert rig.loop.dropped['wrench'] > 10
    assert rig.loop.start(Goal(PEELING, alpha=1.5, distance=0.01), rig.t) is None
    for _ in range(100):
        out = rig.step(bad=bad)
        if out.result is not None:
            break
    assert not out.result.success and out.result.reason == 'stale_input'
    bad_joints = JointSample(rig.t, rig.arm.geometry.joints[:-1], rig.q[:-1])
    rig.loop.cycle(rig.t, None, bad_joints)
    assert rig.loop.dropped['joint'] == 1


def test_unreachable_primitive_commands_nothing():
    rig = Rig()
    _pretension(rig)
    rig.step()
    count = len(rig.commands)
    held = rig.commands[-1].copy()
    result = rig.loop.start(Goal(PEELING, alpha=0.0, distance=2.0), rig.t)
    assert result is not None and result.reason == 'unreachable' and not rig.loop.busy
    for _ in range(5):
        rig.step()
    assert len(rig.commands) == count + 5
    for q in rig.commands[count:]:
        np.testing.assert_allclose(q, held, atol=0.0)


def test_cancel_holds():
    rig = Rig()
    _pretension(rig)
    rig.step()
    assert rig.loop.start(Goal(NON_PEELING, delta_phi=-0.5, hinge=(0.1, 0.0)), rig.t) is None
    for _ in range(50):
        rig.step()
    result = rig.loop.cancel()
    assert result.reason == 'canceled' and not rig.loop.busy
    held = rig.commands[-1].copy()
    rig.step()
    np.testing.assert_allclose(rig.commands[-1], held, atol=0.0)


def test_a_strap_that_comes_off_during_a_peel_is_detached():
    rig = Rig()
    _pretension(rig)
    rig.step()
    assert rig.loop.start(Goal(PEELING, alpha=math.radians(90.0), distance=0.01), rig.t) is None
    for _ in range(25):                  # 50 ms of pulling on the attached strap
        assert rig.step().result is None
    rig.strap.r = 10.0                   # the strap came off: nothing pulls any more
    result = rig.finish()
    assert result.success and result.detached and not result.taut
    assert result.released               # while the peel held it: the end's evidence


def test_a_strap_that_lets_go_as_the_peel_stops_is_detached():
    # The strap's end peels off as the motion stops: the low-passed tension then decays
    # through the tautness threshold during the end hold and must not pass for a taut
    # strap (the episode would go on slack and fail).
    rig = Rig()
    _pretension(rig)
    rig.step()
    assert rig.loop.start(Goal(PEELING, alpha=math.radians(90.0), distance=0.01), rig.t) is None
    out = rig.step()
    while out.result is None and out.feedback.progress < 1.0:
        out = rig.step()
    for _ in range(6):                       # into the end hold
        out = rig.step()
    assert out.result is None and rig.tensions[-1] > 2.0     # held at the peel force
    rig.strap.r = 10.0
    for _ in range(20000):
        if out.result is not None:
            break
        out = rig.step()
    assert out.result.success and out.result.detached and out.result.released


def test_a_strap_that_comes_off_during_a_rotation_is_detached():
    # The strap's last centimetre can peel in a rotation (the tension relaxing from the
    # peel force while the peel angle turns): a rotation that ends slack after it held
    # the strap taut pulls out once, and with nothing found the strap is off.
    rig = Rig()
    _pretension(rig)
    rig.step()
    goal = Goal(NON_PEELING, delta_phi=math.radians(30.0), hinge=tuple(rig.strap.hinge))
    assert rig.loop.start(goal, rig.t) is None
    for _ in range(100):                 # 0.2 s of the rotation on the attached strap
        assert rig.step().result is None
    rig.strap.r = 10.0
    result = rig.finish()
    assert result.success and result.detached and not result.taut
    assert not result.released           # lost in a rotation: no evidence of the end


def test_a_slack_search_in_a_rotation_pulls_along_the_turning_strap():
    # A strap that goes slack as a rotation starts (here: 10 cm of slack, more than the
    # search reaches) is searched for along where it now is: the last measured
    # direction turned with the tip about the hinge. The tip then stays on the ray
    # at the commanded angle; a direction frozen at the start pulls 60 deg off it.
    rig = Rig()
    _pretension(rig)
    hinge = rig.strap.hinge
    rig.step()
    start = rig.arm.tip_plane(rig.q) - hinge
    goal = Goal(NON_PEELING, delta_phi=math.radians(60.0), hinge=tuple(hinge))
    assert rig.loop.start(goal, rig.t) is None
    for _ in range(50):                  # taut at the start: the direction is measured
        assert rig.step().result is None
    rig.strap.tension_at = lambda tip, r: EA / r * max(
        0.0, float(np.hypot(tip[0] - r, tip[1])) - r - 0.1)
    result = rig.finish()
    end = result.tip[:2] - hinge
    turned = math.atan2(end[1], end[0]) - math.atan2(start[1], start[0])
    assert abs(math.degrees(turned) - 60.0) < 1.0
    assert np.linalg.norm(end) > np.linalg.norm(start) + 0.02      # it searched outwards


def test_a_peel_that_begins_slack_and_finds_no_tension_is_not_detached():
    # A rotation about a wrong hinge can leave the tip centimetres inside the strap's
    # reach: a 1 cm peel and the 2 cm pull-out after it then find no tension, yet the
    # strap is on.  With no pull felt during the peel, nor at the end of the primitive
    # before it (here: none since the tare), that is a slack outcome.
    rig = Rig()
    rig.step()
    rig.loop.set_bias(BIAS, np.zeros(3), 'tool0')
    tip = rig.arm.tip_plane(rig.q)
    rig.strap.r = rig.strap.r + 0.04     # 4 cm of slack, still attached
    result = rig.run(Goal(PEELING, alpha=math.radians(90.0), distance=0.01))
    assert result.success and not result.detached and not result.taut
    assert not result.released
    assert np.hypot(*(rig.arm.tip_plane(rig.q) - tip)) > 0.02   # it did search


@pytest.mark.parametrize('before', [PEELING, NON_PEELING])
@pytest.mark.parametrize('first', [PEELING, NON_PEELING])
def test_a_strap_that_comes_off_between_two_primitives_is_detached(before, first):
    # The last millimetres peel off after a peel ended taut (the arm still catching up
    # with its command), so the next primitive finds no tension from its first cycle: the
    # arm held still in between, so that is the strap's end, not slack, and it came off
    # in that peel's tail (released).  After a rotation (held below the peel force)
    # nothing peeled it off: it slipped, or the hinge was wrong -- detached, no evidence.
    rig = Rig()
    _pretension(rig)
    peel = Goal(PEELING, alpha=math.radians(90.0), distance=0.01)
    turn = Goal(NON_PEELING, delta_phi=math.radians(-10.0), hinge=tuple(rig.strap.hinge))
    assert rig.run(peel if before == PEELING else turn).taut
    rig.strap.r = 10.0
    result = rig.run(peel if first == PEELING else turn)
    assert result.success and result.detached and not result.taut
    assert result.released == (before == PEELING)


def test_invalid_config_and_goal():
    with pytest.raises(ValueError, match='control_rate'):
        ForceLoopConfig(control_rate=0.0)
    with pytest.raises(ValueError, match='target_tension'):
        ForceLoopConfig(target_tension=0.2, tension_threshold=0.3)
    assert Goal(NON_PEELING, delta_phi=math.nan).validate() is not None


def test_yaml_equals_dataclass_defaults():
    pytest.importorskip('yaml')
    from pathlib import Path

    from velcro_estimator import params
    path = Path(__file__).resolve().parents[1] / 'config' / 'force_loop.yaml'
    assert params.load(ForceLoopConfig, str(path), ['velcro_force_loop']) == ForceLoopConfig()
    values = params.read_params_file(str(path), ['velcro_force_loop'])
    assert set(values) == set(params.to_params(ForceLoopConfig()))


def test_a_late_cycle_holds_instead_of_aborting_then_goes_on():
    """A cycle that ran late (the process was descheduled) judges the inputs next cycle."""
    rig = Rig()
    _pretension(rig)
    rig.step()
    assert rig.loop.start(Goal(NON_PEELING, delta_phi=-0.3, hinge=(0.1, 0.0)), rig.t) is None
    for _ in range(20):
        rig.step()
    held = rig.commands[-1].copy()
    rig.t += 0.08                                  # 80 ms without any cycle or sample
    out = rig.step(wrench=False, joints=False)     # late, samples old: hold, no verdict
    assert out.result is None
    np.testing.assert_allclose(out.q_command, held, atol=0.0)
    out = rig.step()                               # the queued samples arrive: go on
    assert out.result is None and rig.loop.busy
    rig.t += 0.08
    rig.step(wrench=False, joints=False)
    for _ in range(60):                            # but a sensor that stays silent aborts
        out = rig.step(wrench=False)
        if out.result is not None:
            break
    assert out.result is not None and out.result.reason == 'stale_input'


def test_a_noise_spike_on_a_slack_strap_does_not_throw_the_tip():
    # Slack in a rotation, the low-passed noise of a real sensor can cross the tautness
    # threshold pointing anywhere. The regulation direction starts from the geometry and
    # only blends measurements in, so the tip keeps to the arc: adopting the spike's
    # direction would swing the slack search's offset (millimetres) sideways at once.
    rig = Rig()
    _pretension(rig)
    hinge = rig.strap.hinge
    rig.strap.tension_at = lambda tip, r: EA / r * max(           # 5 mm of slack
        0.0, float(np.hypot(tip[0] - r, tip[1])) - r - 0.005)
    for _ in range(50):                  # idle: the low-passed tension decays to zero
        rig.step()
    goal = Goal(NON_PEELING, delta_phi=math.radians(30.0), hinge=tuple(hinge))
    assert rig.loop.start(goal, rig.t) is None
    for _ in range(150):                 # 0.3 s slack: the search has grown an offset
        assert rig.step().result is None
    rotation, _ = rig.arm.frame_pose(rig.q)
    spike = rotation.T @ rig.arm.plane.vector_to_base(np.array([1.0, 1.0])) * 1.2 + BIAS
    rig.t += rig.config.dt
    rig.loop.cycle(rig.t, WrenchSample(rig.t, 'tool0', spike),
                   JointSample(rig.t, rig.arm.geometry.joints, rig.q))
    bearing, radius = [], []
    for _ in range(100):
        out = rig.step()
        d = rig.arm.tip_plane(out.q_command) - hinge
        bearing.append(math.degrees(math.atan2(d[1], d[0])))
        radius.append(float(np.linalg.norm(d)))
    # The commanded tip turns steadily about the hinge and keeps searching outwards
    # (adopting the spike: it swings back by 3 deg and 13 mm towards the hinge).
    assert min(np.diff(bearing)) > -0.05
    assert min(radius) > radius[0] - 0.001


@pytest.mark.parametrize('noise', [0.2, 0.5, 1.0])
def test_the_tare_measures_the_sensor_noise_and_raises_the_threshold_over_it(noise):
    # The tare's in-plane spread is the noise per axis (within 20 %: 100 samples, the
    # larger of two axes); the threshold stays the configured one at a realistic 0.2 N
    # (this draw measures 0.204 N: a floor of 0.29 N) and rises over the low-pass's noise
    # floor above it.
    rig = Rig(slack=0.003, noise=noise)
    result = _pretension(rig)
    assert result.taut
    assert abs(rig.loop.noise_std - noise) < 0.2 * noise
    assert (rig.loop.taut_threshold == rig.config.tension_threshold) == (noise <= 0.2)
    assert rig.loop.taut_threshold < rig.config.target_tension


def test_a_driver_tare_measures_the_noise_too():
    rig = Rig(slack=0.003, noise=0.5)
    rig.step()
    rig.loop.set_bias(BIAS, np.zeros(3), 'tool0')          # as after zero_ftsensor
    assert rig.loop.start(Goal(PRETENSION, alpha=math.pi / 2), rig.t, tare=False) is None
    result = rig.finish()
    assert result.success and result.taut
    np.testing.assert_array_equal(rig.loop.bias_force, BIAS)
    assert abs(rig.loop.noise_std - 0.5) < 0.1


def test_a_sensor_too_noisy_for_the_target_tension_stops_at_the_tare():
    # 1.5 N of noise per axis: the low-pass's floor (4 x 0.35 x 1.5 = 2.1 N) is over
    # the 1.5 N target, so the loop could not tell taut from slack.
    rig = Rig(slack=0.003, noise=1.5)
    start = rig.arm.tip_plane(rig.q)
    result = rig.run(Goal(PRETENSION, alpha=math.pi / 2))
    assert not result.success and result.reason == 'sensor_noise'
    assert np.linalg.norm(rig.arm.tip_plane(rig.q) - start) < 1e-9


@pytest.mark.parametrize('when', ['peel', 'rotation'])
def test_a_strap_that_comes_off_under_sensor_noise_is_detached(when):
    # 0.5 N per axis (a noisy F/T sensor): with the configured 0.3 N threshold the
    # low-passed noise of a strap that came off reads taut a quarter of the time and
    # the primitive ended 'taut' on it, so the episode went on pulling at nothing.
    rig = Rig(noise=0.5)
    _pretension(rig)
    rig.step()
    goal = (Goal(PEELING, alpha=math.radians(90.0), distance=0.01) if when == 'peel' else
            Goal(NON_PEELING, delta_phi=math.radians(20.0), hinge=tuple(rig.strap.hinge)))
    assert rig.loop.start(goal, rig.t) is None
    out = rig.step()
    while out.feedback is None or out.feedback.progress < 0.5:     # half-way, attached
        assert out.result is None
        out = rig.step()
    rig.strap.r = 10.0                   # the strap came off: nothing pulls any more
    result = rig.finish()
    assert result.success and result.detached and not result.taut
    assert result.released == (when == 'peel')


def test_a_taut_strap_under_sensor_noise_ends_its_rotation_taut():
    rig = Rig(noise=0.5)
    _pretension(rig)
    r0 = rig.strap.r
    goal = Goal(NON_PEELING, delta_phi=math.radians(-30.0), hinge=tuple(rig.strap.hinge))
    result = rig.run(goal)
    assert result.success and result.taut and not result.detached
    assert rig.strap.r - r0 < 0.002                 # peeled <= 2 mm
    assert min(rig.tensions[-200:]) > 0.0           # never slack in the last 0.4 s


@pytest.mark.parametrize('ea, guess', [(400.0, 4000.0), (4000.0, 400.0), (4000.0, 40000.0)])
def test_the_strap_stiffness_is_identified_from_a_guess_ten_times_off(ea, guess):
    # The configured strap_ea is a guess: after the pretension and a few peel-rotation
    # pairs (each rotation's start lets the tension down elastically), the loop runs on
    # the EA it measured, within 15 % of the strap's, with 0.2 N of sensor noise (seed 5).
    rig = Rig(ea=ea, config=ForceLoopConfig(strap_ea=guess), noise=0.2)
    _pretension(rig)
    for _ in range(4):
        rig.run(Goal(PEELING, alpha=math.radians(45.0), distance=0.005))
        rig.run(Goal(NON_PEELING, delta_phi=math.radians(5.0), hinge=tuple(rig.strap.hinge)))
    assert rig.loop.stiffness.identified
    assert rig.loop.strap_ea == pytest.approx(ea, rel=0.15)
    assert max(rig.tensions) < rig.config.max_tension
    # Switched off, the guess stays.
    rig = Rig(ea=ea, config=ForceLoopConfig(strap_ea=guess, identify_stiffness=False))
    _pretension(rig)
    assert rig.loop.strap_ea == guess


def test_a_rotation_the_joints_cannot_follow_is_slowed_not_distorted():
    # At 0.08 rad/s the wrist cannot turn the tip about the hinge at the tip-space limits:
    # a joint command limited behind its IK target cuts the arc, and the strap went slack
    # in 94 % of the cycles (16 N peaks at 0.15 rad/s).  The trajectory's clock waits for
    # the joints instead: the same arc, later, taut.
    rig = Rig(ea=4000.0, config=ForceLoopConfig(strap_ea=4000.0, joint_velocity_limit=0.08))
    _pretension(rig)
    count = len(rig.tensions)
    result = rig.run(Goal(NON_PEELING, delta_phi=math.radians(40.0),
                          hinge=tuple(rig.strap.hinge)))
    tensions = np.array(rig.tensions[count:])
    assert result.success and result.taut_fraction >= 0.95
    assert tensions.max() < 5.0
    end = result.tip[:2] - rig.strap.hinge
    assert math.degrees(math.atan2(end[1], end[0])) == pytest.approx(90.0 + 40.0, abs=1.0)
