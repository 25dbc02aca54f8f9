# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Auxiliary estimator of the surface angle theta (paper, State Estimation).

theta is not constrained by the transition eq. (3), so its random walk eq. (7)
is biased on curved surfaces. This module estimates theta from the history of
hinge estimates: a weighted PCA line fit and a weighted least-squares circle
fit, with exponentially decaying weights (newest point weight 1, each older
point ``decay`` times the next newer one, or exp(-distance / decay_length)
with the arc length travelled), times each sample's precision. The fit with the better residuals
(the arc must beat the line by a margin, have a plausible radius and fit
better than the hinge noise explains) gives theta at the current hinge: the
tangent of the curve there, oriented in the direction of travel (older ->
newer hinges), which is the direction of the still-attached part. The result
feeds F3 (eq. 7) of the particle filter.
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np

from velcro_estimator.params import param

LINE = 'line'
ARC = 'arc'
#: A fit of the triangulated hinge track (:mod:`velcro_estimator.hinge_track`).
TRACK = 'track'


@dataclass(frozen=True)
class ThetaFitConfig:
    """
    Tunables of the auxiliary theta estimator (SI units).

    decay: weight ratio between consecutive hinge samples, in (0, 1].
    decay_length: if set (m, > 0), the weights decay with the arc length
        travelled since the sample instead, exp(-ds / decay_length), for the
        samples given with ``s`` (the surface turns with arc length, not with
        the number of samples).
    max_history: number of hinge samples kept (>= 2).
    point_noise: assumed std of a hinge estimate (m, > 0); lower bound of the
        residual scale used for sigma, and the level a line residual must
        exceed before an arc is considered.
    sigma_floor: lower bound of the returned sigma (rad, > 0).
    sigma_max: upper bound of the returned sigma (rad).
    arc_margin: the arc is chosen only if its weighted rms residual is below
        arc_margin times the line's, in (0, 1].
    min_radius, max_radius: plausible arc radii (m).
    min_arc_points: minimum number of samples for an arc fit (>= 3).
    gauss_newton_iterations: geometric refinement steps after the algebraic fit.
    min_spread: minimum extent of the samples (m) below which no direction
        can be estimated (the fit returns None).
    noise_scale: the residual scale used for sigma (and the level a line
        residual must exceed before an arc is considered) is at least
        max(point_noise, noise_scale * weighted rms of the samples' stds).
        Empirical: 0.5 tuned in closed loop (1 trusts each sample's std fully;
        the particle spread after a single-view F2 overstates the error).
    """

    decay: float = param(0.8, 'weight ratio of consecutive hinge samples', low=0.0, high=1.0)
    max_history: int = param(30, 'hinge samples kept', low=2)
    point_noise: float = param(0.002, 'assumed std of a hinge estimate [m]', low=0.0)
    sigma_floor: float = param(math.radians(1.0), 'lower bound of the fit sigma', low=0.0,
                               deg=True)
    sigma_max: float = param(math.radians(90.0), 'upper bound of the fit sigma', low=0.0,
                             deg=True)
    arc_margin: float = param(0.6, 'the arc must beat the line rms by this factor', low=0.0,
                              high=1.0)
    min_radius: float = param(0.02, 'smallest plausible arc radius [m]', low=0.0)
    max_radius: float = param(2.0, 'largest plausible arc radius [m]', low=0.0)
    min_arc_points: int = param(4, 'samples needed for an arc fit', low=3)
    gauss_newton_iterations: int = param(3, 'geometric refinement steps of the circle fit',
                                         low=0)
    min_spread: float = param(1e-3, 'extent of the samples below which no direction is '
                              'estimated [m]', low=0.0)
    noise_scale: float = param(0.5, "share of the samples' own std in the residual scale "
                               '(beyond the paper; 0: off)', low=0.0)
    decay_length: Optional[float] = param(0.08, 'weights decay with arc length over this [m] '
                                          '(None or 0: per sample)', low=0.0)

    def __post_init__(self):
        """Validate every field with a ValueError naming it and its range."""
        def check(name, ok, rng):
            value = getattr(self, name)
            if isinstance(value, bool) or not ok(value):
                raise ValueError(f'ThetaFitConfig.{name} must be {rng}, got {value!r}')

        def finite(v):
            return isinstance(v, (int, float)) and math.isfinite(v)

        check('decay', lambda v: finite(v) and 0.0 < v <= 1.0, 'in (0, 1]')
        check('max_history', lambda v: isinstance(v, int) and v >= 2, 'an int >= 2')
        check('point_noise', lambda v: finite(v) and v > 0.0, '> 0 (m)')
        check('sigma_floor', lambda v: finite(v) and v > 0.0, '> 0 (rad)')
        check('sigma_max', lambda v: finite(v) and v >= self.sigma_floor,
              '>= sigma_floor (rad)')
        check('arc_margin', lambda v: finite(v) and 0.0 < v <= 1.0, 'in (0, 1]')
        check('min_radius', lambda v: finite(v) and v > 0.0, '> 0 (m)')
        check('max_radius', lambda v: finite(v) and v > self.min_radius, '> min_radius (m)')
        check('min_arc_points', lambda v: isinstance(v, int) and v >= 3, 'an int >= 3')
        check('gauss_newton_iterations', lambda v: isinstance(v, int) and v >= 0,
              'an int >= 0')
        check('min_spread', lambda v: finite(v) and v >= 0.0, '>= 0 (m)')
        check('noise_scale', lambda v: finite(v) and v >= 0.0, '>= 0')
        check('decay_length', lambda v: v is None or (finite(v) and v >= 0.0),
              'None or >= 0 (m)')
        if self.decay_length == 0.0:
            object.__setattr__(self, 'decay_length', None)


@dataclass(frozen=True)
class ThetaFit:
    """
    Result of the auxiliary theta estimator.

    theta: tangent angle at the current hinge towards the attached part (rad).
    sigma: its standard deviation (rad, >= the configured floor).
    model: 'line' or 'arc'.
    residual: weighted rms residual of the chosen fit (m).
    center: circle centre (2,) for an arc, else None.
    radius: circle radius (m) for an arc, else None.
    turn: +1 for travel counter-clockwise along the arc, -1 clockwise, 0 for a line.
    kappa: the signed curvature of a 'track' fit (1/m), else None.
    """

    theta: float
    sigma: float
    model: str
    residual: float
    center: Optional[Tuple[float, float]] = None
    radius: Optional[float] = None
    turn: float = 0.0
    kappa: Optional[float] = None

    @property
    def curvature(self) -> float:
        """Signed curvature d theta / d s of the fit (1/m; 0 for a line)."""
        if self.kappa is not None:
            return float(self.kappa)
        if self.model != ARC or not self.radius:
            return 0.0
        return self.turn / self.radius


def _weights(n: int, decay: float) -> np.ndarray:
    return decay ** np.arange(n - 1, -1, -1, dtype=float)


def fit_line(points: np.ndarray, w: np.ndarray):
    """
    Weighted PCA line fit.

    Returns ``(direction (2,), centroid (2,), rms_perp, var_along)`` with the
    direction = principal eigenvector of the weighted covariance, oriented
    along the direction of travel (oldest -> newest sample; unweighted, so
    one precise but displaced newest sample cannot flip it).
    """
    wn = w / np.sum(w)
    c = wn @ points
    q = points - c
    cov = (q * wn[:, None]).T @ q
    evals, evecs = np.linalg.eigh(cov)
    e = evecs[:, 1]
    travel = points[-1] - points[0]
    if float(e @ travel) < 0.0:
        e = -e
    return e, c, math.sqrt(max(float(evals[0]), 0.0)), max(float(evals[1]), 0.0)


def fit_circle(points: np.ndarray, w: np.ndarray, iterations: int = 3):
    """
    Weighted least-squares circle fit (algebraic Kasa fit + Gauss-Newton).

    Returns ``(center (2,), radius, rms, cov (3, 3) of (cx, cy, R) per unit
    residual variance)`` or None when the points are (nearly) collinear or the
    normal equations are ill-conditioned.
    """
    wn = w / np.sum(w)
    c0 = wn @ points
    q = points - c0
    scale = math.sqrt(float(wn @ np.sum(q * q, axis=1)))
    if not scale > 0.0:
        return None
    q = q / scale
    sw = np.sqrt(wn)
    A = np.column_stack((q[:, 0], q[:, 1], np.ones(len(q)))) * sw[:, None]
    b = -np.sum(q * q, axis=1) * sw
    try:
        sol, _, rank, sv = np.linalg.lstsq(A, b, rcond=None)
    except np.linalg.LinAlgError:
        return None
    if rank < 3 or sv[-1] < 1e-9 * sv[0]:
        return None
    cx, cy = -0.5 * sol[0], -0.5 * sol[1]
    r2 = cx * cx + cy * cy - sol[2]
    if not r2 > 0.0:
        return None
    p = np.array([cx, cy, math.sqrt(r2)])
    if p[2] > 1e6:
        return None
    neff = 1.0 / float(np.sum(wn * wn))
    cov = None
    for _ in range(iterations + 1):
        dxy = q - p[:2]
        dist = np.hypot(dxy[:, 0], dxy[:, 1])
        if np.any(dist < 1e-12):
            return None
        res = dist - p[2]
        J = np.column_stack((-dxy[:, 0] / dist, -dxy[:, 1] / dist, -np.ones(len(q))))
        JtWJ = (J * wn[:, None]).T @ J
        cond = np.linalg.cond(JtWJ)
        if not np.isfinite(cond) or cond > 1e12:
            return None
        cov = np.linalg.inv(JtWJ) / neff
        step = -cov @ (J.T @ (wn * res)) * neff
        if _ == iterations:
            break
        p = p + step
        if not np.all(np.isfinite(p)) or p[2] <= 0.0:
            return None
    dxy = q - p[:2]
    res = np.hypot(dxy[:, 0], dxy[:, 1]) - p[2]
    rms = math.sqrt(float(wn @ (res * res)))
    center = c0 + p[:2] * scale
    return center, float(p[2] * scale), rms * scale, cov


class ThetaEstimator:
    """
    History of hinge estimates with decaying weights and the theta fit.

    ``config`` is a :class:`ThetaFitConfig` or any object with a
    ``theta_fit_config()`` method (e.g. the filter's ``FilterConfig``).
    """

    def __init__(self, config=None):
        """Create an empty history."""
        if config is None:
            config = ThetaFitConfig()
        elif not isinstance(config, ThetaFitConfig):
            config = config.theta_fit_config()
        self.config = config
        self._points = deque(maxlen=config.max_history)
        self._var = deque(maxlen=config.max_history)
        self._s = deque(maxlen=config.max_history)

    def __len__(self) -> int:
        """Return the number of stored hinge samples."""
        return len(self._points)

    @property
    def points(self) -> np.ndarray:
        """Return the stored hinge samples, oldest first, shape (n, 2)."""
        return np.array(self._points, dtype=float).reshape(-1, 2)

    def reset(self) -> None:
        """Forget the history."""
        self._points.clear()
        self._var.clear()
        self._s.clear()

    def add(self, hinge, std: Optional[float] = None, replace: bool = False,
            s: Optional[float] = None) -> None:
        """
        Append a hinge estimate (2,); non-finite values are rejected.

        ``std`` (m, optional) is the estimate's own uncertainty: the sample's
        variance is point_noise^2 + std^2, its weight is multiplied by
        point_noise^2 / variance (a poorly triangulated hinge counts less) and
        the weighted mean variance is the floor of the residual scale.
        ``replace=True`` overwrites the newest sample instead (a refined
        estimate of the same hinge, e.g. a second tip update with no peeling
        in between). ``s`` (m) is the sample's arc length along the strap
        (the peeled length r); with ``decay_length`` set, the weights decay
        with the distance travelled, exp(-(s_newest - s) / decay_length),
        instead of per sample.
        """
        h = np.asarray(hinge, dtype=float).reshape(-1)
        if h.shape != (2,) or not np.isfinite(h).all():
            raise ValueError(f'ThetaEstimator.add: hinge must be a finite (2,), got {hinge!r}')
        var = self.config.point_noise ** 2
        if std is not None:
            std = float(std)
            if not math.isfinite(std) or std < 0.0:
                raise ValueError(f'ThetaEstimator.add: std must be finite and >= 0, got {std!r}')
            var += std * std
        if s is None:
            s = math.nan
        else:
            s = float(s)
            if not math.isfinite(s):
                raise ValueError(f'ThetaEstimator.add: s must be finite, got {s!r}')
        if replace and self._points:
            self._points[-1] = h.copy()
            self._var[-1] = var
            self._s[-1] = s
        else:
            self._points.append(h.copy())
            self._var.append(var)
            self._s.append(s)

    def fit(self, current_hinge=None) -> Optional[ThetaFit]:
        """
        Fit a line and an arc to the history; return theta at the current hinge.

        ``current_hinge`` defaults to the newest sample. Returns None with
        fewer than 2 samples or when the samples do not span ``min_spread``.
        """
        cfg = self.config
        n = len(self._points)
        if n < 2:
            return None
        pts = self.points
        q = pts[-1] if current_hinge is None else np.asarray(current_hinge, dtype=float)
        if q.shape != (2,) or not np.all(np.isfinite(q)):
            raise ValueError('ThetaEstimator.fit: current_hinge must be a finite (2,)')
        var = np.array(self._var, dtype=float)
        arc_s = np.array(self._s, dtype=float)
        if cfg.decay_length is not None and np.all(np.isfinite(arc_s)):
            age = np.maximum(arc_s[-1] - arc_s, 0.0)
            w = np.exp(-age / cfg.decay_length)
        else:
            w = _weights(n, cfg.decay)
        w = w * (cfg.point_noise ** 2 / var)
        e, _, line_rms, var_along = fit_line(pts, w)
        if math.sqrt(var_along) < 0.5 * cfg.min_spread and (
                np.linalg.norm(pts[-1] - pts[0]) < cfg.min_spread):
            return None
        wn = w / np.sum(w)
        neff = 1.0 / float(np.sum(wn * wn))
        v_pts = np.maximum(cfg.point_noise ** 2, cfg.noise_scale ** 2 * var)
        noise = math.sqrt(float(wn @ v_pts))
        dof = neff / (neff - 2.0) if neff > 3.0 else 3.0
        res_scale = max(line_rms * math.sqrt(dof), cfg.point_noise)
        # Standard error of the slope of a weighted regression: from the
        # residuals, and from the samples' own variances (heteroscedastic form
        # sum(w^2 t^2 v) / (sum(w t^2))^2, t the position along the line).
        t = (pts - wn @ pts) @ e
        s_tt = max(float(wn @ (t * t)), 1e-18)
        var_res = res_scale ** 2 / (neff * s_tt)
        var_pts = float((wn * wn * t * t) @ v_pts) / (s_tt * s_tt)
        line_sigma = math.sqrt(max(var_res, var_pts))
        best = ThetaFit(theta=math.atan2(e[1], e[0]),
                        sigma=float(np.clip(line_sigma, cfg.sigma_floor, cfg.sigma_max)),
                        model=LINE, residual=line_rms)
        if n >= cfg.min_arc_points and line_rms > noise:
            arc = self._fit_arc(pts, w, q, line_rms, neff, noise)
            if arc is not None:
                best = arc
        return best

    def _fit_arc(self, pts, w, q, line_rms, neff, noise) -> Optional[ThetaFit]:
        cfg = self.config
        circ = fit_circle(pts, w, cfg.gauss_newton_iterations)
        if circ is None:
            return None
        center, radius, rms, cov = circ
        if not (cfg.min_radius <= radius <= cfg.max_radius):
            return None
        if not rms < cfg.arc_margin * line_rms:
            return None
        rel = pts - center
        cross = rel[:-1, 0] * rel[1:, 1] - rel[:-1, 1] * rel[1:, 0]
        turn = 1.0 if float(np.sum(cross)) >= 0.0 else -1.0
        dq = q - center
        dist = float(np.hypot(dq[0], dq[1]))
        if dist < 1e-12:
            return None
        nrm = dq / dist
        tangent = turn * np.array([-nrm[1], nrm[0]])
        dof = neff / (neff - 3.0) if neff > 4.0 else 4.0
        res_var = max(rms * rms * dof, noise ** 2)
        # theta is the angle of (q - center) + pi/2: its error is the centre
        # error along the tangent divided by the distance to the centre.
        var_theta = res_var * float(tangent @ cov[:2, :2] @ tangent) / (radius * radius)
        sigma = math.sqrt(max(var_theta, 0.0))
        return ThetaFit(theta=math.atan2(tangent[1], tangent[0]),
                        sigma=float(np.clip(sigma, cfg.sigma_floor, cfg.sigma_max)),
                        model=ARC, residual=rms,
                        center=(float(center[0]), float(center[1])),
                        radius=radius, turn=turn)
