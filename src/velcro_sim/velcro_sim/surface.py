# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Ground-truth surfaces: chains of straight and circular segments with a tilt.

The surface is the curve C(s) on which the strap lies, parametrized by arc
length s (metres). It is traced from the strap's start, the origin, in the +x
direction of the world frame before tilt; the free side (where the robot is)
is +y. Each segment continues tangentially from the previous one:

- ``LineSegment(length)``: a straight piece.
- ``ArcSegment(radius, angle)``: a circular piece whose signed turning angle
  ``angle`` (rad) is counter-clockwise positive. A negative angle bends away
  from the free side (convex, like a strap over a cylinder or a box edge), a
  positive one bends towards it (concave). Its length is ``radius * |angle|``
  and its signed curvature ``sign(angle) / radius``.

``tilt`` rotates the whole surface counter-clockwise about the origin, so the
tangent at s = 0 points along world angle ``tilt``.

The tangent angle θ(s) is continuous (unwrapped) along the whole curve: it is
``tilt`` plus the sum of the turning angles up to s, never wrapped to
(-π, π]. It points in the direction of increasing s, which is towards the
still-attached part of the strap at the hinge (architecture.md).

Outside [0, length] the surface is extended by straight lines: before 0 along
the tangent at s = 0 (backwards), past the end along the tangent at the end.
There the tangent angle is constant and the curvature zero. This keeps C(s)
defined and 1-Lipschitz everywhere, which the simulator's root finding relies
on, but the strap itself never reaches those extensions.
"""

from bisect import bisect_right
from dataclasses import dataclass
import math
from typing import Sequence, Tuple, Union

import numpy as np


def _finite_number(value, name: str) -> float:
    """Return ``value`` as a float, or raise ValueError if it is not a finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f'{name} must be a number, got {value!r}')
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return value


@dataclass(frozen=True)
class LineSegment:
    """A straight surface piece of ``length`` metres (> 0)."""

    length: float

    def __post_init__(self) -> None:
        """Validate the length."""
        length = _finite_number(self.length, 'LineSegment.length')
        if length <= 0.0:
            raise ValueError(f'LineSegment.length must be > 0, got {length!r}')
        object.__setattr__(self, 'length', length)

    @property
    def arc_length(self) -> float:
        """Return the arc length of the segment (m)."""
        return self.length

    @property
    def curvature(self) -> float:
        """Return the signed curvature dθ/ds (1/m), zero for a line."""
        return 0.0

    @property
    def turning_angle(self) -> float:
        """Return the change of tangent angle along the segment (rad), zero for a line."""
        return 0.0


@dataclass(frozen=True)
class ArcSegment:
    """
    A circular surface piece: ``radius`` (m, > 0) and signed turning ``angle`` (rad, != 0).

    A negative angle is convex (bends away from the free side +y), a positive
    one concave.
    """

    radius: float
    angle: float

    def __post_init__(self) -> None:
        """Validate radius and angle."""
        radius = _finite_number(self.radius, 'ArcSegment.radius')
        angle = _finite_number(self.angle, 'ArcSegment.angle')
        if radius <= 0.0:
            raise ValueError(f'ArcSegment.radius must be > 0, got {radius!r}')
        if angle == 0.0:
            raise ValueError('ArcSegment.angle must be non-zero')
        object.__setattr__(self, 'radius', radius)
        object.__setattr__(self, 'angle', angle)

    @property
    def arc_length(self) -> float:
        """Return the arc length of the segment (m)."""
        return self.radius * abs(self.angle)

    @property
    def curvature(self) -> float:
        """Return the signed curvature dθ/ds (1/m): negative when convex."""
        return math.copysign(1.0 / self.radius, self.angle)

    @property
    def turning_angle(self) -> float:
        """Return the change of tangent angle along the segment (rad)."""
        return self.angle


Segment = Union[LineSegment, ArcSegment]


class Surface:
    """
    A tilted chain of segments evaluated by arc length s (see the module docstring).

    All ``point``/``tangent_angle``/``curvature`` methods are vectorized over
    an array of s of any shape; ``pose`` is a fast scalar path for root
    finding.
    """

    def __init__(self, segments: Sequence[Segment], tilt: float = 0.0) -> None:
        """Build the surface from ``segments`` (in order from the origin) and ``tilt`` (rad)."""
        segments = tuple(segments)
        if not segments:
            raise ValueError('Surface needs at least one segment')
        for i, seg in enumerate(segments):
            if not isinstance(seg, (LineSegment, ArcSegment)):
                raise ValueError(f'segment {i} is not a LineSegment or ArcSegment: {seg!r}')
        self._segments = segments
        self._tilt = _finite_number(tilt, 'tilt')

        # Pieces 0 and n+1 are the straight extensions before 0 and past the end.
        starts = [0.0]
        xs, ys, headings, curvatures = [0.0], [0.0], [self._tilt], [0.0]
        s, x, y, heading = 0.0, 0.0, 0.0, self._tilt
        for seg in segments:
            starts.append(s)
            xs.append(x)
            ys.append(y)
            headings.append(heading)
            curvatures.append(seg.curvature)
            x, y = self._advance(x, y, heading, seg.curvature, seg.arc_length)
            heading += seg.turning_angle
            s += seg.arc_length
        starts.append(s)
        xs.append(x)
        ys.append(y)
        headings.append(heading)
        curvatures.append(0.0)
        self._length = s
        # bisect on the breakpoints [s_0 = 0, s_1, ..., s_n = length] gives the piece index.
        self._breaks = starts[1:]
        self._starts = starts
        self._xs, self._ys = xs, ys
        self._headings, self._curvatures = headings, curvatures
        self._np_breaks = np.asarray(self._breaks)
        self._np_starts = np.asarray(starts)
        self._np_xs, self._np_ys = np.asarray(xs), np.asarray(ys)
        self._np_headings = np.asarray(headings)
        self._np_curvatures = np.asarray(curvatures)

    @staticmethod
    def _advance(x: float, y: float, heading: float, k: float, u: float) -> Tuple[float, float]:
        """Move by arc length u from (x, y) with the given heading and curvature."""
        half = 0.5 * k * u
        chord = u if half == 0.0 else math.sin(half) / half * u
        mid = heading + half
        return x + chord * math.cos(mid), y + chord * math.sin(mid)

    @property
    def segments(self) -> Tuple[Segment, ...]:
        """Return the segments, in order from the origin."""
        return self._segments

    @property
    def tilt(self) -> float:
        """Return the tilt in rad, counter-clockwise about the origin."""
        return self._tilt

    @property
    def length(self) -> float:
        """Return the total arc length of the segments (m)."""
        return self._length

    @property
    def breakpoints(self) -> np.ndarray:
        """Return the arc lengths where segments start, plus the total length, shape (n+1,)."""
        return self._np_breaks.copy()

    def _piece(self, s: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return the piece index (0 = before start, n+1 = past end) and local arc length."""
        idx = np.searchsorted(self._np_breaks, s, side='right')
        return idx, s - self._np_starts[idx]

    def point(self, s) -> np.ndarray:
        """Return C(s), shape ``s.shape + (2,)`` (m)."""
        s = np.asarray(s, dtype=float)
        idx, u = self._piece(s)
        half = 0.5 * self._np_curvatures[idx] * u
        chord = u * np.sinc(half / np.pi)  # 2 sin(k u / 2) / k, exact also for k = 0
        mid = self._np_headings[idx] + half
        out = np.empty(s.shape + (2,))
        out[..., 0] = self._np_xs[idx] + chord * np.cos(mid)
        out[..., 1] = self._np_ys[idx] + chord * np.sin(mid)
        return out

    def tangent_angle(self, s) -> np.ndarray:
        """Return the unwrapped tangent angle θ(s) (rad), pointing towards increasing s."""
        s = np.asarray(s, dtype=float)
        idx, u = self._piece(s)
        return self._np_headings[idx] + self._np_curvatures[idx] * u

    def tangent(self, s) -> np.ndarray:
        """Return the unit tangent vector (cos θ, sin θ), shape ``s.shape + (2,)``."""
        theta = self.tangent_angle(s)
        return np.stack([np.cos(theta), np.sin(theta)], axis=-1)

    def curvature(self, s) -> np.ndarray:
        """Return the signed curvature dθ/ds (1/m); at a joint, the segment starting there."""
        s = np.asarray(s, dtype=float)
        idx, _ = self._piece(s)
        return self._np_curvatures[idx]

    def pose(self, s: float) -> Tuple[float, float, float]:
        """Return (x, y, θ) at a scalar s: the same as point/tangent_angle, faster for scalars."""
        i = bisect_right(self._breaks, s)
        u = s - self._starts[i]
        k = self._curvatures[i]
        heading = self._headings[i]
        x, y = self._advance(self._xs[i], self._ys[i], heading, k, u)
        return x, y, heading + k * u

    def distance(self, point: Sequence[float], s: float) -> float:
        """Return |point - C(s)| for a scalar s (m)."""
        x, y, _ = self.pose(s)
        return math.hypot(point[0] - x, point[1] - y)

    def __repr__(self) -> str:
        """Return a readable description."""
        return f'Surface(segments={list(self._segments)!r}, tilt={self._tilt!r})'
