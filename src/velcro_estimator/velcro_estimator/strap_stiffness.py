# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The strap's stiffness, identified online from its elastic loading (beyond the paper).

The paper's strap is inextensible; a real one stretches, by ``T r / EA`` for
webbing (axial stiffness EA over the peeled length r), or by ``T / k`` where a
gripper or a mount in series is the soft part.  The tautness loop's gain
schedule and the estimator's stretch mapping both need that stiffness, which
the user rarely knows.  Wherever nothing peels and the tension changes --
the pretension pulling a slack strap taut, a rotation letting the tension
down from the peel force at its start -- the tension against the tip's travel
along the strap is a straight line of slope ``k = EA / r``
(:func:`elastic_slope`).  Each such window gives the equivalent ``EA = k r`` at
its own r; :class:`StiffnessTracker` keeps the median of the last few, so
whatever law the strap follows, the EA used is the one measured a few
millimetres of peel ago, and the configured ``strap_ea`` is only the guess
before the first window.
"""

from __future__ import annotations

from collections import deque
import math
from typing import Deque, Optional, Sequence

import numpy as np

#: Equivalent EA the tracker accepts [N] (beyond: a window that measured noise).
EA_RANGE = (1.0, 1e7)


def elastic_slope(travel: Sequence[float], tension: Sequence[float], min_span: float,
                  min_samples: int = 5, min_r2: float = 0.6) -> Optional[float]:
    """
    Return dT/dx [N/m] of an elastic loading window, or None when it cannot tell.

    ``travel`` [m]: the tip's position along the strap (away from the hinge);
    ``tension`` [N] at the same samples.  A least-squares line; None unless the
    window spans ``min_span`` N of tension over at least ``min_samples``
    samples, the slope is positive and the line explains ``min_r2`` of the
    tension's variance (a window that peeled or slipped is no line).
    """
    x = np.asarray(travel, dtype=float)
    t = np.asarray(tension, dtype=float)
    if x.shape != t.shape or x.size < max(int(min_samples), 2) \
            or not (np.all(np.isfinite(x)) and np.all(np.isfinite(t))):
        return None
    if float(np.ptp(t)) < min_span:
        return None
    dx = x - x.mean()
    dt = t - t.mean()
    sxx = float(dx @ dx)
    stt = float(dt @ dt)
    if sxx <= 0.0 or stt <= 0.0:
        return None
    slope = float(dx @ dt) / sxx
    r2 = slope * float(dx @ dt) / stt
    return slope if slope > 0.0 and r2 >= min_r2 else None


class StiffnessTracker:
    """The equivalent EA [N]: the median of the last ``window`` identified, else the guess."""

    def __init__(self, guess: float, window: int = 5) -> None:
        """Start from ``guess`` (the configured ``strap_ea``) [N]."""
        if not (math.isfinite(guess) and guess > 0.0):
            raise ValueError(f'the stiffness guess must be a finite EA > 0 N, got {guess!r}')
        if int(window) < 1:
            raise ValueError(f'window must be >= 1, got {window!r}')
        self.guess = float(guess)
        self._recent: Deque[float] = deque(maxlen=int(window))
        self.windows = 0

    @property
    def ea(self) -> float:
        """Return the EA in use [N]."""
        return float(np.median(self._recent)) if self._recent else self.guess

    @property
    def identified(self) -> bool:
        """Return True once a window was accepted."""
        return bool(self._recent)

    def add(self, slope: Optional[float], radius: float) -> bool:
        """Add one window's slope dT/dx [N/m] at peeled length ``radius`` [m]; True if kept."""
        if slope is None or not (math.isfinite(radius) and radius > 0.0):
            return False
        ea = float(slope) * float(radius)
        if not (EA_RANGE[0] <= ea <= EA_RANGE[1]):
            return False
        self._recent.append(ea)
        self.windows += 1
        return True
