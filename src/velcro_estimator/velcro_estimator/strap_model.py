# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Analytic Velcro strap model: state, actions, transitions, measurements, cost.

Everything follows Yuan, Choi and Isler, *Optimal Robotic Velcro Peeling with
Force Feedback*; equation numbers are the paper's.

The state (eq. 1) is ``X = [h_x, h_y, theta, phi, r]``: the hinge position H,
the tangent angle theta of the surface at the hinge (pointing towards the
still-attached part), the angle phi of the peeled part (hinge -> tip) and the
peeled length r. Arrays of states have shape ``(..., 5)`` and are indexed with
the column constants ``HX, HY, THETA, PHI, R``. Lengths are metres and angles
radians; only the energy cost (eq. 9) uses the paper's centimetres.
"""

from dataclasses import dataclass
import math

import numpy as np

HX, HY, THETA, PHI, R = range(5)
STATE_DIM = 5

#: Peeling action type (eq. 2, s = 0): the tip moves d along world angle alpha.
PEELING = 0
#: Non-peeling action type (eq. 2, s = 1): the tip rotates by dphi about the hinge.
NON_PEELING = 1

#: Relative size below which the denominator of the closed-form peel is degenerate.
_DEGENERATE_EPS = 1e-12

#: Centimetres per metre (the cost of eq. 9 is in the paper's units).
CM_PER_M = 100.0


_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


def wrap_angle(angle):
    """
    Wrap angle(s) to the interval (-pi, pi]: the one convention of the workspace.

    Scalar in, float out; array in, array out. Exactly pi and -pi both map to pi,
    an angle already inside (-pi, pi] is returned unchanged (bit for bit), and
    NaN (or an infinite angle) gives NaN.
    """
    if isinstance(angle, (float, int)):  # np.float64 too
        angle = float(angle)
        if not math.isfinite(angle):
            return math.nan
        if -math.pi < angle <= math.pi:
            return angle
        wrapped = angle - _TWO_PI * round(angle * _INV_TWO_PI)
        if wrapped <= -math.pi:
            wrapped += _TWO_PI
        elif wrapped > math.pi:
            wrapped -= _TWO_PI
        return wrapped
    a = np.asarray(angle, dtype=float)
    turns = np.rint(a * _INV_TWO_PI)
    turns *= _TWO_PI  # in place: one temporary array fewer
    wrapped = a - turns
    # Rounding of the quotient can leave a result a hair outside; -pi becomes pi.
    # (The ndarray method: np.any's dispatch costs as much as the test on 1000 angles.)
    if (np.abs(wrapped) >= math.pi).any():
        wrapped = np.where(wrapped <= -math.pi, wrapped + _TWO_PI,
                           np.where(wrapped > math.pi, wrapped - _TWO_PI, wrapped))
    if wrapped.ndim == 0:
        return float(wrapped)
    return wrapped


@dataclass(frozen=True)
class Action:
    """
    A robot action A = [alpha, d, s, dphi] (eq. 2).

    ``s = 0`` (peeling): the tip moves the distance ``d`` (m, >= 0) along the
    world angle ``alpha`` (rad). ``s = 1`` (non-peeling): the tip rotates by
    ``dphi`` (rad, counter-clockwise positive) about the hinge at constant r.
    The fields that do not belong to the action type are ignored.
    """

    alpha: float = 0.0
    d: float = 0.0
    s: int = PEELING
    dphi: float = 0.0

    def __post_init__(self):
        """Validate the fields (finite, d >= 0, s in {0, 1})."""
        for name in ('alpha', 'd', 'dphi'):
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ValueError(f'Action.{name} must be a real number, got {value!r}') from None
            if not math.isfinite(value):
                raise ValueError(f'Action.{name} must be finite, got {value!r}')
            object.__setattr__(self, name, value)
        if self.d < 0.0:
            raise ValueError(f'Action.d must be >= 0 (a distance in m), got {self.d!r}')
        if isinstance(self.s, bool) or self.s not in (PEELING, NON_PEELING):
            raise ValueError(f'Action.s must be 0 (peeling) or 1 (non-peeling), got {self.s!r}')
        object.__setattr__(self, 's', int(self.s))

    @classmethod
    def peel(cls, alpha: float, d: float) -> 'Action':
        """Build a peeling action (s = 0): move the tip d along alpha."""
        return cls(alpha=alpha, d=d, s=PEELING, dphi=0.0)

    @classmethod
    def rotate(cls, dphi: float) -> 'Action':
        """Build a non-peeling action (s = 1): rotate the tip by dphi about the hinge."""
        return cls(alpha=0.0, d=0.0, s=NON_PEELING, dphi=dphi)

    @property
    def is_peeling(self) -> bool:
        """Return True for a peeling action (s = 0)."""
        return self.s == PEELING


def _unit(angle):
    return np.cos(angle), np.sin(angle)


def peel_increment(X, alpha, d, max_dr=None):
    """
    Peeled length dr of a peeling action, eq. (3) solved in closed form.

    With u(a) = (cos a, sin a) and v = r u(phi) + d u(alpha) the new tip
    relative to the old hinge, eq. (3) says |v - dr u(theta)| = r + dr.
    Squaring both sides, the dr^2 terms cancel and

        dr = (|v|^2 - r^2) / (2 (v . u(theta) + r)).

    The denominator vanishes when v . u(theta) = -r, i.e. when the peeled part
    would have to lie straight back along the surface (phi - theta -> pi, a
    shear pull): then no finite peel satisfies eq. (3) and the model peels
    nothing (dr = 0) instead of dividing by zero. A negative solution (a move
    towards the hinge, i.e. slack) is clamped to 0 because peeling is
    irreversible. ``max_dr`` (optional, scalar or broadcastable) caps dr, e.g.
    for particles whose theta makes the move nearly degenerate.

    Returns ``(dr, vx, vy)`` with shapes ``X.shape[:-1]`` (broadcast with
    alpha and d).
    """
    X = np.asarray(X, dtype=float)
    r = X[..., R]
    cphi, sphi = _unit(X[..., PHI])
    ca, sa = _unit(alpha)
    vx = r * cphi + d * ca
    vy = r * sphi + d * sa
    cth, sth = _unit(X[..., THETA])
    num = vx * vx + vy * vy - r * r
    den = 2.0 * (vx * cth + vy * sth + r)
    scale = 2.0 * (r + np.abs(d)) + 1e-300
    ok = den > _DEGENERATE_EPS * scale
    dr = np.where(ok, num / np.where(ok, den, 1.0), 0.0)
    dr = np.maximum(dr, 0.0)
    if max_dr is not None:
        dr = np.minimum(dr, max_dr)
    return dr, vx, vy


def peel_transition(X, alpha, d, max_dr=None):
    """
    Apply a peeling action (s = 0) to state(s) X, eq. (3) solved exactly.

    The hinge advances along the local tangent: H += dr u(theta), r += dr,
    and the new peeled-part angle is phi = atan2(v - dr u(theta)), with dr
    from :func:`peel_increment` (closed form, clamped to dr >= 0). theta is
    unchanged: the surface orientation is not constrained by eq. (3); its
    random walk (eq. 7) is the filter's process noise. Vectorized over the
    leading dimensions of ``X`` (shape ``(..., 5)``); returns a new array.
    ``max_dr`` optionally caps dr (see :func:`peel_increment`); a capped
    state no longer satisfies eq. (3) exactly.
    """
    X = np.asarray(X, dtype=float)
    dr, vx, vy = peel_increment(X, alpha, d, max_dr)
    cth, sth = _unit(X[..., THETA])
    out = np.array(X, dtype=float, copy=True)
    out[..., HX] = X[..., HX] + dr * cth
    out[..., HY] = X[..., HY] + dr * sth
    out[..., PHI] = np.arctan2(vy - dr * sth, vx - dr * cth)
    out[..., R] = X[..., R] + dr
    return out


def rotate_transition(X, dphi):
    """
    Apply a non-peeling action (s = 1): rotate the tip by dphi about the hinge.

    The peeled part stays taut at constant length, so only phi changes
    (phi += dphi, wrapped); h_x, h_y, theta and r are unchanged.
    """
    out = np.array(X, dtype=float, copy=True)
    out[..., PHI] = wrap_angle(out[..., PHI] + dphi)
    return out


def apply_action(X, action: Action):
    """Apply an :class:`Action` (eq. 2) to state(s) X of shape (..., 5)."""
    if action.s == PEELING:
        return peel_transition(X, action.alpha, action.d)
    return rotate_transition(X, action.dphi)


def tip_position(X):
    """Tip position H + r u(phi), the mean of the tip model eq. (6); shape (..., 2)."""
    X = np.asarray(X, dtype=float)
    r = X[..., R]
    return np.stack(
        (X[..., HX] + r * np.cos(X[..., PHI]), X[..., HY] + r * np.sin(X[..., PHI])), axis=-1)


def unstretched(points, hinge, tension, stiffness: float):
    """
    Map taut tip positions of an elastic strap to the inextensible model's (beyond the paper).

    A strap of axial stiffness EA under tension T reaches ``r (1 + T / EA)`` from the
    hinge, where eqs. (3) and (6) assume ``r``: each point (..., 2) is scaled about
    ``hinge`` (2,) by ``EA / (EA + T)`` (``tension`` broadcasts over the points).
    ``stiffness`` 0 is the paper's inextensible strap: the points come back unchanged.
    """
    points = np.asarray(points, dtype=float)
    if stiffness == 0.0:
        return points
    scale = stiffness / (stiffness + np.maximum(np.asarray(tension, dtype=float), 0.0))
    hinge = np.asarray(hinge, dtype=float)
    return hinge + (points - hinge) * np.expand_dims(scale, -1)


def expected_beta(X):
    """Force angle beta = phi + pi (eq. 5 without noise), wrapped to (-pi, pi]."""
    X = np.asarray(X, dtype=float)
    return wrap_angle(X[..., PHI] + np.pi)


def psi(phi, theta):
    """Deviation from the right angle, psi = wrap(phi - theta - pi/2) (eq. 8)."""
    return wrap_angle(np.asarray(phi, dtype=float) - np.asarray(theta, dtype=float)
                      - 0.5 * np.pi)


def right_angle_theta(phi):
    """Return the theta with the peeled part at the right angle (psi = 0): the prior's centre."""
    return wrap_angle(np.asarray(phi, dtype=float) - 0.5 * np.pi)


def potential(phi, theta):
    """
    Potential U = 1 + (phi - theta - pi/2)^2 of eq. (8).

    The angle difference is wrapped, so the deviation psi is the smallest
    signed angle in (-pi, pi] between the peeled part and the normal.
    """
    dev = psi(phi, theta)
    return 1.0 + dev * dev


@dataclass(frozen=True)
class CostWeights:
    """
    Weights of the energy cost eq. (9) in the paper's units.

    ``c1_per_cm`` multiplies the peeled length in centimetres (peeling
    actions), ``c2_per_rad`` the rotation in radians (non-peeling actions).
    """

    c1_per_cm: float = 1.0
    c2_per_rad: float = 1.0

    def __post_init__(self):
        """Validate that both weights are finite and >= 0."""
        for name in ('c1_per_cm', 'c2_per_rad'):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f'CostWeights.{name} must be finite and >= 0, got {value!r}')
            object.__setattr__(self, name, value)


def path_cost(states, s: int, weights: CostWeights = CostWeights()) -> float:
    """
    Energy cost C of eq. (9) integrated along a sampled path of states.

    ``states`` has shape (K+1, 5): the states along one action. For a peeling
    action (s = 0) the cost is c1 * int U dr with r in centimetres; for a
    non-peeling action (s = 1) it is c2 * int U |dphi|. Between consecutive
    samples psi = phi - theta - pi/2 is taken linear in the integration
    variable x (r or phi), so each segment integrates exactly to

        |dx| * (1 + (psi0^2 + psi0 psi1 + psi1^2) / 3),

    which for a rotation at constant theta equals |dpsi| + |psi1^3 - psi0^3| / 3.
    Peeling is irreversible, so negative dr (numerical noise) counts as zero.
    A flat strap peeled 50 cm at psi = 0 costs 50 with the default weights.
    """
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or states.shape[1] != STATE_DIM:
        raise ValueError(f'path_cost: states must have shape (K+1, 5), got {states.shape}')
    if s not in (PEELING, NON_PEELING):
        raise ValueError(f'path_cost: s must be 0 or 1, got {s!r}')
    if states.shape[0] < 2:
        return 0.0
    # (Differences as a[1:] - a[:-1] and the ndarray methods: np.diff's and the
    # reductions' dispatch would cost more than the arithmetic on K + 1 rows.)
    if not np.isfinite(states).all():
        raise ValueError('path_cost: states must be finite')
    dev = psi(states[:, PHI], states[:, THETA])
    # Unwrap psi along the path so a segment never jumps by 2 pi.
    dev = dev[0] + np.concatenate(([0.0], np.cumsum(wrap_angle(dev[1:] - dev[:-1]))))
    p0 = dev[:-1]
    p1 = dev[1:]
    mean_sq = (p0 * p0 + p0 * p1 + p1 * p1) / 3.0
    if s == PEELING:
        r = states[:, R]
        dx = np.maximum(r[1:] - r[:-1], 0.0) * CM_PER_M
        c = weights.c1_per_cm
    else:
        phi = states[:, PHI]
        dx = np.abs(wrap_angle(phi[1:] - phi[:-1]))
        c = weights.c2_per_rad
    return float(c * (dx * (1.0 + mean_sq)).sum())
