# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Estimator types <-> message fields (plain objects stand in for most messages)."""

import math
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from velcro_estimator import conversions
from velcro_estimator.geometry import rpy_matrix
from velcro_estimator.particle_filter import Estimate
from velcro_estimator.strap_model import Action, PHI, THETA
from velcro_estimator.theta_estimator import ThetaFit
from velcro_msgs.msg import ParticleCloud


def particles(seed=0, n=400):
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.normal(0.1, 0.01, n), rng.normal(0.0, 0.02, n),
                         rng.normal(math.pi - 0.05, 0.1, n),   # straddles +-pi
                         rng.normal(1.6, 0.05, n), rng.normal(0.12, 0.005, n)])
    return X


def test_estimate_round_trip_and_covariance():
    X = particles()
    est = Estimate(mean=np.array([0.1, 0.0, math.pi - 0.05, 1.6, 0.12]), std=np.zeros(5),
                   health_index=0.25, ess=300.0, num_particles=len(X), diverged=False,
                   reinitialized=True)
    msg = conversions.fill_estimate(SimpleNamespace(), est, X, seq=7, slack=False)
    assert msg.primitive_seq == 7 and msg.initialized and msg.reinitialized
    assert -math.pi < msg.theta <= math.pi
    back = conversions.estimate_from_msg(msg)
    assert back.seq == 7 and back.health_index == 0.25
    # The theta spread is 0.1 rad even though the particles straddle the +-pi cut.
    assert back.std[THETA] == pytest.approx(0.1, rel=0.1)
    assert back.std[PHI] == pytest.approx(0.05, rel=0.1)
    cov = np.asarray(msg.covariance).reshape(5, 5)
    np.testing.assert_allclose(cov, cov.T)
    assert not msg.theta_fit_valid and back.theta_fit is None


def test_theta_fit_reaches_the_planner():
    # The planner's exploration schedule reads the fit's existence and curvature:
    # the planner node must see the same fit the core loop's planner sees.
    X = particles()
    fit = ThetaFit(theta=3.0, sigma=0.05, model='track', residual=0.0, kappa=-12.5)
    est = Estimate(mean=np.mean(X, axis=0), std=np.zeros(5), health_index=0.0, ess=400.0,
                   num_particles=len(X), diverged=False, reinitialized=False, theta_fit=fit)
    back = conversions.estimate_from_msg(
        conversions.fill_estimate(SimpleNamespace(), est, X, seq=2))
    assert back.theta_fit.theta == 3.0 and back.theta_fit.sigma == 0.05
    assert back.theta_fit.curvature == -12.5


def test_cloud_round_trip():
    X = particles(1, 50)
    msg = conversions.fill_cloud(ParticleCloud(), X, 3)
    assert msg.primitive_seq == 3 and len(msg.hinge_x) == 50
    assert sum(msg.weight) == pytest.approx(1.0)
    back = conversions.particles_from_cloud(deserialize_message(serialize_message(msg),
                                                                ParticleCloud))
    np.testing.assert_array_equal(back[:, [0, 1, 4]], X[:, [0, 1, 4]])
    np.testing.assert_allclose(np.cos(back[:, 2:4]), np.cos(X[:, 2:4]), atol=1e-12)
    assert np.all(np.abs(back[:, 2:4]) <= math.pi)


def test_a_cloud_with_arrays_of_different_lengths_is_refused():
    msg = conversions.fill_cloud(ParticleCloud(), particles(1, 5), 3)
    msg.phi = msg.phi[:4]
    with pytest.raises(ValueError, match='different lengths'):
        conversions.particles_from_cloud(msg)


def test_primitive_round_trip_and_pretension_is_no_action():
    for action in (Action(0.3, 0.01, 0, 0.0), Action(0.0, 0.0, 1, -0.7)):
        msg = conversions.fill_primitive(SimpleNamespace(), action)
        assert conversions.action_from_primitive(msg) == action
    with pytest.raises(ValueError, match='not an action'):
        conversions.action_from_primitive(SimpleNamespace(type=conversions.PRETENSION))


def test_quaternions_match_pinocchio():
    rng = np.random.default_rng(5)
    for rpy in rng.uniform(-math.pi, math.pi, (30, 3)):
        m = rpy_matrix(rpy)
        x, y, z, w = conversions.matrix_to_quaternion(m)
        expected = pin.Quaternion(m)
        ours = np.array([x, y, z, w])
        theirs = np.array([expected.x, expected.y, expected.z, expected.w])
        assert min(np.linalg.norm(ours - theirs), np.linalg.norm(ours + theirs)) < 1e-9
