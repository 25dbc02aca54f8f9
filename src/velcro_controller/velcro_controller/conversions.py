# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Planner and force-loop types <-> velcro_msgs fields (this package's one conversion module).

Duck-typed like :mod:`velcro_estimator.conversions` (which converts actions
and estimates): the nodes pass message objects in, nothing here imports a
message package.
"""

from __future__ import annotations

import numpy as np
from velcro_controller.peeling_loop import Outcome
from velcro_estimator.conversions import fill_primitive, PRETENSION
from velcro_estimator.strap_model import Action

#: The force loop's reason when it could not make the strap taut.
NOT_TAUT = 'not_taut'


def fill_filter_step(msg, seq: int, mode: int, plan=None):
    """Fill a ``FilterStep``: INITIALIZE (``plan`` None) or UPDATE with the plan's updates."""
    msg.seq = int(seq)
    msg.mode = int(mode)
    if plan is not None:
        fill_primitive(msg.primitive, plan.action)
        msg.updates = [str(u) for u in plan.updates]
        msg.run_theta_estimator = bool(plan.run_theta_estimator)
    return msg


def fill_execute_goal(goal, action: Action, hinge, max_force: float = 0.0):
    """Fill an ``ExecutePrimitive`` goal for an action of eq. (2) about ``hinge`` (2,)."""
    fill_primitive(goal.primitive, action)
    goal.hinge_x, goal.hinge_y = float(hinge[0]), float(hinge[1])
    goal.max_force = float(max_force)
    return goal


def fill_pretension_goal(goal, alpha: float, travel: float, max_force: float = 0.0):
    """Fill an ``ExecutePrimitive`` goal that tares, then pulls along ``alpha`` until taut."""
    goal.primitive.type = PRETENSION
    goal.primitive.alpha = float(alpha)
    goal.primitive.distance = float(travel)
    goal.primitive.delta_phi = 0.0
    goal.max_force = float(max_force)
    return goal


def outcome_from_result(result, truth=None) -> Outcome:
    """
    Return the loop's :class:`Outcome` of an ``ExecutePrimitive`` result.

    A failed primitive ends the episode with its reason (``'not_taut'`` as
    ``'slack'``: the tautness loop could not keep the strap taut); a detached
    strap is finished (released when a peel held it: the loop judges whether
    that was its end); a primitive that ended slack is a slack outcome.
    """
    if not result.success:
        reason = result.reason or 'primitive_failed'
        return Outcome(failure='slack' if reason == NOT_TAUT else reason, truth=truth,
                       executed=float(result.executed), info=result)
    return Outcome(finished=bool(result.detached),
                   released=bool(result.detached) and bool(result.released),
                   slack=not bool(result.taut) and
                   not bool(result.detached), truth=truth, tension=float(result.tension),
                   info=result)


def truth_from_strap_state(msg) -> np.ndarray:
    """Return the true state [h_x, h_y, theta, phi, r] of a ``StrapState``."""
    return np.array([msg.hinge_x, msg.hinge_y, msg.theta, msg.phi, msg.peeled_length],
                    dtype=float)
