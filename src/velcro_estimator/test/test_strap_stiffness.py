# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The strap's stiffness from elastic loading windows."""

import math

import numpy as np
import pytest

from velcro_estimator.strap_stiffness import elastic_slope, StiffnessTracker


def test_the_slope_of_a_noisy_spring_is_measured():
    # A 2 N/mm spring loaded over 1.5 mm, 0.2 N of noise per sample (seed 3): the
    # least-squares slope is within 5 % (its standard error here is about 1 %).
    rng = np.random.default_rng(3)
    x = np.linspace(0.0, 1.5e-3, 60)
    t = 0.5 + 2000.0 * x + 0.2 * rng.standard_normal(x.size)
    assert elastic_slope(x, t, min_span=0.5) == pytest.approx(2000.0, rel=0.05)


def test_windows_that_cannot_tell_give_nothing():
    x = np.linspace(0.0, 1e-3, 20)
    assert elastic_slope(x, 0.2 + 100.0 * x, min_span=0.5) is None        # 0.1 N span
    assert elastic_slope(x[:4], 1000.0 * x[:4], min_span=0.0) is None      # too few
    assert elastic_slope(x, 3.0 - 2000.0 * x, min_span=0.5) is None        # unloading
    flat = np.where(x < 5e-4, 2000.0 * x, 1.0)                             # then it peeled
    plateau = np.concatenate([flat, np.full(60, 1.0)])
    assert elastic_slope(np.linspace(0.0, 4e-3, 80), plateau, 0.5) is None
    assert elastic_slope(x, np.full(20, math.nan), 0.5) is None


def test_the_tracker_starts_at_the_guess_and_keeps_the_median():
    tracker = StiffnessTracker(4000.0, window=3)
    assert tracker.ea == 4000.0 and not tracker.identified
    assert not tracker.add(None, 0.1) and not tracker.add(2000.0, 0.0)
    assert not tracker.add(1e12, 0.1)                  # EA 1e11 N: a window of noise
    for slope, r in ((2000.0, 0.1), (2000.0, 0.3), (50000.0, 0.2)):
        assert tracker.add(slope, r)
    assert tracker.identified and tracker.windows == 3
    assert tracker.ea == pytest.approx(600.0)          # median of 200, 600 and 10000
    with pytest.raises(ValueError, match='guess'):
        StiffnessTracker(0.0)
