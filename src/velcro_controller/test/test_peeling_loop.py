# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The closed loop's protocol: termination reasons, cost, injected callables."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from velcro_controller.peeling_loop import (
    Belief, end_verdict, LoopConfig, Outcome, run_loop, search_direction)
from velcro_controller.planner import PlannedStep
from velcro_controller.planner_config import PlannerNodeConfig
from velcro_estimator.strap_model import Action

PEEL = PlannedStep(Action(0.0, 0.01, 0, 0.0), ('F1',), False, 'peel')
TURN = PlannedStep(Action(0.0, 0.0, 1, 0.5), ('F1', 'F2'), False, 'reorient')
#: The strap let go in a peel that held it (the force loop's evidence of its end).
END = Outcome(finished=True, released=True)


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
    outcomes = iter([Outcome(), END])
    beliefs = iter([belief(0.11)])
    result = run_loop(planner, lambda step: next(outcomes), lambda s, o: next(beliefs),
                      belief(0.10), LoopConfig(strap_length=0.12, length_tolerance=0.0))
    assert result.success and result.reason == 'success' and result.steps == 2
    # One centimetre peeled at psi = 90 deg costs 1 (eq. 9, c1 per cm); the finishing
    # step has no estimate after it and no path, so it adds nothing.
    assert result.cost == pytest.approx(1.0)


def test_cost_along_a_true_path_when_given():
    path = np.array([[0.0, 0.0, 0.0, math.pi / 2, 0.1 + 0.001 * k] for k in range(11)])
    result = run_loop(Script([PEEL]),
                      lambda s: Outcome(finished=True, released=True, path=path), None,
                      path[0], LoopConfig(strap_length=0.11))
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
    result = run_loop(Script([TURN, PEEL]),
                      lambda s: END if s is PEEL else Outcome(),
                      lambda s, o: belief(psi=math.radians(3.0)), belief(),
                      LoopConfig(strap_length=0.11))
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


def test_a_peel_whose_end_tension_rose_asks_for_an_exploration():
    # End tensions of ten peels: three to build the reference (median 4 N), a rise
    # to 6.5 N (> 1.5 x 4), 5.9 N within 1.5 x 4.1, 9 N over 1.5 x 4.2 (the median of
    # the last five, risen ones included), then back to 4 N.
    tensions = iter([4.0, 3.8, 4.2, 6.5, 5.9, 9.0, 4.1, None, 4.0, 4.3])
    planner = Explorer([PEEL] * 10)
    result = run_loop(planner, lambda s: Outcome(tension=next(tensions)),
                      lambda s, o: belief(), belief(), LoopConfig(tension_rise=1.5, max_steps=10))
    assert planner.requests == [4, 6] and result.tension_rises == 2
    assert result.reason == 'max_steps' and result.steps == 10
    # Off (0), or an executor that measures no tension (the ideal evaluation): never.
    for config, values in ((LoopConfig(max_steps=4), [4.0] * 3 + [9.0]),
                           (LoopConfig(tension_rise=1.5, max_steps=4), [None] * 4)):
        planner = Explorer([PEEL] * 4)
        values = iter(values)
        result = run_loop(planner, lambda s: Outcome(tension=next(values)),
                          lambda s, o: belief(), belief(), config)
        assert planner.requests == [] and result.tension_rises == 0


def test_a_rise_needs_a_reference_and_is_not_taken_from_rotations_or_slack_peels():
    # A rotation's tension (the regulated 1.5 N) and a slack peel's do not enter the
    # reference; before three peels nothing is judged, however high.
    steps = [PEEL, TURN, PEEL, PEEL, TURN, PEEL]
    outcomes = iter([Outcome(tension=20.0), Outcome(tension=1.5), Outcome(tension=4.0),
                     Outcome(tension=0.1, slack=True), Outcome(tension=1.5),
                     Outcome(tension=20.0)])
    planner = Explorer(steps)
    result = run_loop(planner, lambda s: next(outcomes), lambda s, o: belief(), belief(),
                      LoopConfig(tension_rise=1.5, max_steps=6))
    assert planner.requests == [] and result.tension_rises == 0


@pytest.mark.parametrize('value', [0.5, 1.0, -1.0, float('nan'), float('inf'), True])
def test_tension_rise_must_be_off_or_over_one(value):
    with pytest.raises(ValueError, match='tension_rise'):
        LoopConfig(tension_rise=value)
    with pytest.raises(ValueError, match='tension_rise'):
        PlannerNodeConfig(tension_rise=value)


def test_a_reference_taken_at_shallow_peel_angles_stops_triggering_within_a_few_peels():
    # Blind probes at shallow psi peel at 2.5 N, then the strap peels at 4 N from
    # the target psi on: the first three 4 N peels are rises (over 1.5 x the medians
    # 2.5, 2.55, 2.6), then 4 N holds the median of the last five.
    tensions = iter([2.5, 2.4, 2.6] + [4.0] * 7)
    planner = Explorer([PEEL] * 10)
    run_loop(planner, lambda s: Outcome(tension=next(tensions)), lambda s, o: belief(),
             belief(), LoopConfig(tension_rise=1.5, max_steps=10))
    assert planner.requests == [4, 5, 6]


def test_the_node_settings_give_the_loop_config():
    settings = PlannerNodeConfig(max_steps=300, max_slack_steps=4, max_force_limit_stops=1,
                                 tension_rise=2.0)
    loop = settings.loop_config(7.0)
    assert (loop.max_steps, loop.max_slack_steps, loop.max_force_limit_stops,
            loop.tension_rise, loop.forbidden_margin_deg) == (300, 4, 1, 2.0, 7.0)
    assert settings.loop_config(7.0, max_steps=20).max_steps == 20   # a goal's own limit
    assert settings.loop_config(7.0, max_steps=0).max_steps == 300   # 0: the node's


def _ends(outcomes, config, recover=None, steps=None):
    """Run a script of peels (or ``steps``) against ``outcomes``; beliefs peel 1 cm each."""
    steps = steps or [PEEL] * len(outcomes)
    outcomes = iter(outcomes)
    r = [0.10]

    def estimate(step, outcome):
        r[0] += 0.01
        return belief(r[0])

    return run_loop(Script(steps), lambda s: next(outcomes), estimate, belief(r[0]), config,
                    recover=recover)


def test_success_needs_the_release_in_a_peel_at_the_strap_length():
    config = LoopConfig(strap_length=0.13, length_tolerance=0.005)
    # Peels to r = 0.12, then the strap lets go in the third peel: 0.12 + 0.01 = 0.13.
    result = _ends([Outcome(), Outcome(), END], config)
    assert result.success and result.reason == 'success' and result.steps == 3
    # The same release a peel earlier (r 0.11 + 0.01 = 0.12 < 0.13 - 0.005): not the end.
    result = _ends([Outcome(), END], config)
    assert not result.success and result.reason == 'lost_tension'
    assert result.lost_tension == 1 and result.recoveries == 0


def test_a_rotation_that_loses_the_strap_is_never_success():
    # At the strap's length, a strap that let go in a rotation lost its tension: a wrong
    # hinge (the slack rotation the force loop's pull-out could not take up), not its end.
    config = LoopConfig(strap_length=0.10)
    result = _ends([Outcome(finished=True)], config, steps=[TURN])
    assert not result.success and result.reason == 'lost_tension'
    # A rotation that found the strap off from its start after a taut peel (released: the
    # end let go in that peel's tail) is judged at the length before it, 10 cm here.
    result = _ends([END], LoopConfig(strap_length=0.12, length_tolerance=0.01), steps=[TURN])
    assert not result.success and result.reason == 'lost_tension'
    result = _ends([END], LoopConfig(strap_length=0.11, length_tolerance=0.01), steps=[TURN])
    assert result.success
    # A peel whose strap went off without the peel holding it (found slack) is no evidence.
    result = _ends([Outcome(), Outcome(finished=True)], LoopConfig(strap_length=0.11))
    assert not result.success and result.reason == 'lost_tension'


def test_with_the_length_unknown_a_release_is_reported_as_detached():
    result = _ends([Outcome(), END], LoopConfig(strap_length=0.0))
    assert not result.success and result.reason == 'detached'


def test_a_lost_tension_is_searched_for_and_the_episode_goes_on():
    found, calls = [], []

    def recover(last, outcome):
        calls.append((float(last.estimate.mean[4]), outcome))
        found.append(belief(0.125))           # taut again, the filter re-initialized
        return found[-1]

    lost = Outcome(finished=True)
    config = LoopConfig(strap_length=0.135, length_tolerance=1e-9)
    result = _ends([Outcome(), lost, END], config, recover)
    # The loss after the peel to r = 0.11: searched for with the estimate before it, then
    # the next peel plans on the re-initialized belief and ends the strap at 0.125 + 0.01.
    assert calls == [(pytest.approx(0.11), lost)]
    assert result.success and result.lost_tension == 1 and result.recoveries == 1
    assert result.steps == 3


def test_a_search_that_finds_nothing_or_too_many_losses_fail_with_lost_tension():
    lost = Outcome(finished=True)
    result = _ends([lost], LoopConfig(strap_length=0.6), lambda last, o: None)
    assert result.reason == 'lost_tension' and result.recoveries == 0
    calls = []

    def recover(last, outcome):
        calls.append(1)
        return belief(0.1)

    result = _ends([lost] * 5, LoopConfig(strap_length=0.6, max_lost_tension=2), recover)
    assert result.reason == 'lost_tension' and len(calls) == 2
    assert result.lost_tension == 3 and result.recoveries == 2


def test_end_verdict_and_search_direction():
    before = np.array([0.0, 0.0, 0.0, math.pi / 2, 0.595])
    half = Outcome(finished=True, released=True, executed=0.5)
    config = LoopConfig(strap_length=0.6, length_tolerance=0.0)
    assert end_verdict(PEEL, END, before, config) == 'success'     # 0.595 + 0.01
    assert end_verdict(PEEL, half, before, config) == 'success'    # 0.595 + 0.005
    assert end_verdict(PEEL, half, before - [0, 0, 0, 0, 1e-3], config) == 'lost_tension'
    assert end_verdict(PEEL, END, None, config) == 'lost_tension'
    with pytest.raises(ValueError, match='strap_length'):
        LoopConfig(strap_length=-0.1)
    with pytest.raises(ValueError, match='length_tolerance'):
        LoopConfig(length_tolerance=float('nan'))
    assert search_direction((0.0, 0.0), (0.0, 0.2)) == pytest.approx(math.pi / 2)
    assert search_direction((0.1, 0.1), (0.0, 0.1)) == pytest.approx(math.pi)
