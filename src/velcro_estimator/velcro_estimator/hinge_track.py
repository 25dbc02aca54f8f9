# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Exact hinge positions from rotations, and a bounded-curvature smoother of theta.

Beyond the paper.  A non-peeling action rotates the taut strap about the
hinge H by the executed angle delta, so the tips t0 (before) and t1 (after)
both lie at distance r from H: the chord |t1 - t0| = 2 r sin(|delta| / 2)
gives r, and H lies on the chord's perpendicular bisector at distance
r cos(delta / 2) from its midpoint, on the side the rotation turns about
(:func:`triangulate_rotation`).  The tips are measured to a millimetre, so a
45 deg exploration places H and r to about a millimetre, with no use of beta.

The strap is inextensible, so r is also the arc length s of the hinge along
the surface.  A track of triangulated hinges (s_k, H_k) therefore samples
the surface curve H(s) at known arc lengths, and theta(s) is its tangent
angle.  :class:`HingeTrack` estimates theta at the newest sample (and the
curvature there) by a fixed-lag least-squares smoother: the unknowns are
theta_k at the samples of the window; between two samples the surface is
taken as an arc of constant curvature, so the chord is

    H_k - H_{k-1} = ds_k sinc(dtheta_k / 2) u((theta_{k-1} + theta_k) / 2),

and a prior penalizes changes of the curvature dtheta_k / ds_k between
neighbouring segments (std ``curvature_change_std`` per segment), the
curvature itself (std ``curvature_std``: flat unless the chords say
otherwise) and curvatures beyond ``max_curvature``.  Gauss-Newton gives theta_n and its
standard deviation from the hinge noise.  On a flat strap the chords are
collinear and the estimate is the line's direction; through a corner the
curvature prior lets theta turn as fast as the chords do.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import List, Optional, Tuple

import numpy as np

from velcro_estimator.params import param
from velcro_estimator.strap_model import wrap_angle


@dataclass(frozen=True)
class Triangulation:
    """A hinge from a rotation: H (2,), r, and their standard deviations (m)."""

    hinge: np.ndarray
    r: float
    hinge_std: float
    r_std: float


def signed_angle(a, b) -> float:
    """Return the angle (-pi, pi] that turns the plane vector ``a`` onto ``b``."""
    return math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])


def rotate_planar(vectors, angle: float) -> np.ndarray:
    """Return the plane vectors ``vectors`` (..., 2) turned counter-clockwise by ``angle``."""
    v = np.asarray(vectors, dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    return np.stack((c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]), axis=-1)


def rotation_from_path(path, tip_before, tip_after, dphi: float, sigma: float,
                       min_span: float = math.radians(5.0)) -> Optional[Tuple[float, float]]:
    """
    Return the angle a rotation turned about the true hinge and its std [rad], from its path.

    An arm turns the tip about the hinge it was given (an estimate), and the
    tautness loop keeps the strap taut, so the tip runs on the circle of radius
    r about the true hinge whatever the estimate's error, but the angle it
    sweeps there is not the commanded ``dphi``.  A circle fit
    (:func:`velcro_estimator.theta_estimator.fit_circle`) to the taut tips
    ``path`` (K, 2) sampled during the rotation finds the centre; the angle
    between ``tip_before`` and ``tip_after`` seen from it is returned, with its
    standard error from the centre's covariance (the fit's residual variance,
    scaled by K / K_eff for residuals that are correlated along the path:
    K_eff = K (1 - a) / (1 + a) with a their lag-1 autocorrelation).  None when
    the fit fails, its rms residual exceeds 4 ``sigma`` (the radial scatter of a
    taut tip [m]: a slack or peeling path is no circle about the hinge), the
    swept angle is under ``min_span`` (a short arc fixes no centre), or it
    differs from ``dphi`` in sign or by more than half of it.
    """
    from velcro_estimator.theta_estimator import fit_circle
    t0 = np.asarray(tip_before, dtype=float).reshape(2)
    t1 = np.asarray(tip_after, dtype=float).reshape(2)
    points = np.asarray(path, dtype=float).reshape(-1, 2)
    k = len(points)
    if abs(dphi) < min_span or k < 5 or not np.all(np.isfinite(points)):
        return None
    fit = fit_circle(points, np.ones(k))
    if fit is None:
        return None
    centre, radius, rms, cov = fit
    if rms > 4.0 * sigma:
        return None
    swept = signed_angle(t0 - centre, t1 - centre)
    if abs(swept) < min_span or swept * dphi <= 0.0 or abs(swept - dphi) > 0.5 * abs(dphi):
        return None
    res = np.hypot(points[:, 0] - centre[0], points[:, 1] - centre[1]) - radius
    lag1 = float(res[1:] @ res[:-1]) / max(float(res @ res), 1e-300)
    a = min(max(lag1, 0.0), 0.99)
    k_eff = max(k * (1.0 - a) / (1.0 + a), 1.0)
    var_res = rms * rms * k / (k - 3)
    v0, v1 = t0 - centre, t1 - centre
    # d(angle of t - c)/dc = (t_y - c_y, -(t_x - c_x)) / |t - c|^2.
    grad = np.array([v1[1], -v1[0]]) / (v1 @ v1) - np.array([v0[1], -v0[0]]) / (v0 @ v0)
    std = math.sqrt(max(float(grad @ cov[:2, :2] @ grad), 0.0) * var_res * k / k_eff)
    return swept, std


def executed_rotation(path, tip_before, tip_after, dphi: float,
                      sigma: float) -> Tuple[Optional[float], float]:
    """
    Return :func:`rotation_from_path`'s angle and std, or (None, inf) without a fit.

    The commanded angle was turned about the estimated hinge, so a path that
    fixes no circle leaves the angle about the true hinge unknown.
    """
    return rotation_from_path(path, tip_before, tip_after, dphi, sigma) or (None, math.inf)


def triangulate_rotation(tip_before, tip_after, dphi: float, sigma_tip: float,
                         sigma_dphi: float = 0.0) -> Optional[Triangulation]:
    """
    Return the hinge and r of a rotation by ``dphi`` from t0 to t1 (None if degenerate).

    r = |t1 - t0| / (2 sin(|dphi| / 2)); H = m + sign(dphi) r cos(dphi / 2) n
    with m the chord's midpoint and n its unit normal to the left (a
    counter-clockwise rotation turns about a centre on the left of the chord).
    The standard deviations follow from tip noise ``sigma_tip`` per axis:
    the chord's length has std sqrt(2) sigma_tip, so r_std = sqrt(2) sigma_tip
    / (2 sin(|dphi| / 2)); ``hinge_std`` is the rms distance of H from the
    truth (midpoint noise, r along the bisector, the bisector's turn).  An error
    ``sigma_dphi`` [rad] of the executed angle moves H along the bisector by
    r sigma_dphi / (2 sin(|dphi| / 2)) and r by r sigma_dphi / (2 tan(|dphi| / 2));
    both add (inf: the angle is unknown, and so is H).
    """
    t0 = np.asarray(tip_before, dtype=float).reshape(2)
    t1 = np.asarray(tip_after, dtype=float).reshape(2)
    dphi = float(dphi)
    if not (np.isfinite(t0).all() and np.isfinite(t1).all() and math.isfinite(dphi)):
        raise ValueError('triangulate_rotation: tips and dphi must be finite')
    if not sigma_dphi >= 0.0:
        raise ValueError(f'triangulate_rotation: sigma_dphi must be >= 0, got {sigma_dphi!r}')
    half = 0.5 * abs(wrap_angle(dphi))
    chord = t1 - t0
    c = float(np.hypot(chord[0], chord[1]))
    if half < 1e-6 or c < 1e-9:
        return None
    r = c / (2.0 * math.sin(half))
    normal = np.array([-chord[1], chord[0]]) / c
    sign = 1.0 if dphi > 0.0 else -1.0
    hinge = 0.5 * (t0 + t1) + sign * r * math.cos(half) * normal
    r_std = math.sqrt(2.0) * sigma_tip / (2.0 * math.sin(half))
    # The midpoint (sigma / sqrt 2 per axis), r along the bisector (r_std cos),
    # and the bisector's direction (turned by the chord's normal error).
    turn = sigma_tip * math.cos(half) / (math.sqrt(2.0) * math.sin(half))
    hinge_std = math.sqrt(sigma_tip ** 2 + (r_std * math.cos(half)) ** 2 + turn ** 2
                          + (r * sigma_dphi / (2.0 * math.sin(half))) ** 2)
    r_std = math.hypot(r_std, r * sigma_dphi / (2.0 * math.tan(half)))
    return Triangulation(hinge=hinge, r=r, hinge_std=hinge_std, r_std=r_std)


@dataclass(frozen=True)
class HingeTrackConfig:
    """Tunables of the hinge-track smoother (SI units)."""

    window: int = param(6, 'samples in the fixed-lag window (the newest ones)', low=2, high=50)
    min_spacing: float = param(0.004, 'a sample closer (in s) to the newest is fused with it '
                               '[m]', low=0.0, high=0.1)
    resolve_sigmas: float = param(2.0, 'so is one closer than this many combined stds (an '
                                  'unresolved chord is noise)', low=0.0, high=10.0)
    curvature_change_std: float = param(
        15.0, 'std of the curvature change between neighbouring segments [1/m]', low=1e-3,
        high=1e3)
    curvature_std: float = param(20.0, "prior std of a segment's curvature [1/m] (flat unless "
                                 'the chords say otherwise)', low=1e-3, high=1e3)
    max_curvature: float = param(40.0, 'largest plausible |surface curvature| [1/m] '
                                 '(a 2.5 cm radius)', low=1.0, high=1e3)
    extrapolate: float = param(0.5, 'share of the newest curvature continued beyond the '
                               'newest sample', low=0.0, high=1.0)
    iterations: int = param(6, 'Gauss-Newton iterations', low=1, high=50)

    def __post_init__(self) -> None:
        """Validate the fields against their ranges."""
        for name in ('window', 'iterations'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                raise ValueError(f'HingeTrackConfig.{name} must be an int, got {v!r}')
        checks = {'window': (2, 50), 'min_spacing': (0.0, 0.1), 'resolve_sigmas': (0.0, 10.0),
                  'curvature_change_std': (1e-3, 1e3), 'curvature_std': (1e-3, 1e3),
                  'max_curvature': (1.0, 1e3),
                  'extrapolate': (0.0, 1.0), 'iterations': (1, 50)}
        for name, (lo, hi) in checks.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not math.isfinite(float(v)) or not lo <= v <= hi:
                raise ValueError(f'HingeTrackConfig.{name} must be in [{lo}, {hi}], got {v!r}')


@dataclass(frozen=True)
class TrackFit:
    """theta (rad) at arc length ``s`` with its std, and the newest curvature (1/m)."""

    theta: float
    sigma: float
    curvature: float
    s: float
    samples: int


def _sinc(x: np.ndarray) -> np.ndarray:
    return np.sinc(x / math.pi)


def _dsinc(x: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    small = np.abs(x) < 1e-4
    xs = x[~small]
    out[~small] = (xs * np.cos(xs) - np.sin(xs)) / (xs * xs)
    out[small] = -x[small] / 3.0
    return out


class HingeTrack:
    """Triangulated hinges (s, H, std) and the fixed-lag theta smoother."""

    def __init__(self, config: Optional[HingeTrackConfig] = None) -> None:
        """Create an empty track."""
        self.config = config if config is not None else HingeTrackConfig()
        self._samples: List[Tuple[float, np.ndarray, float]] = []

    def __len__(self) -> int:
        """Return the number of samples kept."""
        return len(self._samples)

    def reset(self) -> None:
        """Forget every sample."""
        self._samples.clear()

    @property
    def samples(self) -> List[Tuple[float, np.ndarray, float]]:
        """Return the kept samples as (s, hinge (2,), std) tuples, oldest first."""
        return [(s, h.copy(), sd) for s, h, sd in self._samples]

    def add(self, s: float, hinge, std: float, same_hinge: bool = False) -> None:
        """
        Append a hinge at arc length ``s``, or fuse it with the newest sample.

        Two samples whose separation in s is not resolved by their noise
        (closer than ``min_spacing`` or ``resolve_sigmas`` times their
        combined std), or with nothing peeled between them (``same_hinge``,
        e.g. the rotation back after an exploration), measure practically the
        same point: their chord would be pure noise, so they are fused
        (inverse-variance mean of s and H) instead.
        """
        h = np.asarray(hinge, dtype=float).reshape(2)
        s, std = float(s), float(std)
        if not (np.isfinite(h).all() and math.isfinite(s) and math.isfinite(std) and std > 0.0):
            raise ValueError('HingeTrack.add: s, hinge and std must be finite, std > 0')
        if self._samples:
            s0, h0, sd0 = self._samples[-1]
            gap = max(self.config.min_spacing, self.config.resolve_sigmas * math.hypot(sd0, std))
            if same_hinge or s - s0 < gap:
                w0, w1 = sd0 ** -2, std ** -2
                w = w0 + w1
                self._samples[-1] = ((w0 * s0 + w1 * s) / w, (w0 * h0 + w1 * h) / w, w ** -0.5)
                return
        self._samples.append((s, h, std))
        del self._samples[:-max(self.config.window, 2)]

    def fit(self, s_now: Optional[float] = None) -> Optional[TrackFit]:
        """Return theta at ``s_now`` (default: the newest sample), or None with < 2 samples."""
        cfg = self.config
        if len(self._samples) < 2:
            return None
        s = np.array([x[0] for x in self._samples])
        H = np.array([x[1] for x in self._samples])
        sd = np.array([x[2] for x in self._samples])
        ds = np.diff(s)
        dH = np.diff(H, axis=0)
        n = len(s)
        seg_sd = np.sqrt(sd[:-1] ** 2 + sd[1:] ** 2)
        # Initial guess: the chord directions (theta at each sample from its segments).
        ang = np.arctan2(dH[:, 1], dH[:, 0])
        ang = ang[0] + np.concatenate(([0.0], np.cumsum(wrap_angle(np.diff(ang)))))
        theta = np.empty(n)
        theta[0] = ang[0]
        theta[-1] = ang[-1]
        if n > 2:
            theta[1:-1] = 0.5 * (ang[:-1] + ang[1:])
        cov = None
        ridge = 1e-9 * np.eye(n)
        for _ in range(cfg.iterations):
            res, J = self._residuals(theta, ds, dH, seg_sd)
            JtJ = J.T @ J + ridge
            try:
                cov = np.linalg.inv(JtJ)
            except np.linalg.LinAlgError:
                return None
            step = -cov @ (J.T @ res)
            theta = theta + step
            if float(np.abs(step).max()) < 1e-7:
                break
        if cov is None or not np.isfinite(theta).all():
            return None
        kappa = (theta[-1] - theta[-2]) / ds[-1] if ds[-1] > 0.0 else 0.0
        s_now = s[-1] if s_now is None else float(s_now)
        ahead = max(s_now - s[-1], 0.0)
        th = theta[-1] + cfg.extrapolate * kappa * ahead
        var = float(cov[-1, -1]) + (cfg.curvature_change_std * ahead) ** 2 * 0.25
        return TrackFit(theta=float(wrap_angle(th)), sigma=math.sqrt(max(var, 0.0)),
                        curvature=float(kappa), s=s_now, samples=n)

    def _residuals(self, theta, ds, dH, seg_sd):
        cfg = self.config
        n = len(theta)
        m = n - 1
        dth = np.diff(theta)
        mid = 0.5 * (theta[:-1] + theta[1:])
        half = 0.5 * dth
        sc = _sinc(half)
        dsc = _dsinc(half)
        c, s_ = np.cos(mid), np.sin(mid)
        px = ds * sc * c
        py = ds * sc * s_
        kappa = dth / np.maximum(ds, 1e-6)
        # The rows are built on Python floats: the same arithmetic as on numpy
        # scalars, without their per-operation overhead.
        ds, sc, dsc, c, s_, px, py, kappa, seg_sd, dHx, dHy = (
            a.tolist() for a in (ds, sc, dsc, c, s_, px, py, kappa, seg_sd, dH[:, 0], dH[:, 1]))
        rows = []
        jac = []
        for k in range(m):
            w = 1.0 / seg_sd[k]
            # d/dtheta_{k}, d/dtheta_{k+1} of px, py.
            dpx_a = ds[k] * (-0.5 * dsc[k] * c[k] - 0.5 * sc[k] * s_[k])
            dpx_b = ds[k] * (0.5 * dsc[k] * c[k] - 0.5 * sc[k] * s_[k])
            dpy_a = ds[k] * (-0.5 * dsc[k] * s_[k] + 0.5 * sc[k] * c[k])
            dpy_b = ds[k] * (0.5 * dsc[k] * s_[k] + 0.5 * sc[k] * c[k])
            for p, d, da, db in ((px[k], dHx[k], dpx_a, dpx_b), (py[k], dHy[k], dpy_a, dpy_b)):
                rows.append(w * (p - d))
                row = [0.0] * n
                row[k] = w * da
                row[k + 1] = w * db
                jac.append(row)
        for k in range(m - 1):
            # Curvature change between neighbouring segments.
            w = 1.0 / cfg.curvature_change_std
            rows.append(w * (kappa[k + 1] - kappa[k]))
            row = [0.0] * n
            row[k + 1] += w * (-1.0 / ds[k + 1] - 1.0 / ds[k])
            row[k + 2] += w / ds[k + 1]
            row[k] += w / ds[k]
            jac.append(row)
        for k in range(m):
            w = 1.0 / cfg.curvature_std
            rows.append(w * kappa[k])
            row = [0.0] * n
            row[k] = -w / ds[k]
            row[k + 1] = w / ds[k]
            jac.append(row)
        for k in range(m):
            excess = abs(kappa[k]) - cfg.max_curvature
            if excess > 0.0:
                w = 1.0 / (0.1 * cfg.max_curvature)
                sign = 1.0 if kappa[k] > 0.0 else -1.0
                rows.append(w * excess)
                row = [0.0] * n
                row[k] = -w * sign / ds[k]
                row[k + 1] = w * sign / ds[k]
                jac.append(row)
        return np.array(rows), np.array(jac)
