# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Core estimator types <-> velcro_msgs fields (the one conversion module of this package).

The functions fill or read message objects passed in by the nodes (duck-typed:
this module imports no message package), so they are tested without ROS.
Angles are wrapped with :func:`velcro_estimator.strap_model.wrap_angle`.
"""

from __future__ import annotations

from array import array
import math
from types import SimpleNamespace

import numpy as np

from velcro_estimator.particle_filter import circular_mean
from velcro_estimator.strap_model import Action, HX, HY, PHI, R, THETA, wrap_angle
from velcro_estimator.theta_estimator import ThetaFit, TRACK

STATE_FIELDS = ('hinge_x', 'hinge_y', 'theta', 'phi', 'peeled_length')
PEELING, NON_PEELING, PRETENSION = 0, 1, 2   # MotionPrimitive.type


def action_from_primitive(primitive) -> Action:
    """Return the action of eq. (2) of a ``MotionPrimitive`` (PEELING or NON_PEELING)."""
    if primitive.type == PEELING:
        return Action(float(primitive.alpha), float(primitive.distance), 0, 0.0)
    if primitive.type == NON_PEELING:
        return Action(0.0, 0.0, 1, float(primitive.delta_phi))
    raise ValueError(f'primitive type {primitive.type} is not an action of eq. (2)')


def fill_primitive(msg, action: Action):
    """Fill a ``MotionPrimitive`` from an action of eq. (2)."""
    msg.type = PEELING if int(action.s) == 0 else NON_PEELING
    msg.alpha = float(action.alpha)
    msg.distance = float(action.d)
    msg.delta_phi = float(action.dphi)
    return msg


def particle_covariance(particles: np.ndarray) -> np.ndarray:
    """Return the 5x5 covariance of equal-weight particles (angles about their circular mean)."""
    X = np.array(particles, dtype=float)
    for col in (THETA, PHI):
        X[:, col] = wrap_angle(X[:, col] - circular_mean(X[:, col]))
    return np.atleast_2d(np.cov(X, rowvar=False, bias=True))


def fill_estimate(msg, estimate, particles: np.ndarray, seq: int, slack: bool = False):
    """Fill a ``PeelingEstimate`` from a filter :class:`Estimate` and its particles."""
    mean = np.asarray(estimate.mean, dtype=float)
    msg.primitive_seq = int(seq)
    msg.hinge_x, msg.hinge_y = float(mean[HX]), float(mean[HY])
    msg.theta, msg.phi = wrap_angle(float(mean[THETA])), wrap_angle(float(mean[PHI]))
    msg.peeled_length = float(mean[R])
    msg.covariance = [float(v) for v in particle_covariance(particles).reshape(-1)]
    msg.health_index = float(estimate.health_index)
    msg.effective_sample_size = float(estimate.ess)
    msg.particle_count = int(estimate.num_particles)
    msg.diverged = bool(estimate.diverged)
    msg.reinitialized = bool(estimate.reinitialized)
    msg.slack = bool(slack)
    msg.initialized = True
    fit = estimate.theta_fit
    msg.theta_fit_valid = fit is not None
    msg.theta_fit = wrap_angle(float(fit.theta)) if fit is not None else 0.0
    msg.theta_fit_std = float(fit.sigma) if fit is not None else 0.0
    msg.surface_curvature = float(fit.curvature) if fit is not None else 0.0
    return msg


def estimate_from_msg(msg) -> SimpleNamespace:
    """Return what the planners read from an estimate (mean, std, z, flags, theta fit)."""
    mean = np.array([getattr(msg, name) for name in STATE_FIELDS], dtype=float)
    cov = np.asarray(msg.covariance, dtype=float).reshape(5, 5)
    fit = None   # the fit's model is not carried: the planner reads theta, sigma, curvature
    if msg.theta_fit_valid:
        fit = ThetaFit(theta=float(msg.theta_fit), sigma=float(msg.theta_fit_std), model=TRACK,
                       residual=0.0, kappa=float(msg.surface_curvature))
    return SimpleNamespace(mean=mean, std=np.sqrt(np.maximum(np.diag(cov), 0.0)),
                           health_index=float(msg.health_index),
                           ess=float(msg.effective_sample_size),
                           num_particles=int(msg.particle_count), diverged=bool(msg.diverged),
                           reinitialized=bool(msg.reinitialized), slack=bool(msg.slack),
                           seq=int(msg.primitive_seq), theta_fit=fit)


#: The ``ParticleCloud`` arrays of the state components, in the state's column order.
CLOUD_STATE = {HX: 'hinge_x', HY: 'hinge_y', THETA: 'theta', PHI: 'phi', R: 'peeled_length'}


def fill_cloud(msg, particles: np.ndarray, seq: int):
    """Fill a ``ParticleCloud``: one float64 array per state component, equal weights."""
    X = np.asarray(particles, dtype=float).reshape(-1, 5)
    columns = {name: X[:, col] for col, name in CLOUD_STATE.items()}
    columns['theta'], columns['phi'] = wrap_angle(X[:, THETA]), wrap_angle(X[:, PHI])
    columns['weight'] = np.full(len(X), 1.0 / max(len(X), 1))
    for name, values in columns.items():
        # array('d') is what rclpy keeps a float64[] as: set without a per-element check.
        setattr(msg, name, array('d', np.ascontiguousarray(values).tobytes()))
    msg.primitive_seq = int(seq)
    return msg


def particles_from_cloud(msg) -> np.ndarray:
    """Return the (N, 5) particle array of a ``ParticleCloud``; ValueError if malformed."""
    columns = [np.asarray(getattr(msg, name), dtype=float) for name in CLOUD_STATE.values()]
    lengths = {len(c) for c in columns} | {len(msg.weight)}
    if len(lengths) != 1:
        raise ValueError(f'ParticleCloud arrays of different lengths {sorted(lengths)}')
    return np.stack(columns, axis=1)


def particle_poses(plane, particles: np.ndarray, stride: int = 1):
    """
    Yield (position (3,), quaternion (x, y, z, w)) in base_frame per particle's hinge.

    The pose's x axis points along the peeled part (phi) in the strap plane,
    for RViz's PoseArray display.
    """
    rot = plane.rotation
    for row in np.asarray(particles, dtype=float)[::max(int(stride), 1)]:
        position = plane.to_base(row[[HX, HY]])
        yield position, quaternion_about(rot, float(row[PHI]))


def quaternion_about(rotation: np.ndarray, angle: float) -> tuple:
    """Return the quaternion (x, y, z, w) of ``rotation`` turned by ``angle`` about its z."""
    c, s = math.cos(angle), math.sin(angle)
    m = rotation @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return matrix_to_quaternion(m)


def matrix_to_quaternion(m: np.ndarray) -> tuple:
    """Return the unit quaternion (x, y, z, w) of a rotation matrix."""
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, \
            (m[1, 0] - m[0, 1]) / s
    else:
        i = int(np.argmax([m[0, 0], m[1, 1], m[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-12))
        q = [0.0, 0.0, 0.0]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
        w = (m[k, j] - m[j, k]) / s
        x, y, z = q
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / norm, y / norm, z / norm, w / norm)
