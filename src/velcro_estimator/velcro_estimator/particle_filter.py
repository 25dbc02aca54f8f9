# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Particle filter of the Velcro peeling state with state-space decomposition.

Paper, section State Estimation: particles X = [h_x, h_y, theta, phi, r]
(eq. 1) are propagated with the exact transition of eq. (3) (peeling) or a
rotation about the hinge (non-peeling) plus process noise, and three
measurement models update *disjoint subsets* of the columns:

* F1, eq. (5): beta = phi + pi + N(0, sigma_1^2) -> weights from beta,
  resample the phi column only.
* F2, eq. (6): tip = H + r u(phi) + N(0, sigma_2^2) -> weights from the tip,
  resample h_x, h_y and r jointly (phi and theta untouched).
* F3, eq. (7): theta_{t+1} = theta_t + N(0, sigma_3^2), with the observation
  from the auxiliary theta estimator (line/arc fit of the hinge history) ->
  resample theta only, then roughen theta (Gordon et al. 1993).

After a peeling action the controller runs F1 only; after a non-peeling
action F1 then F2; F3 when it asks (``run_theta_estimator``). Because every
update resamples, the particles are equally weighted between updates.

Weights live in log space and are normalized with log-sum-exp. All randomness
comes from the injected ``numpy.random.Generator``.

Health index z (paper, Velcro Peeling Controller): the fraction of particles
with weight < 0.1 minus the fraction with weight > 0.9, clipped below at 0,
computed at every F1 from each particle's *unnormalized* Gaussian likelihood
of the latest beta, exp(-innovation^2 / (2 sigma_1^2)) (peak 1 at zero
innovation). Sum-normalized weights of N > 10 particles are all < 0.1, which
would make z = 1 always; with the peak-1 likelihood z measures how far the
predicted phi spread is from the measurement, in units of sigma_1.

Beyond the paper (all switchable in FilterConfig): whole-particle resampling
(``decomposition='joint'``), the rotation geometry (``rotation_update``), the
triangulated hinge track as F3's theta (``theta_source='track'``) and a peel
turning theta by the track's curvature (``theta_curvature_feedforward``). Bad
observations raise
:class:`InvalidObservation` before any particle changes; when the weights
vanish the filter re-initializes around the last good estimate and flags it.
"""

from dataclasses import dataclass, replace
import math
from typing import Mapping, Optional

import numpy as np
from scipy.special import log_ndtr

from velcro_estimator import params
from velcro_estimator.hinge_track import HingeTrack, HingeTrackConfig, triangulate_rotation
from velcro_estimator.params import param
from velcro_estimator.strap_model import (
    _DEGENERATE_EPS, Action, HX, HY, PEELING, PHI, R, right_angle_theta, STATE_DIM, THETA,
    tip_position, wrap_angle)
from velcro_estimator.theta_estimator import ThetaEstimator, ThetaFit, ThetaFitConfig, TRACK

RESAMPLING_METHODS = ('systematic', 'stratified', 'multinomial')
#: 'paper': each update resamples only its own columns (F1: phi; F2: h, r;
#: F3: theta); 'joint': every update resamples whole particles (a plain
#: bootstrap filter), so the correlations the transition creates between
#: theta and the hinge track survive the updates.
DECOMPOSITIONS = ('paper', 'joint')
#: Where F3's theta comes from: 'fit' the line/arc fit of the F2 hinge means
#: (the paper's auxiliary estimator), 'track' the smoother of the hinges
#: triangulated from rotations (hinge_track).
THETA_SOURCES = ('fit', 'track')


class InvalidObservation(ValueError):
    """An observation (tip, beta or theta) is malformed, NaN or infinite."""


class FilterNotInitialized(RuntimeError):
    """The filter was used before ``initialize`` (or ``set_particles``)."""


@dataclass(frozen=True)
class FilterConfig:
    """
    Every tunable of the particle filter, in SI units (m, rad).

    The paper's filter needs: num_particles, sigma_beta (eq. 5), sigma_tip
    (eq. 6), sigma_theta and process_theta_per_sqrt_m (eq. 7), the process noise
    of eq. (3), the prior, the F3 roughening and the health thresholds. The
    rest is beyond the paper, each with a switch or a zero that turns it off
    (:meth:`paper_exact` returns the config with all of them off):

    * ``decomposition='joint'``: every update resamples whole particles, so
      the correlation the peel transition builds between theta and the hinge
      track survives (the paper resamples only the update's own columns).
    * ``rotation_update``: after a non-peeling action the tips before and
      after are both r from the hinge and subtend the rotation there
      (:meth:`ParticleFilter.update_rotation`); the triangulated hinges feed
      ``theta_source='track'``, the bounded-curvature smoother of
      :mod:`velcro_estimator.hinge_track`, instead of the line/arc fit of the
      F2 means (``'fit'``, the paper's auxiliary estimator, ``theta_fit``).
    * ``theta_curvature_feedforward``: a peel turns theta by the curvature
      of the last theta fit times dr.
    * ``process_theta_jump_rate``: theta's process noise is a compound-Poisson
      walk (rare jumps of ``process_theta_jump`` on a slow Gaussian walk) instead
      of eq. (7)'s Gaussian walk; :meth:`paper_exact` uses the Gaussian walk of
      the same variance per metre.
    * divergence handling (``divergence_log_likelihood``, ``reinit_*``).
    * ``peel_force_bound``: the tension a peel reached bounds its peel angle
      (:meth:`ParticleFilter.update_peel_force`); the paper measures the force
      direction only.

    Every field's one-line reason is its parameter description (``param``).
    """

    num_particles: int = param(1000, 'particles N', low=2)
    sigma_beta: float = param(math.radians(1.0), 'F1 std of beta (eq. 5): the force '
                              "sensor's direction noise", low=0.0, deg=True)
    sigma_tip: float = param(0.003, 'F2 std of each tip coordinate (eq. 6) [m]', low=0.0)
    sigma_theta: float = param(math.radians(2.0), 'F3 std of the theta residual (eq. 7); the '
                               "fit's own sigma adds in quadrature", low=0.0, deg=True)
    # The process noise of a peel is a random walk along the strap: std per square
    # root of the length peeled, so a metre of strap has the same variance whatever
    # step_length (a std per metre would halve it per metre when d halves).
    process_h_per_sqrt_m: float = param(0.005, 'hinge offset normal to theta (surface shape) '
                                        '[m/m^0.5]', low=0.0)
    process_r_per_sqrt_m: float = param(0.005, 'error of the peeled amount [m/m^0.5]', low=0.0)
    process_phi_per_sqrt_m: float = param(0.05, 'phi noise [rad/m^0.5]', low=0.0)
    process_theta_per_sqrt_m: float = param(0.3, 'theta random walk of eq. (7) '
                                            '[rad/m^0.5]; with jumps, the walk between bends',
                                            low=0.0)
    process_theta_jump_rate: float = param(10.0, "bends per metre of peel: a particle's theta "
                                           'jumps with probability 1 - exp(-rate dr) (beyond '
                                           'the paper; 0: the Gaussian walk only) [1/m]',
                                           low=0.0, high=1000.0)
    process_theta_jump: float = param(math.radians(25.0), 'std of such a jump of theta',
                                      low=0.0, high=math.pi, deg=True)
    process_phi_per_rad: float = param(0.005, 'phi noise per radian of a rotation', low=0.0)
    theta_curvature_feedforward: bool = param(True, "a peel turns theta by the theta fit's "
                                              'curvature times dr (beyond the paper)')
    max_peel_per_d: float = param(5.0, "cap of a particle's dr per metre of tip motion "
                                  '(degenerate shear pulls of eq. 3)', low=0.0)
    prior_r_mean: float = param(0.10, 'prior mean of r [m] (paper: 10 cm peeled)', low=0.0)
    prior_r_std: float = param(0.02, 'prior std of r [m]', low=0.0)
    prior_r_min: float = param(0.005, 'smallest r a particle may have [m]', low=0.0)
    prior_psi_halfwidth: float = param(math.radians(70.0), 'prior theta = phi - 90 deg + '
                                       "U(-w, w): the generators' psi0 range", low=0.0,
                                       high=math.pi / 2, deg=True)
    roughening_k: float = param(0.2, 'theta roughening after F3 (Gordon et al.): k E '
                                'N^(-1/dim)', low=0.0)
    roughening_dim: int = param(STATE_DIM, 'the dim of that formula', low=1)
    roughening_min_std: float = param(math.radians(0.2), 'lower bound of the roughening std',
                                      low=0.0, deg=True)
    resampling: str = param('systematic', 'resampling scheme (systematic, stratified, '
                            'multinomial)')
    theta_fit: ThetaFitConfig = param(default_factory=ThetaFitConfig,
                                      doc="the paper's auxiliary theta estimator (line/arc "
                                      'fit of the F2 hinge means)')
    theta_fit_max_sigma: float = param(math.radians(45.0), 'F3 is skipped when the theta '
                                       'measurement is less certain', low=0.0, deg=True)
    health_low: float = param(0.1, 'health index: likelihood below this counts as bad '
                              '(paper 0.1)', low=0.0, high=1.0)
    health_high: float = param(0.9, 'health index: likelihood above this counts as good '
                               '(paper 0.9)', low=0.0, high=1.0)
    divergence_log_likelihood: float = param(-50.0, 'weights vanished when the best '
                                             'log-likelihood is below this', high=0.0)
    reinit_h_std: float = param(0.01, 're-initialization spread of h [m]', low=0.0)
    reinit_r_std: float = param(0.01, 're-initialization spread of r [m]', low=0.0)
    reinit_theta_std: float = param(math.radians(10.0), 're-initialization spread of theta',
                                    low=0.0, deg=True)
    decomposition: str = param('joint', "'paper': updates resample their own columns; "
                               "'joint': whole particles (beyond the paper)")
    rotation_update: bool = param(True, 'weight h, r by the tips before/after a rotation '
                                  '(beyond the paper)')
    rotation_sigma_tip: float = param(0.0007, 'tip noise of the rotation geometry per axis [m] '
                                      "(the tip measurement, not F2's robust sigma_tip)",
                                      low=0.0)
    rotation_sigma_dphi: float = param(math.radians(1.0), 'error of the executed rotation',
                                       low=0.0, deg=True)
    rotation_reset_log_likelihood: float = param(
        -12.5, 'no particle explains a rotation (best log-likelihood below this): re-draw '
        'h, r from the triangulation', high=0.0)
    theta_source: str = param('track', "F3's theta: 'fit' (paper: line/arc fit of F2 means) "
                              "or 'track' (smoother of triangulated hinges)")
    track_max_std: float = param(0.005, 'triangulated hinges less certain than this [m] are '
                                 'not added to the track', low=0.0)
    track: HingeTrackConfig = param(default_factory=HingeTrackConfig,
                                    doc='the bounded-curvature smoother of the hinge track')
    peel_force_bound: bool = param(False, "F1 also weights by a peel's tension: the strap "
                                   'holds no more than its peel force (beyond the paper)')
    peel_force_nominal: float = param(4.0, 'G w of the strap: its peel force at phi - theta = '
                                      '90 deg (measure it once) [N]', low=0.0)
    peel_force_log_std: float = param(0.4, "std of log(the strap's strength / nominal): "
                                      'strap to strap, along it, and the peel law', low=0.0)

    def __post_init__(self):
        """Validate every field; raise ValueError naming the field and its range."""
        def fail(name, rng):
            raise ValueError(
                f'FilterConfig.{name} must be {rng}, got {getattr(self, name)!r}')

        def real(name):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                fail(name, 'a finite real number')
            return float(v)

        def integer(name, lo):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                fail(name, f'an int >= {lo}')

        integer('num_particles', 2)
        for name in ('sigma_beta', 'sigma_tip', 'sigma_theta', 'prior_r_mean', 'max_peel_per_d',
                     'prior_r_min', 'reinit_h_std', 'reinit_r_std', 'reinit_theta_std',
                     'theta_fit_max_sigma', 'rotation_sigma_tip', 'track_max_std',
                     'peel_force_nominal', 'peel_force_log_std'):
            if not real(name) > 0.0:
                fail(name, '> 0')
        for name in ('process_h_per_sqrt_m', 'process_r_per_sqrt_m', 'process_phi_per_sqrt_m',
                     'process_theta_per_sqrt_m', 'process_theta_jump_rate', 'process_theta_jump',
                     'process_phi_per_rad', 'prior_r_std',
                     'roughening_k', 'roughening_min_std', 'rotation_sigma_dphi'):
            if not real(name) >= 0.0:
                fail(name, '>= 0')
        if not 0.0 <= real('prior_psi_halfwidth') <= math.pi / 2:
            fail('prior_psi_halfwidth', 'in [0, pi/2] rad')
        for name in ('rotation_update', 'theta_curvature_feedforward', 'peel_force_bound'):
            if not isinstance(getattr(self, name), bool):
                fail(name, 'a bool')
        integer('roughening_dim', 1)
        if self.resampling not in RESAMPLING_METHODS:
            fail('resampling', f'one of {RESAMPLING_METHODS}')
        if self.decomposition not in DECOMPOSITIONS:
            fail('decomposition', f'one of {DECOMPOSITIONS}')
        if self.theta_source not in THETA_SOURCES:
            fail('theta_source', f'one of {THETA_SOURCES}')
        if not isinstance(self.theta_fit, ThetaFitConfig):
            fail('theta_fit', 'a ThetaFitConfig')
        if not isinstance(self.track, HingeTrackConfig):
            fail('track', 'a HingeTrackConfig')
        if not 0.0 <= real('health_low') < 1.0:
            fail('health_low', 'in [0, 1)')
        if not self.health_low < real('health_high') <= 1.0:
            fail('health_high', 'in (health_low, 1]')
        if not real('divergence_log_likelihood') < 0.0:
            fail('divergence_log_likelihood', '< 0 (a log-likelihood; peak is 0)')
        if not real('rotation_reset_log_likelihood') < 0.0:
            fail('rotation_reset_log_likelihood', '< 0 (a log-likelihood; peak is 0)')

    def theta_fit_config(self) -> ThetaFitConfig:
        """Return the settings of the auxiliary theta estimator (``theta_fit``)."""
        return self.theta_fit

    def paper_exact(self) -> 'FilterConfig':
        """
        Return this config with every addition beyond the paper switched off.

        The theta jumps become the paper's Gaussian walk of the same variance per metre.
        """
        walk = math.sqrt(self.process_theta_per_sqrt_m ** 2
                         + self.process_theta_jump_rate * self.process_theta_jump ** 2)
        return replace(self, decomposition='paper', rotation_update=False, theta_source='fit',
                       process_theta_per_sqrt_m=walk, process_theta_jump_rate=0.0,
                       theta_curvature_feedforward=False, peel_force_bound=False,
                       theta_fit=replace(self.theta_fit, decay_length=0.0, noise_scale=0.0),
                       theta_fit_max_sigma=math.pi)

    @classmethod
    def from_mapping(cls, values: Mapping, source: str = 'parameters') -> 'FilterConfig':
        """Build a config from ROS parameter names (``_deg`` keys, dotted groups)."""
        return params.from_params(cls, dict(values), source=source)

    @classmethod
    def from_yaml(cls, path: str, node: str = 'velcro_estimator') -> 'FilterConfig':
        """Read a ROS 2 parameter file (``node: ros__parameters: {...}``)."""
        return params.load(cls, path, [node], only_known=False)


@dataclass(frozen=True)
class UpdateInfo:
    """
    Diagnostics of one measurement update.

    kind: 'beta' (F1), 'tip' (F2) or 'theta' (F3).
    ess: effective sample size 1 / sum(w^2) of the normalized weights
      (before resampling); ess_fraction = ess / N.
    max_log_likelihood: best particle's log-likelihood (0 at zero innovation).
    log_evidence: log of the mean likelihood (log-sum-exp - log N).
    health_index: z of this update (F1) or the current z.
    diverged / reinitialized: the weights vanished and the filter was
      re-initialized around the last good estimate.
    """

    kind: str
    ess: float
    ess_fraction: float
    max_log_likelihood: float
    log_evidence: float
    health_index: float
    diverged: bool = False
    reinitialized: bool = False


@dataclass(frozen=True)
class Estimate:
    """
    Summary of the particle cloud.

    mean, std: (5,) in the column order HX, HY, THETA, PHI, R; angles use the
      circular mean and the circular std sqrt(-2 ln Rbar).
    health_index: z from the last F1 update.
    ess: ESS of the last update. num_particles: N.
    diverged, reinitialized: an update since the last ``predict`` found the
      weights vanished / the filter re-initialized (see ParticleFilter).
    num_reinitializations: total count since ``initialize``.
    theta_fit: the last auxiliary theta fit (or None).
    """

    mean: np.ndarray
    std: np.ndarray
    health_index: float
    ess: float
    num_particles: int
    diverged: bool
    reinitialized: bool
    num_reinitializations: int = 0
    theta_fit: Optional[ThetaFit] = None

    @property
    def hinge(self) -> np.ndarray:
        """Return the mean hinge position (2,)."""
        return self.mean[[HX, HY]]

    @property
    def theta(self) -> float:
        """Return the circular mean of the surface angle (rad)."""
        return float(self.mean[THETA])

    @property
    def phi(self) -> float:
        """Return the circular mean of the peeled-part angle (rad)."""
        return float(self.mean[PHI])

    @property
    def r(self) -> float:
        """Return the mean peeled length (m)."""
        return float(self.mean[R])


# --------------------------------------------------------------------------- pure helpers


def normalize_log_weights(log_w):
    """
    Normalize log-weights with log-sum-exp.

    Returns ``(w, log_sum)``: the normalized weights (sum 1) and
    log(sum(exp(log_w))). When every log-weight is -inf (or any is NaN)
    ``w`` is None and ``log_sum`` is -inf: the weights vanished.
    """
    log_w = np.asarray(log_w, dtype=float)
    m = log_w.max()
    if not np.isfinite(m):
        return None, -math.inf
    w = np.exp(log_w - m)
    s = float(w.sum())
    w /= s
    return w, m + math.log(s)


def effective_sample_size(w) -> float:
    """Return ESS = 1 / sum(w^2) of normalized weights."""
    w = np.asarray(w, dtype=float)
    return float(1.0 / np.dot(w, w))


def systematic_resample(w, rng: np.random.Generator) -> np.ndarray:
    """
    Systematic resampling: one uniform offset u, positions (u + j) / N.

    ``w`` are normalized weights; returns N sorted indices: particle i gets
    as many copies as there are positions in [c_{i-1}, c_i) of the cumulative
    weights (unbiased: the expected number of copies is N w_i). Computed in
    O(N) from the counts ceil(N c_i - u) instead of a binary search.
    """
    n = len(w)
    u = rng.random()
    c = np.cumsum(w)
    c *= n
    c -= u
    # N c_i - u > -1, so the counts are >= 0; rounding may push them past N.
    counts = np.ceil(c, out=c).astype(np.int64)
    np.minimum(counts, n, out=counts)
    counts[-1] = n
    copies = counts.copy()
    copies[1:] -= counts[:-1]
    return np.repeat(np.arange(n), copies)


def stratified_resample(w, rng: np.random.Generator) -> np.ndarray:
    """Stratified resampling: one uniform draw in each of N equal strata."""
    n = len(w)
    positions = (rng.random(n) + np.arange(n)) / n
    return _search(w, positions)


def multinomial_resample(w, rng: np.random.Generator) -> np.ndarray:
    """Multinomial resampling: N independent draws from the weights."""
    n = len(w)
    positions = np.sort(rng.random(n))
    return _search(w, positions)


def _search(w, positions) -> np.ndarray:
    cs = np.cumsum(w)
    cs[-1] = 1.0
    idx = np.searchsorted(cs, positions, side='right')
    np.minimum(idx, len(w) - 1, out=idx)
    return idx


_RESAMPLERS = {
    'systematic': systematic_resample,
    'stratified': stratified_resample,
    'multinomial': multinomial_resample,
}


def resample(w, rng: np.random.Generator, method: str = 'systematic') -> np.ndarray:
    """Resample indices from normalized weights with the named method."""
    try:
        return _RESAMPLERS[method](w, rng)
    except KeyError:
        raise ValueError(f'unknown resampling method {method!r}') from None


def health_index_from_likelihood(lik, low: float = 0.1, high: float = 0.9) -> float:
    """
    Health index z of the paper: frac(lik < low) - frac(lik > high), clipped at 0.

    ``lik`` must be each particle's *unnormalized* Gaussian likelihood of the
    latest beta, exp(-innovation^2 / (2 sigma_1^2)), which is 1 at zero
    innovation. This is the normalization the paper's thresholds 0.1 / 0.9
    can refer to: sum-normalized weights of N > 10 particles are all < 0.1,
    which would make z = 1 always and the index meaningless. Thus z is the
    share of particles whose predicted phi is more than ~2.1 sigma_1 away from
    the measurement minus the share within ~0.46 sigma_1.
    """
    lik = np.asarray(lik, dtype=float)
    n = lik.size
    z = (np.count_nonzero(lik < low) - np.count_nonzero(lik > high)) / n
    return float(max(z, 0.0))


def _mean_sin_cos(a, axis):
    """Return the means of sin and cos of angles (rad): the mean resultant vector."""
    a = np.asarray(a)
    # Sums over the count: np.mean's operations, without its dispatch (~3 us a call).
    n = a.size if axis is None else a.shape[axis]
    return np.sin(a).sum(axis=axis) / n, np.cos(a).sum(axis=axis) / n


def circular_mean(a, axis=0):
    """Return the circular mean of angles (rad)."""
    return np.arctan2(*_mean_sin_cos(a, axis))


def circular_std(a, axis=0):
    """Return the circular standard deviation sqrt(-2 ln Rbar) of angles (rad)."""
    return circular_mean_std(a, axis)[1]


def circular_mean_std(a, axis=0):
    """Return the circular mean and std of angles (rad), from one sin/cos evaluation."""
    s, c = _mean_sin_cos(a, axis)
    rbar = np.minimum(np.maximum(np.hypot(s, c), 1e-300), 1.0)
    return np.arctan2(s, c), np.sqrt(-2.0 * np.log(rbar))


def _finite_scalar(value, what: str) -> float:
    if type(value) is float:
        if math.isfinite(value):
            return value
        raise InvalidObservation(f'{what} must be finite, got {value!r}')
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidObservation(f'{what} must be a real number, got {value!r}') from None
    if arr.size != 1:
        raise InvalidObservation(f'{what} must be a scalar, got shape {arr.shape}')
    v = float(arr.reshape(()))
    if not math.isfinite(v):
        raise InvalidObservation(f'{what} must be finite, got {v!r}')
    return v


def _finite_tip(tip) -> np.ndarray:
    try:
        arr = np.asarray(tip, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidObservation(f'tip must be a pair of reals, got {tip!r}') from None
    if arr.shape != (2,):
        raise InvalidObservation(f'tip must have shape (2,), got {arr.shape}')
    if not np.isfinite(arr).all():
        raise InvalidObservation(f'tip must be finite, got {arr.tolist()!r}')
    return arr


# --------------------------------------------------------------------------- the filter


class ParticleFilter:
    """Particle filter F with the decomposition F1 / F2 / F3 of the paper."""

    def __init__(self, config: Optional[FilterConfig] = None,
                 rng: Optional[np.random.Generator] = None):
        """Create an uninitialized filter; ``rng`` is required (never the global RNG)."""
        if config is None:
            config = FilterConfig()
        if not isinstance(config, FilterConfig):
            raise TypeError('config must be a FilterConfig')
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator (inject a seeded one)')
        self.config = config
        self.rng = rng
        self._X = None
        self._theta_estimator = ThetaEstimator(config.theta_fit_config())
        self._track = HingeTrack(config.track)
        self._last_fit = None
        self._health = 0.0
        self._reset_episode_state()

    def _reset_episode_state(self) -> None:
        """Reset the per-episode bookkeeping (flags, counters)."""
        self._ess = float(self.config.num_particles)
        self._diverged = False
        self._reinitialized = False
        self._num_reinit = 0
        self._peeled_since_tip = True
        self._peeled_since_track = True
        self._last_tip = None
        self.last_weights = None

    # ------------------------------------------------------------------ properties

    @property
    def initialized(self) -> bool:
        """Return True once the particles exist."""
        return self._X is not None

    @property
    def num_particles(self) -> int:
        """Return the number of particles N."""
        return self.config.num_particles

    @property
    def particles(self) -> np.ndarray:
        """Return a read-only (N, 5) view of the particles."""
        self._require()
        view = self._X.view()
        view.flags.writeable = False
        return view

    @property
    def last_tip(self) -> Optional[np.ndarray]:
        """Return the last remembered taut tip observation (2,), or None."""
        return None if self._last_tip is None else self._last_tip.copy()

    def remember_tip(self, tip) -> None:
        """Remember a taut tip observation (the start of the next action); None forgets."""
        self._last_tip = None if tip is None else _finite_tip(tip).copy()

    @property
    def health_index(self) -> float:
        """Health index z from the last F1 update (see health_index_from_likelihood)."""
        return self._health

    @property
    def theta_estimator(self) -> ThetaEstimator:
        """Return the auxiliary theta estimator (it holds the hinge history)."""
        return self._theta_estimator

    @property
    def last_theta_fit(self) -> Optional[ThetaFit]:
        """Return the last auxiliary theta fit, or None."""
        return self._last_fit

    def _require(self):
        if self._X is None:
            raise FilterNotInitialized('call ParticleFilter.initialize(tip, beta) first')

    # ------------------------------------------------------------------ initialization

    def initialize(self, tip, beta) -> None:
        """
        Draw the particles from the first observation and the priors.

        phi ~ beta - pi + N(0, sigma_beta^2), r ~ N(prior_r_mean, prior_r_std^2)
        (at least prior_r_min), H = tip - r u(phi) (consistent with eq. 6) and
        theta = phi - pi/2 + U(-prior_psi_halfwidth, prior_psi_halfwidth).
        """
        tip = _finite_tip(tip)
        beta = _finite_scalar(beta, 'beta')
        cfg = self.config
        n = cfg.num_particles
        rng = self.rng
        X = np.empty((n, STATE_DIM), order='F')
        phi = wrap_angle(beta - math.pi + cfg.sigma_beta * rng.standard_normal(n))
        r = np.maximum(cfg.prior_r_mean + cfg.prior_r_std * rng.standard_normal(n),
                       cfg.prior_r_min)
        X[:, PHI] = phi
        X[:, R] = r
        X[:, HX] = tip[0] - r * np.cos(phi)
        X[:, HY] = tip[1] - r * np.sin(phi)
        hw = cfg.prior_psi_halfwidth
        X[:, THETA] = wrap_angle(right_angle_theta(phi) + rng.uniform(-hw, hw, n))
        self._X = X
        self._theta_estimator.reset()
        self._track.reset()
        self._last_fit = None
        innov = wrap_angle(beta - X[:, PHI] - math.pi) / cfg.sigma_beta
        self._health = health_index_from_likelihood(
            np.exp(-0.5 * innov * innov), cfg.health_low, cfg.health_high)
        self._reset_episode_state()
        self._last_tip = tip.copy()

    def reinitialize_about(self, tip, beta) -> None:
        """
        Re-draw the particles about the last estimate, widened, from a new taut tip and beta.

        After a tension lost away from the strap's end and found again by a pull
        along the strap (the strap slipped in the gripper, or went slack further
        than the force loop's pull-out): the hinge has not moved, but the tip has.
        phi ~ beta - pi + N(0, sigma_beta^2) as at ``initialize``, r about the
        distance from the tip to the mean hinge, and theta about its mean, both
        with the cloud's spread widened by the ``reinit_*`` spreads in quadrature;
        H = tip - r u(phi) (eq. 6).  The surface history (theta estimator, hinge
        track) is kept: the strap lies where it lay.
        """
        self._require()
        tip = _finite_tip(tip)
        beta = _finite_scalar(beta, 'beta')
        cfg = self.config
        rng = self.rng
        est = self.estimate()
        n = cfg.num_particles
        r_mean = float(np.hypot(*(tip - est.hinge)))
        r_std = float(np.linalg.norm([est.std[HX], est.std[HY], est.std[R], cfg.reinit_r_std]))
        theta_std = math.hypot(est.std[THETA], cfg.reinit_theta_std)
        X = np.empty((n, STATE_DIM), order='F')
        phi = wrap_angle(beta - math.pi + cfg.sigma_beta * rng.standard_normal(n))
        r = np.maximum(r_mean + r_std * rng.standard_normal(n), cfg.prior_r_min)
        X[:, PHI] = phi
        X[:, R] = r
        X[:, HX] = tip[0] - r * np.cos(phi)
        X[:, HY] = tip[1] - r * np.sin(phi)
        X[:, THETA] = wrap_angle(est.mean[THETA] + theta_std * rng.standard_normal(n))
        self._X = X
        self._diverged = False
        self._reinitialized = True
        self._num_reinit += 1
        self._peeled_since_tip = True
        self._peeled_since_track = True
        self._last_tip = tip.copy()

    def set_particles(self, X) -> None:
        """Replace the particles by a finite (N, 5) array (tests, warm starts)."""
        X = np.array(X, dtype=float, order='F')
        if X.shape != (self.config.num_particles, STATE_DIM):
            raise ValueError(
                f'particles must have shape ({self.config.num_particles}, 5), got {X.shape}')
        if not np.all(np.isfinite(X)):
            raise ValueError('particles must be finite')
        if np.any(X[:, R] <= 0.0):
            raise ValueError('particles must have r > 0')
        self._X = X

    # ------------------------------------------------------------------ prediction

    def predict(self, action: Action) -> None:
        """
        Propagate the particles through the action plus process noise.

        Peeling (s = 0): the exact closed form of eq. (3) per particle; then
        Gaussian noise on h, r, phi and theta with std proportional to each
        particle's peeled length dr (theta: the random walk of eq. 7).
        Non-peeling (s = 1): phi += dphi + N(0, (process_phi_per_rad |dphi|)^2).
        Resets the per-step ``diverged`` / ``reinitialized`` flags.
        """
        self._require()
        if not isinstance(action, Action):
            raise TypeError('action must be a strap_model.Action')
        self._diverged = False
        self._reinitialized = False
        cfg = self.config
        X = self._X
        n = X.shape[0]
        if action.s == PEELING:
            self._peeled_since_tip = True
            self._peeled_since_track = True
            self._X = self._predict_peel(X, action.alpha, action.d)
        else:
            std = cfg.process_phi_per_rad * abs(action.dphi)
            noise = self.rng.standard_normal(n)
            X[:, PHI] = wrap_angle(X[:, PHI] + action.dphi + std * noise)

    def _predict_peel(self, X, alpha, d):
        """Vectorized eq. (3) (as strap_model.peel_transition) plus process noise."""
        cfg = self.config
        n = X.shape[0]
        th = X[:, THETA]
        ph = X[:, PHI]
        r = X[:, R]
        cth = np.cos(th)
        sth = np.sin(th)
        vx = np.cos(ph)
        vx *= r
        vx += d * math.cos(alpha)
        vy = np.sin(ph)
        vy *= r
        vy += d * math.sin(alpha)
        num = vx * vx
        num += vy * vy
        num -= r * r
        den = vx * cth
        den += vy * sth
        den += r
        den *= 2.0
        ok = den > _DEGENERATE_EPS * 2.0 * (r + d)
        if ok.all():
            dr = num / den
        else:
            dr = np.where(ok, num / np.where(ok, den, 1.0), 0.0)
        np.maximum(dr, 0.0, out=dr)  # np.clip's dispatch costs more than the two passes
        np.minimum(dr, cfg.max_peel_per_d * d, out=dr)
        # Four noise rows: peeled amount (moves H along theta and r together,
        # the strap is inextensible), hinge offset normal to theta, theta, phi.
        noise = self.rng.standard_normal((4, n))
        out = np.empty((n, STATE_DIM), order='F')
        phi = np.arctan2(vy - dr * sth, vx - dr * cth)
        step = np.sqrt(dr)
        phi += (cfg.process_phi_per_sqrt_m * step) * noise[3]
        out[:, PHI] = wrap_angle(phi)
        ds = (cfg.process_r_per_sqrt_m * step) * noise[0]
        ds += dr
        np.maximum(ds, 0.0, out=ds)
        dn = (cfg.process_h_per_sqrt_m * step) * noise[1]
        out[:, HX] = X[:, HX] + ds * cth - dn * sth
        out[:, HY] = X[:, HY] + ds * sth + dn * cth
        out[:, R] = r + ds
        theta = (cfg.process_theta_per_sqrt_m * step) * noise[2]
        if cfg.process_theta_jump_rate > 0.0:
            # Bends are rare and sudden: a compound-Poisson walk keeps the particles
            # of a straight strap together (a Gaussian walk of the same variance
            # spreads all of them) while some always follow a bend.
            jump = self.rng.random(n) < -np.expm1(-cfg.process_theta_jump_rate * dr)
            theta += np.where(jump, cfg.process_theta_jump * self.rng.standard_normal(n), 0.0)
        theta += th
        fit = self._last_fit
        if cfg.theta_curvature_feedforward and fit is not None and fit.curvature:
            theta += fit.curvature * dr
        out[:, THETA] = wrap_angle(theta)
        return out

    # ------------------------------------------------------------------ updates

    def update_beta(self, beta, extra_std: float = 0.0) -> UpdateInfo:
        """
        F1, eq. (5): weight by beta, resample the phi column only.

        ``extra_std`` [rad] (beyond the paper): this measurement's own noise, in
        quadrature with sigma_1 (e.g. a dwell's standard error at a low tension).
        Also computes the health index z from the unnormalized likelihoods
        (peak 1) of the predicted particles, before resampling.
        """
        beta = _finite_scalar(beta, 'beta')
        extra_std = _finite_scalar(extra_std, 'extra_std')
        self._require()
        cfg = self.config
        X = self._X
        innov = wrap_angle(beta - math.pi - X[:, PHI])
        innov *= 1.0 / math.hypot(cfg.sigma_beta, extra_std)
        log_lik = innov * innov
        log_lik *= -0.5
        # Unnormalized Gaussian likelihood, peak 1 at zero innovation: the
        # normalization of the health index thresholds (see
        # health_index_from_likelihood).
        lik = np.exp(log_lik)
        self._health = health_index_from_likelihood(lik, cfg.health_low, cfg.health_high)
        w, lse, max_ll = self._normalize(log_lik, lik)
        if w is None:
            self._reinit_beta(beta)
            return self._info('beta', max_ll, lse, diverged=True)
        idx = resample(w, self.rng, cfg.resampling)
        self._resample_columns(idx, (PHI,))
        return self._info('beta', max_ll, lse)

    @property
    def sigma_beta(self) -> float:
        """Return the sigma_1 of eq. (5)."""
        return self.config.sigma_beta

    def update_tip(self, tip) -> UpdateInfo:
        """
        F2, eq. (6): weight by the tip, resample h_x, h_y and r jointly.

        phi and theta are untouched. The resulting hinge estimate (mean of
        the particles' H) is appended to the auxiliary theta estimator.
        """
        tip = _finite_tip(tip)
        self._require()
        cfg = self.config
        X = self._X
        r = X[:, R]
        c, s = np.cos(X[:, PHI]), np.sin(X[:, PHI])
        ex = tip[0] - X[:, HX] - r * c
        ey = tip[1] - X[:, HY] - r * s
        log_lik = (ex * ex + ey * ey) * (-0.5 / cfg.sigma_tip ** 2)
        w, lse, max_ll = self._normalize(log_lik)
        if w is None:
            self._reinit_tip(tip)
            info = self._info('tip', max_ll, lse, diverged=True)
        else:
            idx = resample(w, self.rng, cfg.resampling)
            self._resample_columns(idx, (HX, HY, R))
            info = self._info('tip', max_ll, lse)
        X = self._X
        self._theta_estimator.add(np.mean(X[:, [HX, HY]], axis=0), None,
                                  replace=not self._peeled_since_tip, s=float(np.mean(X[:, R])))
        self._peeled_since_tip = False
        return info

    def update_theta(self, theta_obs, sigma) -> UpdateInfo:
        """
        F3, eq. (7): weight theta by N(theta_obs, sigma^2 + sigma_theta^2), resample theta.

        Then roughen theta (Gordon et al.): add N(0, s^2) with
        s = max(roughening_k * E * N^(-1/roughening_dim), roughening_min_std),
        E the range of the resampled theta around its circular mean.
        """
        theta_obs = _finite_scalar(theta_obs, 'theta_obs')
        sigma = _finite_scalar(sigma, 'sigma')
        if sigma < 0.0:
            raise InvalidObservation(f'sigma must be >= 0, got {sigma!r}')
        self._require()
        cfg = self.config
        X = self._X
        std = math.sqrt(sigma * sigma + cfg.sigma_theta ** 2)
        innov = wrap_angle(X[:, THETA] - theta_obs) * (1.0 / std)
        log_lik = -0.5 * innov * innov
        w, lse, max_ll = self._normalize(log_lik)
        if w is None:
            self._reinit_theta(theta_obs, std)
            return self._info('theta', max_ll, lse, diverged=True)
        idx = resample(w, self.rng, cfg.resampling)
        self._resample_columns(idx, (THETA,))
        X = self._X
        theta = X[:, THETA]
        center = float(circular_mean(theta))
        dev = wrap_angle(theta - center)
        spread = float(np.max(dev) - np.min(dev))
        n = X.shape[0]
        s = max(cfg.roughening_k * spread * n ** (-1.0 / cfg.roughening_dim),
                cfg.roughening_min_std)
        X[:, THETA] = wrap_angle(theta + s * self.rng.standard_normal(n))
        return self._info('theta', max_ll, lse)

    def update_rotation(self, tip_before, tip_after, dphi,
                        dphi_std: Optional[float] = None) -> Optional[UpdateInfo]:
        """
        Weight by the geometry of a rotation about the hinge (beyond the paper).

        A non-peeling action rotates the taut strap about the hinge, so the
        tips observed before and after it, t0 and t1, both lie at distance r
        from H and subtend the executed angle dphi there: three constraints
        on (h_x, h_y, r) that do not involve phi (the chord is 2 r
        sin(|dphi| / 2), the hinge lies on the chord's perpendicular
        bisector). Residuals: |t0 - H| - r and |t1 - H| - r (std
        ``rotation_sigma_tip``) and r times the angle error (std
        sqrt(2 sigma_tip^2 + (r sigma_dphi)^2)), and the triangulated hinge
        enters the hinge track with the same angle error: sigma_dphi is
        ``dphi_std``, the executed angle's measured error (inf: unknown). None:
        an ideal execution turned the commanded angle, exact for the
        triangulation and ``rotation_sigma_dphi`` in the likelihood. Resamples
        h and r (whole particles with the joint decomposition). Returns None
        for a zero rotation (no information).
        """
        t0 = _finite_tip(tip_before)
        t1 = _finite_tip(tip_after)
        dphi = _finite_scalar(dphi, 'dphi')
        self._require()
        if dphi == 0.0:
            return None
        cfg = self.config
        sigma_dphi = cfg.rotation_sigma_dphi if dphi_std is None else float(dphi_std)
        if not sigma_dphi >= 0.0:
            raise InvalidObservation(f'dphi_std must be >= 0 (inf: unknown), got {dphi_std!r}')
        tri = triangulate_rotation(t0, t1, dphi, cfg.rotation_sigma_tip,
                                   0.0 if dphi_std is None else sigma_dphi)
        X = self._X
        r = X[:, R]
        ax, ay = t0[0] - X[:, HX], t0[1] - X[:, HY]
        bx, by = t1[0] - X[:, HX], t1[1] - X[:, HY]
        e0 = np.hypot(ax, ay) - r
        e1 = np.hypot(bx, by) - r
        ang = wrap_angle(np.arctan2(ax * by - ay * bx, ax * bx + ay * by) - dphi)
        var_t = cfg.rotation_sigma_tip ** 2
        log_lik = -0.5 * (e0 * e0 + e1 * e1) / var_t
        if math.isfinite(sigma_dphi):
            ea = r * ang
            log_lik -= 0.5 * ea * ea / (2.0 * var_t + (sigma_dphi * r) ** 2)
        if tri is not None and tri.hinge_std <= cfg.track_max_std:
            self._track.add(tri.r, tri.hinge, tri.hinge_std,
                            same_hinge=not self._peeled_since_track)
            self._peeled_since_track = False
        w, lse, max_ll = self._normalize(log_lik)
        if w is None or max_ll < cfg.rotation_reset_log_likelihood:
            if tri is None or tri.hinge_std > cfg.track_max_std:
                return self._info('rotation', max_ll, lse)
            # No particle explains the rotation: re-draw h, r (and phi) from the
            # triangulation, keeping each particle's theta.
            self._reset_from_triangulation(tri, t0, t1, dphi)
            return self._info('rotation', max_ll, lse, diverged=True)
        idx = resample(w, self.rng, cfg.resampling)
        self._resample_columns(idx, (HX, HY, R))
        return self._info('rotation', max_ll, lse)

    def update_peel_force(self, tension: float) -> Optional[UpdateInfo]:
        """
        Weight by the tension a peel reached: no more than the peel force (beyond the paper).

        A strap holds up to its peel force and then peels, so a peel that
        reached tension T bounds the peel force F(psi) = S G w / (1 + cos psi)
        (Kendall's thin-film law, psi = phi - theta after the peel) from below:
        the likelihood is P(S >= T (1 + cos psi) / (G w)) for a log-normal
        strength S (``peel_force_log_std``).  The bound only speaks where the
        nominal strap cannot hold T at psi <= 90 deg (T > G w exp(2 std)): a
        strap's unknown strength is shared by all its peels, so weaker
        tensions, repeated peel after peel, would bias theta rather than inform
        it.  There psi is steep, and the law's slope pins it to a few degrees.
        Resamples theta (whole particles with the joint decomposition);
        None when off, uninformative or vanished.
        """
        tension = _finite_scalar(tension, 'tension')
        self._require()
        cfg = self.config
        if not cfg.peel_force_bound or tension <= cfg.peel_force_nominal * math.exp(
                2.0 * cfg.peel_force_log_std):
            return None
        X = self._X
        denominator = np.maximum(1.0 + np.cos(X[:, PHI] - X[:, THETA]), 1e-9)
        z = (math.log(cfg.peel_force_nominal / tension) - np.log(denominator)) \
            / cfg.peel_force_log_std
        w, lse, max_ll = self._normalize(log_ndtr(z))
        if w is None:
            return None
        idx = resample(w, self.rng, cfg.resampling)
        self._resample_columns(idx, (THETA,))
        return self._info('peel_force', max_ll, lse)

    def _reset_from_triangulation(self, tri, t0, t1, dphi) -> None:
        """Draw H, r from a triangulation's spread; phi points at the newest tip."""
        X = self._X
        n = X.shape[0]
        rng = self.rng
        chord = t1 - t0
        c = float(np.hypot(chord[0], chord[1]))
        normal = np.array([-chord[1], chord[0]]) / c
        along = chord / c
        sign = 1.0 if dphi > 0.0 else -1.0
        r = np.maximum(tri.r + tri.r_std * rng.standard_normal(n), 0.5 * c + 1e-6)
        off = self.config.rotation_sigma_tip / math.sqrt(2.0) * rng.standard_normal(n)
        mid = 0.5 * (t0 + t1)
        depth = np.sqrt(np.maximum(r * r - 0.25 * c * c, 0.0))
        X[:, HX] = mid[0] + sign * depth * normal[0] + off * along[0]
        X[:, HY] = mid[1] + sign * depth * normal[1] + off * along[1]
        X[:, R] = r
        X[:, PHI] = np.arctan2(t1[1] - X[:, HY], t1[0] - X[:, HX])

    def _resample_columns(self, idx: np.ndarray, columns) -> None:
        """Copy the resampled rows of ``columns`` (of every column when 'joint')."""
        X = self._X
        if self.config.decomposition == 'joint':
            # The rows of the column-major X, gathered as the columns of X.T: the
            # result stays column-major, ~5x faster than np.asfortranarray(X[idx]).
            self._X = X.T.take(idx, axis=1).T
            return
        for c in columns:
            X[:, c] = X[idx, c]

    def run_theta_estimator(self) -> Optional[UpdateInfo]:
        """
        Fit theta on the hinge history (line/arc) and run F3 with it.

        Returns None (and changes no particle) when the history has fewer
        than 2 usable hinge estimates or the fit's sigma exceeds
        ``theta_fit_max_sigma`` (an uninformative fit would only add noise,
        and repeated fits of overlapping histories are not independent).
        """
        self._require()
        if self.config.theta_source == 'track':
            tf = self._track.fit(float(np.mean(self._X[:, R])))
            if tf is None:
                return None
            fit = ThetaFit(theta=tf.theta, sigma=tf.sigma, model=TRACK, residual=0.0,
                           kappa=tf.curvature)
        else:
            hinge = np.mean(self._X[:, [HX, HY]], axis=0)
            fit = self._theta_estimator.fit(hinge)
        if fit is None:
            return None
        self._last_fit = fit
        if fit.sigma > self.config.theta_fit_max_sigma:
            return None
        return self.update_theta(fit.theta, fit.sigma)

    def step(self, action: Action, beta, tip=None) -> UpdateInfo:
        """
        Predict with the action, then F1 (and F2 when a tip is given).

        Per the paper, pass the tip only after non-peeling actions. All
        observations are validated before the particles change.
        """
        beta = _finite_scalar(beta, 'beta')
        if tip is not None:
            tip = _finite_tip(tip)
        self.predict(action)
        info = self.update_beta(beta)
        if tip is not None:
            info = self.update_tip(tip)
        return info

    # ------------------------------------------------------------------ estimate

    def estimate(self) -> Estimate:
        """Summarize the (equally weighted) particles."""
        self._require()
        X = self._X
        n = X.shape[0]
        # np.mean and np.std(X, axis=0): the same operations, with the mean computed once.
        mean = X.sum(axis=0) / n
        centred = X - mean
        centred *= centred
        std = np.sqrt(centred.sum(axis=0) / n)
        mean[[THETA, PHI]], std[[THETA, PHI]] = circular_mean_std(X[:, [THETA, PHI]], axis=0)
        return Estimate(mean=mean, std=std, health_index=self._health, ess=self._ess,
                        num_particles=n, diverged=self._diverged,
                        reinitialized=self._reinitialized,
                        num_reinitializations=self._num_reinit, theta_fit=self._last_fit)

    # ------------------------------------------------------------------ internals

    def _normalize(self, log_lik, lik=None):
        """
        Normalize log-likelihoods; (None, -inf, max) when the weights vanished.

        The weights have vanished when the best particle's log-likelihood is
        below ``divergence_log_likelihood`` (or is not finite). Otherwise
        w = exp(log_lik - max) / sum, computed with log-sum-exp; when ``lik``
        = exp(log_lik) is given it is reused (no underflow problem: its peak
        is >= exp(divergence_log_likelihood)).
        """
        max_ll = float(log_lik.max())
        if not max_ll >= self.config.divergence_log_likelihood:
            self.last_weights = None
            return None, -math.inf, max_ll
        if lik is not None and max_ll > -700.0:
            total = float(lik.sum())
            w = lik / total
            lse = math.log(total)
        else:
            w, lse = normalize_log_weights(log_lik)
        self.last_weights = w
        self._ess = effective_sample_size(w)
        return w, lse, max_ll

    def _info(self, kind, max_ll, lse, diverged=False) -> UpdateInfo:
        n = self._X.shape[0]
        if diverged:
            self._diverged = True
            self._reinitialized = True
            self._num_reinit += 1
            self._ess = 0.0
        log_ev = lse - math.log(n) if math.isfinite(lse) else -math.inf
        return UpdateInfo(kind=kind, ess=self._ess, ess_fraction=self._ess / n,
                          max_log_likelihood=max_ll, log_evidence=log_ev,
                          health_index=self._health, diverged=diverged,
                          reinitialized=diverged)

    def _mean_state(self) -> np.ndarray:
        X = self._X
        m = np.mean(X, axis=0)
        m[[THETA, PHI]] = circular_mean(X[:, [THETA, PHI]], axis=0)
        return m

    def _reinit_beta(self, beta: float) -> None:
        """Re-draw around the last good estimate, with phi from the current beta."""
        cfg = self.config
        rng = self.rng
        X = self._X
        n = X.shape[0]
        m = self._mean_state()
        tip = np.mean(tip_position(X), axis=0)
        phi = wrap_angle(beta - math.pi + cfg.sigma_beta * rng.standard_normal(n))
        r = np.maximum(m[R] + cfg.reinit_r_std * rng.standard_normal(n), cfg.prior_r_min)
        X[:, PHI] = phi
        X[:, R] = r
        X[:, HX] = tip[0] - r * np.cos(phi)
        X[:, HY] = tip[1] - r * np.sin(phi)
        X[:, THETA] = wrap_angle(m[THETA] + cfg.reinit_theta_std * rng.standard_normal(n))

    def _reinit_tip(self, tip: np.ndarray) -> None:
        """Re-draw h and r around the last good r, consistent with the current tip."""
        cfg = self.config
        X = self._X
        n = X.shape[0]
        m = self._mean_state()
        r = np.maximum(m[R] + cfg.reinit_r_std * self.rng.standard_normal(n), cfg.prior_r_min)
        X[:, R] = r
        X[:, HX] = tip[0] - r * np.cos(X[:, PHI])
        X[:, HY] = tip[1] - r * np.sin(X[:, PHI])

    def _reinit_theta(self, theta_obs: float, std: float) -> None:
        """Re-draw theta around the auxiliary observation."""
        X = self._X
        n = X.shape[0]
        X[:, THETA] = wrap_angle(theta_obs + std * self.rng.standard_normal(n))
