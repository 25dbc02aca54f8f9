# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
One filter step after an executed primitive: predict, then the requested updates.

This is the estimator's half of the closed loop of Algorithm 1 and the one
place that maps the planner's update list onto the filter, so the evaluation
(:mod:`velcro_eval.episode`) and the estimator node run the same code:

* predict with the executed action (eq. 3 for a peel, a rotation about the
  hinge otherwise);
* ``F1`` (eq. 5, beta) and ``F2`` (eq. 6, tip) only when the strap was taut at
  the observation -- a slack strap's force direction says nothing about phi;
* ``F3`` (eq. 7) after the auxiliary theta estimator when asked;
* after a non-peeling action with ``F2`` listed, the rotation geometry
  (:meth:`ParticleFilter.update_rotation`, beyond the paper, switched by
  ``FilterConfig.rotation_update``): the filter remembers the last taut tip,
  which is where the rotation started.
"""

from dataclasses import dataclass, replace
from typing import Optional, Sequence

import numpy as np

from velcro_estimator.particle_filter import Estimate, ParticleFilter
from velcro_estimator.strap_model import Action

F1, F2, F3 = 'F1', 'F2', 'F3'
UPDATES = (F1, F2, F3)


@dataclass(frozen=True, eq=False)
class StepObservation:
    """
    The observation at the end of a primitive: tip (2,) [m], beta [rad], taut.

    ``executed_dphi`` [rad]: the angle a rotation actually turned about the
    hinge, measured from its tip path
    (:func:`velcro_estimator.hinge_track.rotation_from_path`); None: the
    commanded angle (the ideal execution about the true hinge).
    ``executed_dphi_std`` [rad]: that angle's standard error (inf: unknown, e.g.
    a path that was no circle); None: an ideal execution
    (:meth:`velcro_estimator.particle_filter.ParticleFilter.update_rotation`).
    ``peel_tension`` [N]: the tension a peel reached (its path's 90th
    percentile), for F1's peel-force bound; None: not measured.
    ``beta_std`` [rad]: the standard error of this beta beyond sigma_1 (the
    dwell's white noise over its tension); 0: none.
    """

    tip: np.ndarray
    beta: float
    taut: bool = True
    executed_dphi: Optional[float] = None
    beta_std: float = 0.0
    executed_dphi_std: Optional[float] = None
    peel_tension: Optional[float] = None


def check_updates(updates: Sequence[str]) -> tuple:
    """Return ``updates`` as a tuple, or raise ValueError naming an unknown entry."""
    updates = tuple(updates)
    for name in updates:
        if name not in UPDATES:
            raise ValueError(f'unknown filter update {name!r}; expected a subset of {UPDATES}')
    return updates


def filter_step(pf: ParticleFilter, action: Action, updates: Sequence[str],
                run_theta_estimator: bool, obs: StepObservation) -> Optional[float]:
    """
    Predict ``pf`` with ``action`` and run ``updates`` on ``obs``.

    Returns the health index z of the F1 update (None when F1 did not run).
    Raises :class:`velcro_estimator.particle_filter.InvalidObservation` for a
    NaN/Inf observation before any particle changes.
    """
    updates = check_updates(updates)
    z = None
    tip = np.asarray(obs.tip, dtype=float)
    before = pf.last_tip
    if not action.is_peeling and obs.executed_dphi is not None:
        action = replace(action, dphi=float(obs.executed_dphi))
    pf.predict(action)
    for update in updates:
        if update == F1 and obs.taut:
            z = pf.update_beta(float(obs.beta), float(obs.beta_std)).health_index
            if action.is_peeling and obs.peel_tension is not None:
                pf.update_peel_force(float(obs.peel_tension))
        elif update == F2 and obs.taut:
            pf.update_tip(tip)
            if (pf.config.rotation_update and not action.is_peeling and before is not None):
                pf.update_rotation(before, tip, action.dphi, obs.executed_dphi_std)
        elif update == F3 and run_theta_estimator:
            pf.run_theta_estimator()
    pf.remember_tip(tip if obs.taut else None)
    return z


def initialize(pf: ParticleFilter, obs: StepObservation) -> Estimate:
    """Initialize ``pf`` from a taut observation (tip and beta) and return its estimate."""
    if not obs.taut:
        raise ValueError('the filter initializes only from a taut strap (pretension first)')
    pf.initialize(np.asarray(obs.tip, dtype=float), float(obs.beta))
    return pf.estimate()


def reinitialize(pf: ParticleFilter, obs: StepObservation) -> Estimate:
    """Re-draw ``pf`` about its last estimate from a taut observation (a tension found again)."""
    if not obs.taut:
        raise ValueError('the filter re-initializes only from a taut strap (search first)')
    pf.reinitialize_about(np.asarray(obs.tip, dtype=float), float(obs.beta))
    return pf.estimate()
