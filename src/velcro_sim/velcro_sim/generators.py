# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The paper's random strap generators (Sec. IV-A): flat, arc and corner.

Every generated strap is 0.60 m long with 0.10 m peeled at the start and the
peeled part at world angle φ = 90°, as in the paper. The tilt U(-60°, 60°) is
the angle of the surface tangent at the initial hinge (``tilt_at_initial_hinge``,
the default): the whole surface is rotated about the strap's start so that
θ0 = tilt, and φ0 - θ0 = 90° - tilt lies in [30°, 150°] for every shape, as
for the paper's flat strap. For flat and corner straps (the hinge starts on
the first flat part) this is the same as rotating the surface by the tilt; for
the arc, whose first 10 cm already turn by 0.10 / radius, the rotation is
tilt + 0.10 / radius. Reading the tilt as the rotation of the whole arc
instead (``tilt_at_initial_hinge=False``) starts some arcs at φ0 - θ0 up to
179°, on the edge of the forbidden zone, before anything about θ can be
observed (θ is only seen through peeling): those episodes are lost for any
method, so the paper's 100 % on arcs implies the reading used here. The surface
is ``END_MARGIN`` (5 cm) longer than the strap, a straight line continuing
the last tangent, so the strap's end lies well inside the surface.

- ``flat``: one straight line.
- ``arc``: a convex arc (bending away from the free side +y) of radius
  U(0.20, 0.40) m under the whole strap: its turning angle is
  ``-strap_length / radius`` (about -86° to -172°).
- ``corner``: a flat part, a rounded convex corner, a flat part. The corner is
  a circular arc of radius U(0.04, 0.15) m with turning angle
  ``CORNER_ANGLE_DEG`` = -90°, i.e. a strap wrapped over the rounded edge of
  a box. The two flat parts share the strap length not on the corner,
  ``flat = strap_length - radius * pi / 2``; the ratio
  ``after / (before + after)`` of the flat part after the corner to this
  total flat length is U(0.3, 0.7). With the defaults the flat part before
  the corner is at least 0.109 m, so the initial hinge (0.10 m) always lies
  on it. The end margin is added to the flat part after the corner and is
  not counted in the ratio.

The paper gives these ranges without units ("between 20 and 40"); its strap
is 60 cm, so they are read as centimetres. ``sample_parameters`` draws a
shape's parameters from an injected ``numpy.random.Generator`` and ``build``
turns them into a ``Scenario``; ``generate`` does both. ``episode_scenario``
is the scenario of one evaluation episode (seed, shape, index), for the ROS
simulator to run the same configuration as ``velcro_eval``.
"""

from dataclasses import dataclass
import math
from typing import Dict, Tuple
import zlib

import numpy as np

from velcro_sim.scenarios import Scenario
from velcro_sim.surface import ArcSegment, LineSegment, Surface

SHAPES = ('flat', 'arc', 'corner')

STRAP_LENGTH = 0.60                   # m
INITIAL_PEELED = 0.10                 # m
INITIAL_PHI_DEG = 90.0                # world angle of the peeled part at the start
TILT_RANGE_DEG = (-60.0, 60.0)        # all shapes
ARC_RADIUS_RANGE = (0.20, 0.40)       # m
CORNER_RADIUS_RANGE = (0.04, 0.15)    # m
CORNER_ANGLE_DEG = -90.0              # signed turning angle of the corner (convex)
AFTER_RATIO_RANGE = (0.3, 0.7)        # flat part after the corner / all flat length
END_MARGIN = 0.05                     # m of straight surface past the strap's end


@dataclass(frozen=True)
class GeneratorConfig:
    """Every range of the generators (SI units; angles in degrees, as in the paper)."""

    strap_length: float = STRAP_LENGTH
    initial_peeled: float = INITIAL_PEELED
    initial_phi_deg: float = INITIAL_PHI_DEG
    tilt_range_deg: Tuple[float, float] = TILT_RANGE_DEG
    arc_radius_range: Tuple[float, float] = ARC_RADIUS_RANGE
    corner_radius_range: Tuple[float, float] = CORNER_RADIUS_RANGE
    corner_angle_deg: float = CORNER_ANGLE_DEG
    after_ratio_range: Tuple[float, float] = AFTER_RATIO_RANGE
    end_margin: float = END_MARGIN
    tilt_at_initial_hinge: bool = True

    def __post_init__(self) -> None:
        """Validate the ranges (ValueError)."""
        for name in ('strap_length', 'initial_peeled', 'initial_phi_deg', 'corner_angle_deg',
                     'end_margin'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'GeneratorConfig.{name} must be finite')
        for name in ('tilt_range_deg', 'arc_radius_range', 'corner_radius_range',
                     'after_ratio_range'):
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ValueError(f'GeneratorConfig.{name} must be a finite (low, high), '
                                 f'got {(low, high)!r}')
        if not 0.0 < self.initial_peeled < self.strap_length:
            raise ValueError('GeneratorConfig needs 0 < initial_peeled < strap_length')
        if self.end_margin <= 0.0:
            raise ValueError('GeneratorConfig.end_margin must be > 0')
        if self.arc_radius_range[0] <= 0.0 or self.corner_radius_range[0] <= 0.0:
            raise ValueError('GeneratorConfig radii must be > 0')
        if self.corner_angle_deg == 0.0:
            raise ValueError('GeneratorConfig.corner_angle_deg must be non-zero')
        if not (0.0 <= self.after_ratio_range[0] and self.after_ratio_range[1] <= 1.0):
            raise ValueError('GeneratorConfig.after_ratio_range must lie in [0, 1]')
        corner_arc = self.corner_radius_range[1] * math.radians(abs(self.corner_angle_deg))
        if corner_arc >= self.strap_length:
            raise ValueError('GeneratorConfig: the largest corner leaves no flat part')


DEFAULT_CONFIG = GeneratorConfig()


def _check_shape(shape: str) -> None:
    """Raise ValueError for an unknown shape."""
    if shape not in SHAPES:
        raise ValueError(f'unknown shape {shape!r}; expected one of {SHAPES}')


def sample_parameters(shape: str, rng: np.random.Generator,
                      config: GeneratorConfig = DEFAULT_CONFIG) -> Dict[str, float]:
    """
    Draw the random parameters of ``shape`` (tilt first, then the shape's own).

    Returns ``tilt_deg`` and, for 'arc', ``radius``; for 'corner', ``radius``
    and ``after_ratio``.
    """
    _check_shape(shape)
    if not isinstance(rng, np.random.Generator):
        raise TypeError('rng must be a numpy.random.Generator')
    params = {'tilt_deg': float(rng.uniform(*config.tilt_range_deg))}
    if shape == 'arc':
        params['radius'] = float(rng.uniform(*config.arc_radius_range))
    elif shape == 'corner':
        params['radius'] = float(rng.uniform(*config.corner_radius_range))
        params['after_ratio'] = float(rng.uniform(*config.after_ratio_range))
    return params


def build(shape: str, params: Dict[str, float],
          config: GeneratorConfig = DEFAULT_CONFIG, name: str = '') -> Scenario:
    """Build the scenario of ``shape`` from ``params`` (as from ``sample_parameters``)."""
    _check_shape(shape)
    length = config.strap_length
    margin = config.end_margin
    if shape == 'flat':
        segments = (LineSegment(length + margin),)
        detail = ''
    elif shape == 'arc':
        radius = params['radius']
        segments = (ArcSegment(radius, -length / radius), LineSegment(margin))
        detail = f' radius={radius:.4f}m'
    else:
        radius = params['radius']
        ratio = params['after_ratio']
        angle = math.radians(config.corner_angle_deg)
        flat = length - radius * abs(angle)
        before, after = (1.0 - ratio) * flat, ratio * flat
        if before <= 0.0:
            raise ValueError(f'corner: no flat part before the corner (ratio {ratio!r})')
        segments = (LineSegment(before), ArcSegment(radius, angle), LineSegment(after + margin))
        detail = f' radius={radius:.4f}m after_ratio={ratio:.4f}'
    tilt_deg = params['tilt_deg']
    rotation = math.radians(tilt_deg)
    if config.tilt_at_initial_hinge:
        # Undo the turning of the surface before the initial hinge, so that the
        # tangent there is at the sampled tilt.
        rotation -= float(Surface(segments).tangent_angle(config.initial_peeled))
    return Scenario(
        name=name or shape,
        segments=segments,
        tilt=rotation,
        strap_length=length,
        initial_peeled=config.initial_peeled,
        initial_phi=math.radians(config.initial_phi_deg),
        description=f'generated {shape}: tilt={tilt_deg:.3f}deg{detail}',
    )


def generate(shape: str, rng: np.random.Generator,
             config: GeneratorConfig = DEFAULT_CONFIG, name: str = '') -> Scenario:
    """Return a random scenario of ``shape`` ('flat', 'arc' or 'corner') drawn from ``rng``."""
    return build(shape, sample_parameters(shape, rng, config), config, name)


# The evaluation's per-episode seed streams (velcro_eval.episode.episode_seeds):
# SeedSequence(seed, spawn_key=(crc32(shape), index)) spawns, in this order,
# 'scenario', 'sim', 'filter', 'planner'. Only the first draws the scenario.
EPISODE_STREAMS = 4


def episode_rng(shape: str, seed: int, index: int) -> np.random.Generator:
    """Return the scenario stream of episode ``index`` of ``shape`` under ``seed``."""
    _check_shape(shape)
    root = np.random.SeedSequence(entropy=int(seed),
                                  spawn_key=(zlib.crc32(shape.encode('utf-8')), int(index)))
    return np.random.default_rng(root.spawn(EPISODE_STREAMS)[0])


def episode_scenario(shape: str, seed: int, index: int,
                     config: GeneratorConfig = DEFAULT_CONFIG) -> Scenario:
    """Return the scenario the evaluation runs as episode ``index`` of ``shape`` (``seed``)."""
    return generate(shape, episode_rng(shape, seed, index), config, name=f'{shape}_{index}')
