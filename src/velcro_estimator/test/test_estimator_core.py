# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The estimator node's core: dwell averaging through real FK, filter steps, bad input."""

import math

import numpy as np
import pytest

from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.estimator_core import (
    DwellTimeout, EstimatorCore, EstimatorNodeConfig, INITIALIZE, REINITIALIZE, UPDATE)
from velcro_estimator.geometry import GeometryConfig
from velcro_estimator.particle_filter import FilterConfig, ParticleFilter
from velcro_estimator.strap_model import Action, HX, HY, PHI, R

Q0 = np.array([0.2, -1.3, 1.6, -1.9, -1.57, 0.3])
PHI_TRUE = math.radians(100.0)
R_TRUE = 0.1
BIAS = np.array([0.3, -0.2, 0.4])


@pytest.fixture(scope='module')
def arm():
    return ArmModel(GeometryConfig(tool_offset=(0.0, 0.0, 0.05)))


def tool_force(arm, tension: float, beta: float) -> np.ndarray:
    """Return the tool-frame force of an in-plane pull of ``tension`` along ``beta``, plus bias."""
    rotation, _ = arm.frame_pose(Q0)
    base = arm.plane.vector_to_base(tension * np.array([math.cos(beta), math.sin(beta)]))
    return rotation.T @ base + BIAS


def make_core(arm, **kwargs):
    kwargs.setdefault('strap_ea', 0.0)          # an inextensible strap unless a test says
    config = EstimatorNodeConfig(dwell_duration=0.05, dwell_min_samples=5, **kwargs)
    pf = ParticleFilter(FilterConfig(num_particles=500), np.random.default_rng(1))
    core = EstimatorCore(arm, pf, config)
    core.on_bias('tool0', BIAS)
    assert core.on_joint_state(list(GeometryConfig().joints), list(Q0))
    return core


def feed(core, arm, t0, tension=3.0, samples=40, noise=0.2, seed=0):
    rng = np.random.default_rng(seed)
    beta = PHI_TRUE + math.pi
    for k in range(samples):
        force = tool_force(arm, tension, beta) + noise * rng.standard_normal(3)
        core.on_wrench(t0 + 0.002 * k, 'tool0', force)
    return t0 + 0.002 * samples


def test_initialize_from_an_averaged_dwell(arm):
    core = make_core(arm)
    core.request(0.0, 1, INITIALIZE, None)
    assert core.poll(0.01) is None                 # dwell not over yet
    t = feed(core, arm, 0.0)
    done = core.poll(t)
    assert done is not None and done.seq == 1 and done.observation.taut
    # 40 samples of 0.2 N noise at 3 N: the averaged direction is within 1 deg.
    assert math.degrees(abs(done.observation.beta - (PHI_TRUE - math.pi))) < 1.0
    np.testing.assert_allclose(done.observation.tip, arm.tip_plane(Q0), atol=1e-12)
    assert abs(done.estimate.mean[PHI] - PHI_TRUE) < math.radians(3.0)
    assert done.estimate.mean[R] == pytest.approx(R_TRUE, abs=0.05)


def test_update_runs_the_requested_step_and_slack_skips_f1(arm):
    core = make_core(arm)
    core.request(0.0, 1, INITIALIZE, None)
    core.poll(feed(core, arm, 0.0))
    core.request(1.0, 2, UPDATE, Action(0.0, 0.0, 1, 0.0), ('F1', 'F2'))
    done = core.poll(feed(core, arm, 1.0, tension=0.1))   # slack: below 0.3 N
    assert done.seq == 2 and not done.observation.taut


def test_a_peel_reports_the_tension_its_path_reached(arm):
    # Between the steps, a peel's path rises to a 12 N plateau; the dwell relaxes to 3 N.
    # The observation carries the path's 90th percentile (the plateau, noise 0.2 N).
    core = make_core(arm)
    core.request(0.0, 1, INITIALIZE, None)
    core.poll(feed(core, arm, 0.0))
    t = feed(core, arm, 0.5, tension=1.0, samples=20, seed=1)
    t = feed(core, arm, t, tension=12.0, samples=200, seed=2)
    core.request(t, 2, UPDATE, Action(0.5, 0.01, 0, 0.0), ('F1',))
    done = core.poll(feed(core, arm, t))
    assert done.observation.peel_tension == pytest.approx(12.0, abs=0.5)
    # A rotation carries none.
    t = feed(core, arm, t + 1.0, tension=12.0, samples=200, seed=3)
    core.request(t, 3, UPDATE, Action(0.0, 0.0, 1, 0.0), ('F1',))
    assert core.poll(feed(core, arm, t)).observation.peel_tension is None


def test_invalid_samples_are_dropped_and_counted(arm):
    core = make_core(arm)
    assert not core.on_wrench(0.0, 'tool0', (math.nan, 0.0, 0.0))
    assert not core.on_wrench(0.0, 'tool0', (math.inf, 0.0, 0.0))
    names = list(GeometryConfig().joints)
    assert not core.on_joint_state(names[:-1], list(Q0[:-1]))
    assert not core.on_joint_state(names, [math.nan] + list(Q0[1:]))
    assert core.dropped == {'wrench': 2, 'joint_state': 2}
    np.testing.assert_array_equal(core.q, Q0)      # the last good joint state is kept


def test_only_dwell_samples_and_the_paths_rate_are_wanted(arm):
    """The node decodes a joint state only for a wanted wrench sample (the rest are many)."""
    from velcro_estimator.estimator_core import PATH_RATE
    core = make_core(arm)
    assert core.wants_sample(0.0)                 # a taut path sample is due
    core.on_wrench(0.0, 'tool0', tool_force(arm, 2.0, PHI_TRUE + math.pi))
    assert not core.wants_sample(0.5 / PATH_RATE)  # the path keeps PATH_RATE a second
    assert core.wants_sample(1.0 / PATH_RATE)
    core.request(0.001, 1, INITIALIZE, None)
    assert not core.wants_sample(0.0005)          # before the step's start: the path's
    assert core.wants_sample(0.001)               # the dwell takes every sample
    off = make_core(arm, rotation_path_fit=False)
    assert not off.wants_sample(0.0)              # no path fit: dwells only


def test_a_dwell_stamped_before_its_request_counts_the_samples_since(arm):
    """
    The request says when the primitive ended; it arrives 30 ms later (the action's result).

    The dwell's 50 ms run from the end: it completes 20 ms after the request
    arrives, and it averages the samples kept since the end (at the path's rate,
    here at 4 N) with those after the arrival (2 N), never the primitive's (10 N).
    """
    core = make_core(arm)
    core.request(0.0, 1, INITIALIZE, None)
    core.poll(feed(core, arm, 0.0))
    end = feed(core, arm, 1.0, tension=10.0, samples=50, noise=0.0)   # the primitive
    arrival = feed(core, arm, end, tension=4.0, samples=15, noise=0.0)
    core.request(end, 2, UPDATE, Action(0.0, 0.0, 1, 0.0), ('F1',))
    assert core.poll(arrival) is None
    done = core.poll(feed(core, arm, arrival, tension=2.0, samples=12, noise=0.0))
    assert done is not None and done.seq == 2
    assert 2.2 < done.tension < 4.0


def test_a_dwell_without_samples_times_out(arm):
    core = make_core(arm)
    core.request(0.0, 1, INITIALIZE, None)
    with pytest.raises(DwellTimeout, match='0 valid wrench samples'):
        core.poll(3.0)
    assert core.pending is None


def test_update_before_initialize_is_refused(arm):
    core = make_core(arm)
    with pytest.raises(ValueError, match='not initialized'):
        core.request(0.0, 1, UPDATE, Action(0.0, 0.0, 1, 0.1), ('F1',))
    with pytest.raises(ValueError, match='unknown filter update'):
        core.request(0.0, 1, INITIALIZE, None, ('F9',))


def test_the_identified_ea_replaces_the_guess_in_the_mapping(arm):
    # strap_ea 3000 N configured, the force loop measured 300 N: the tips are mapped
    # with 300 N, as in the test above; an EA of 0 (inextensible) ignores it.
    core = make_core(arm, strap_ea=3000.0)
    assert core.on_strap_ea(300.0) and core.strap_ea == 300.0
    assert not core.on_strap_ea(math.nan) and not core.on_strap_ea(-1.0)
    core.request(0.0, 1, INITIALIZE, None)
    first = core.poll(feed(core, arm, 0.0, tension=1.5))
    raw = arm.tip_plane(Q0)
    toward = np.array([math.cos(first.observation.beta), math.sin(first.observation.beta)])
    expected = raw + core.pf.config.prior_r_mean * first.tension / (300.0 + first.tension) \
        * toward
    np.testing.assert_allclose(first.observation.tip, expected, atol=1e-12)
    assert not make_core(arm).on_strap_ea(300.0)
    assert not make_core(arm, strap_ea=3000.0, use_identified_ea=False).on_strap_ea(300.0)


def test_a_tension_found_again_reinitializes_about_the_last_estimate(arm):
    core = make_core(arm)
    with pytest.raises(ValueError, match='not initialized'):
        core.request(0.0, 1, REINITIALIZE, None)
    core.request(0.0, 1, INITIALIZE, None)
    first = core.poll(feed(core, arm, 0.0)).estimate
    core.request(1.0, 2, REINITIALIZE, None)
    done = core.poll(feed(core, arm, 1.0))
    assert done.seq == 2 and done.estimate.reinitialized
    # The same tip and beta: the hinge stays where the last estimate had it.
    hinge = np.array([done.estimate.mean[HX], done.estimate.mean[HY]])
    assert np.hypot(*(hinge - first.hinge)) < 0.01
    assert abs(done.estimate.mean[PHI] - PHI_TRUE) < math.radians(3.0)


def test_the_taut_path_between_steps_measures_a_rotation(arm):
    """A rotation about a wrong centre: the node's path fit gives the angle turned."""
    core = make_core(arm)
    names = list(GeometryConfig().joints)
    core.request(0.0, 1, INITIALIZE, None)
    core.poll(feed(core, arm, 0.0))
    # Turn the wrist joint: the tip runs on a circle about the joint axis' trace in
    # the plane, which plays the hinge here; the wrench keeps pointing at it.
    t, taut_before = 1.0, core.pf.last_tip
    assert taut_before is not None
    for k in range(200):
        q = Q0.copy()
        q[0] += math.radians(-20.0) * k / 199
        core.on_joint_state(names, list(q))
        core.on_wrench(t, 'tool0', tool_force(arm, 2.0, PHI_TRUE + math.pi))
        t += 0.006
    core.request(t, 2, UPDATE, Action(0.0, 0.0, 1, math.radians(-25.0)), ('F1', 'F2'))
    done = core.poll(feed(core, arm, t))
    assert np.linalg.norm(done.observation.tip - taut_before) > 0.05
    # The angle turned about the circle's centre (-20 deg), not the commanded -25 deg.
    assert done.observation.executed_dphi == pytest.approx(math.radians(-20.0), abs=1e-3)
    off = make_core(arm, rotation_path_fit=False)
    off.request(0.0, 1, INITIALIZE, None)
    off.poll(feed(off, arm, 0.0))
    off.on_wrench(0.5, 'tool0', tool_force(arm, 2.0, PHI_TRUE + math.pi))
    off.request(1.0, 2, UPDATE, Action(0.0, 0.0, 1, math.radians(-25.0)), ('F1', 'F2'))
    assert off.poll(feed(off, arm, 1.0)).observation.executed_dphi is None


def test_an_elastic_strap_is_mapped_onto_the_inextensible_one(arm):
    """Tips come onto the strap of eqs. (3) and (6); a peel is predicted with their move."""
    ea = 300.0
    core = make_core(arm, strap_ea=ea)
    core.request(0.0, 1, INITIALIZE, None)
    first = core.poll(feed(core, arm, 0.0, tension=1.5))
    # Before the first estimate the hinge is prior_r_mean along beta: 1.5 N / 300 N of it.
    raw = arm.tip_plane(Q0)
    toward = np.array([math.cos(first.observation.beta), math.sin(first.observation.beta)])
    expected = raw + core.pf.config.prior_r_mean * first.tension / (ea + first.tension) * toward
    np.testing.assert_allclose(first.observation.tip, expected, atol=1e-12)
    # A peel that ends at the peel force: the base joint turns, the tip moves 2 cm.
    names = list(GeometryConfig().joints)
    q = Q0.copy()
    q[0] += math.radians(2.0)
    core.on_joint_state(names, list(q))
    hinge = core.pf.estimate().hinge
    before = core.pf.last_tip
    commanded = Action(0.3, 0.01, 0, 0.0)
    core.request(1.0, 2, UPDATE, commanded, ('F1',))
    done = core.poll(feed(core, arm, 1.0, tension=4.5))
    raw = arm.tip_plane(q)
    tip = hinge + (raw - hinge) * ea / (ea + done.tension)
    np.testing.assert_allclose(done.observation.tip, tip, atol=1e-12)
    assert np.linalg.norm(raw - tip) > 1e-3         # r * T / EA: millimetres here
    move = tip - before
    assert done.action.d == pytest.approx(float(np.hypot(*move)), abs=1e-12)
    assert done.action.alpha == pytest.approx(math.atan2(move[1], move[0]), abs=1e-12)
    assert abs(done.action.d - commanded.d) > 5e-3
    np.testing.assert_allclose(core.pf.last_tip, tip, atol=1e-15)
    # The paper's inextensible strap (EA = 0): the commanded action and the FK tip.
    plain = make_core(arm)
    plain.request(0.0, 1, INITIALIZE, None)
    plain.poll(feed(plain, arm, 0.0, tension=1.5))
    plain.on_joint_state(names, list(q))
    plain.request(1.0, 2, UPDATE, commanded, ('F1',))
    done = plain.poll(feed(plain, arm, 1.0, tension=4.5))
    assert done.action == commanded
    np.testing.assert_allclose(done.observation.tip, raw, atol=1e-12)


@pytest.mark.parametrize('tension', [0.8, 3.0])
def test_a_dwell_reports_the_standard_error_of_its_beta(arm, tension):
    core = make_core(arm)
    core.request(0.0, 1, INITIALIZE, None)
    done = core.poll(feed(core, arm, 0.0, tension=tension, samples=400, seed=4))
    # 0.2 N per axis (the in-plane part of it), 400 samples: 0.01 N / tension [rad],
    # within 20 % (the sample std of 400 draws, and the plane's tilt in the tool frame).
    expected = 0.2 / math.sqrt(400) / tension
    assert done.observation.beta_std == pytest.approx(expected, rel=0.2)


def test_a_slack_dwell_does_not_read_taut_on_sensor_noise(arm):
    # 1 N per axis, 40 samples: the mean of a slack strap's noise is 0.16 N per axis and
    # crosses the 0.3 N threshold in one dwell of six; the dwell's own spread sets the
    # floor it must clear (4 standard errors). A taut 1.5 N strap still reads taut.
    read_taut = {0.0: 0, 1.5: 0}
    for seed in range(20):
        for tension in read_taut:
            core = make_core(arm)
            core.request(0.0, 1, INITIALIZE, None)
            core.poll(feed(core, arm, 0.0))
            core.request(1.0, 2, UPDATE, Action(0.0, 0.0, 1, 0.0), ('F1', 'F2'))
            done = core.poll(feed(core, arm, 1.0, tension=tension, noise=1.0, seed=seed))
            read_taut[tension] += done.observation.taut
    assert read_taut == {0.0: 0, 1.5: 20}
