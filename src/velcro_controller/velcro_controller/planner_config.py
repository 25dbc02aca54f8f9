# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Settings of the planner node beyond Algorithm 1's (:class:`PlannerConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional

from velcro_controller.peeling_loop import check_tension_rise, LoopConfig
from velcro_estimator.params import check_ranges, param


@dataclass(frozen=True)
class PlannerNodeConfig:
    """Episode orchestration: timeouts, termination, the start of an episode."""

    primitive_timeout: float = param(60.0, 'longest wait for one primitive to execute [s]',
                                     low=0.1, high=3600.0)
    estimate_timeout: float = param(5.0, 'longest wait for the estimate after a primitive [s]',
                                    low=0.05, high=600.0)
    cloud_wait: float = param(0.5, 'extra wait for the matching particle cloud when the guard '
                              'is on (its only reader) [s]', low=0.0, high=10.0)
    max_steps: int = param(1200, 'actions before an episode fails with max_steps (a soft '
                           'strap needs more: each peel first stretches it)', low=1,
                           high=100000)
    max_slack_steps: int = param(3, 'slack primitives in a row that fail an episode', low=1,
                                 high=1000)
    max_force_limit_stops: int = param(2, 'peels stopped at the force limit in a row that an '
                                       'episode recovers from (partial peel, explore)',
                                       low=0, high=100)
    tension_rise: float = param(1.5, 'explore toward shallow peel angles after a peel that ends '
                                "over this many times the recent peels' median tension "
                                '(psi steeper than estimated; 0: off)', low=0.0, high=100.0)
    pretension_alpha: float = param(math.pi / 2, 'direction of the pretension pull, the '
                                    "paper's initial phi0 (plane frame)", deg=True)
    pretension_travel: float = param(0.05, 'longest pretension pull before giving up [m]',
                                     low=0.001, high=0.5)
    seed: int = param(0, "seed of Algorithm 1's rand() (-1: from the OS)", low=-1,
                      high=2 ** 31 - 1)
    ground_truth_topic: str = param('', 'StrapState topic for Full-Obs benchmarking only '
                                    '(empty: full_obs goals are rejected)')
    strap_length: float = param(0.60, "the strap's length: success needs it to let go in a "
                                "peel there (the paper's 60 cm; 0: unknown, a release is "
                                "'detached') [m]", low=0.0, high=100.0)
    length_tolerance: float = param(0.05, 'how far short of strap_length the estimated peeled '
                                    'length may be when the strap lets go in a peel [m]',
                                    low=0.0, high=1.0)
    lost_tension_search: float = param(0.05, 'longest pull along the strap that looks for a '
                                       'tension lost away from its end [m]', low=0.001,
                                       high=0.5)
    max_lost_tension: int = param(2, 'lost tensions an episode searches for before it fails '
                                  'with lost_tension', low=0, high=100)

    def __post_init__(self) -> None:
        check_ranges(self)
        for name in ('primitive_timeout', 'estimate_timeout', 'cloud_wait', 'pretension_travel'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
        for name in ('max_steps', 'max_slack_steps'):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ValueError(f'{name} must be an int >= 1, got {value!r}')
        check_tension_rise(self.tension_rise)
        if not math.isfinite(self.pretension_alpha):
            raise ValueError('pretension_alpha must be finite')

    def loop_config(self, forbidden_margin_deg: float, max_steps: Optional[int] = None,
                    strap_length: float = 0.0) -> LoopConfig:
        """
        Return the episode loop's settings.

        ``max_steps`` and ``strap_length`` are a goal's own (0: the configured
        values; a negative length: unknown).
        """
        length = self.strap_length if strap_length == 0.0 else max(float(strap_length), 0.0)
        return LoopConfig(max_steps=int(max_steps or self.max_steps),
                          max_slack_steps=self.max_slack_steps,
                          max_force_limit_stops=self.max_force_limit_stops,
                          tension_rise=self.tension_rise,
                          forbidden_margin_deg=forbidden_margin_deg,
                          strap_length=length, length_tolerance=self.length_tolerance,
                          max_lost_tension=self.max_lost_tension)
