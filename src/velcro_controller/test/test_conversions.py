# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""ExecutePrimitive results -> the loop's outcomes (duck-typed, no message package)."""

from types import SimpleNamespace

from velcro_controller.conversions import outcome_from_result


def result(**fields):
    base = {'success': True, 'reason': '', 'detached': False, 'released': False, 'taut': True,
            'executed': 1.0, 'tension': 4.2}
    base.update(fields)
    return SimpleNamespace(**base)


def test_outcomes_of_results():
    stop = outcome_from_result(result(success=False, reason='force_limit', taut=False,
                                      executed=0.3))
    assert stop.failure == 'force_limit' and stop.executed == 0.3
    assert outcome_from_result(result(success=False, reason='not_taut')).failure == 'slack'
    off = outcome_from_result(result(detached=True, taut=False))
    assert off.finished and not off.slack and not off.failure and not off.released
    end = outcome_from_result(result(detached=True, released=True, taut=False))
    assert end.finished and end.released
    # 'released' without 'detached' is no release (the strap is on).
    assert not outcome_from_result(result(released=True)).released
    slack = outcome_from_result(result(taut=False))
    assert slack.slack and not slack.finished
    taut = outcome_from_result(result())
    assert not (taut.slack or taut.finished or taut.failure) and taut.executed == 1.0
    assert taut.tension == 4.2      # the end tension the loop judges a rise on
