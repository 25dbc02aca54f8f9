# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The closed loop's protocol: termination reasons, cost, injected callables."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from velcro_controller.peeling_loop import Belief, LoopConfig, Outcome, run_loop
from velcro_controller.planner import PlannedStep
from velcro_estimator.strap_model import Action

PEEL = PlannedStep(Action(0.0, 0.01, 0, 0.0), ('F1',), False, 'peel')
TURN = PlannedStep(Action(0.0, 0.0, 1, 0.5), ('F1', 'F2'), False, 'reorient')


class Script:
    """A planner that replays steps."""

    def __init__(self, steps):
        self.steps = list(steps)
        self.seen = []

    def next_step(self, estimate, particles=None):
        self.seen.append(estimate)
        return self.steps[len(self.seen) - 1]


def belief(r=0.1, psi=math.pi / 2, theta=0.0):
    mean = np.array([r, 0.0, theta, theta + psi, r])
    return Belief(SimpleNamespace(mean=mean, health_index=0.0, diverged=False), None)


def test_success_and_cost_between_estimates():
    planner = Script([PEEL, PEEL])
    outcomes = iter([Outcome(), Outcome(finished=True)])
    beliefs = iter([belief(0.11)])
    result = run_loop(planner, lambda step: next(outcomes), lambda s, o: next(beliefs),
                      belief(0.10))
    assert result.success and result.reason == 'success' and result.steps == 2
    # One centimetre peeled at psi = 90 deg costs 1 (eq. 9, c1 per cm); the finishing
    # step has no estimate after it and no path, so it adds nothing.
    assert result.cost == pytest.approx(1.0)


def test_cost_along_a_true_path_when_given():
    path = np.array([[0.0, 0.0, 0.0, math.pi / 2, 0.1 + 0.001 * k] for k in range(11)])
    result = run_loop(Script([PEEL]), lambda s: Outcome(finished=True, path=path), None,
                      path[0])
    assert result.cost == pytest.approx(1.0)


def test_forbidden_zone_judged_on_truth_else_estimate():
    bad = np.array([0.0, 0.0, 0.0, math.radians(178.0), 0.2])
    result = run_loop(Script([PEEL]), lambda s: Outcome(truth=bad), lambda s, o: belief(),
                      belief())
    assert result.reason == 'forbidden_zone'
    result = run_loop(Script([PEEL]), lambda s: Outcome(),
                      lambda s, o: belief(psi=math.radians(3.0)), belief())
    assert result.reason == 'forbidden_zone'
    # A rotation is not judged (Sec. IV-C: after a peeling action).
    result = run_loop(Script([TURN, PEEL]), lambda s: Outcome(finished=s is PEEL),
                      lambda s, o: belief(psi=math.radians(3.0)), belief())
    assert result.reason == 'success'


def test_executor_failure_slack_run_and_stop_request():
    result = run_loop(Script([PEEL]), lambda s: Outcome(failure='unreachable'), None,
                      np.zeros(5))
    assert result.reason == 'unreachable' and not result.success
    result = run_loop(Script([TURN] * 5), lambda s: Outcome(slack=True),
                      lambda s, o: belief(), belief(), LoopConfig(max_slack_steps=3))
    assert result.reason == 'slack' and result.steps == 3 and result.slack_events == 3
    result = run_loop(Script([TURN] * 5), lambda s: Outcome(), lambda s, o: belief(),
                      belief(), should_stop=lambda: 'canceled')
    assert result.reason == 'canceled' and result.steps == 0
    result = run_loop(Script([TURN] * 5), lambda s: Outcome(), lambda s, o: belief(),
                      belief(), LoopConfig(max_steps=4))
    assert result.reason == 'max_steps' and result.steps == 4


class Explorer(Script):
    """A scripted planner that records when the loop asks it to explore."""

    def __init__(self, steps):
        super().__init__(steps)
        self.requests = []

    def request_exploration(self):
        self.requests.append(len(self.seen))


def test_a_peel_stopped_at_the_force_limit_is_a_partial_peel_then_an_exploration():
    # Stops at 40 % of the peel, twice in a row, a full peel, then three stops in a row:
    # the first two runs are recovered, the third stop of the second run ends the episode.
    stops = iter([True, True, False, True, True, True])
    planner = Explorer([PEEL] * 6)
    predicted = []

    def execute(step):
        return Outcome(failure='force_limit', executed=0.4) if next(stops) else Outcome()

    def estimate(step, outcome):
        assert not outcome.failure
        predicted.append(step.action.d)
        return belief()

    result = run_loop(planner, execute, estimate, belief(), LoopConfig(max_force_limit_stops=2))
    assert result.reason == 'force_limit' and result.steps == 6
    assert result.force_limit_stops == 4
    np.testing.assert_allclose(predicted, [0.004, 0.004, 0.01, 0.004, 0.004])
    assert planner.requests == [1, 2, 4, 5]
    # Off (0): the first stop ends the episode, as any executor failure.
    result = run_loop(Explorer([PEEL]), lambda s: Outcome(failure='force_limit'),
                      estimate, belief(), LoopConfig(max_force_limit_stops=0))
    assert result.reason == 'force_limit' and result.steps == 1
