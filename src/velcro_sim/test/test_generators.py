# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Tests of velcro_sim.generators: the paper's parameter ranges and the built surfaces."""

import math

import numpy as np
import pytest

from velcro_sim import generators as gen
from velcro_sim.surface import ArcSegment, LineSegment

N_SEEDS = 400


def test_module_constants_match_the_paper_and_the_default_config():
    assert gen.SHAPES == ('flat', 'arc', 'corner')
    assert gen.STRAP_LENGTH == 0.60 and gen.INITIAL_PEELED == 0.10
    assert gen.INITIAL_PHI_DEG == 90.0
    assert gen.TILT_RANGE_DEG == (-60.0, 60.0)
    assert gen.ARC_RADIUS_RANGE == (0.20, 0.40)
    assert gen.CORNER_RADIUS_RANGE == (0.04, 0.15)
    assert gen.CORNER_ANGLE_DEG == -90.0
    assert gen.AFTER_RATIO_RANGE == (0.3, 0.7)
    cfg = gen.DEFAULT_CONFIG
    assert (cfg.tilt_range_deg, cfg.arc_radius_range, cfg.corner_radius_range,
            cfg.after_ratio_range, cfg.corner_angle_deg, cfg.end_margin) == (
        gen.TILT_RANGE_DEG, gen.ARC_RADIUS_RANGE, gen.CORNER_RADIUS_RANGE,
        gen.AFTER_RATIO_RANGE, gen.CORNER_ANGLE_DEG, gen.END_MARGIN)


def _in_range(values, bounds, cover=0.05):
    """Assert all values lie in bounds and that both ends are approached (uniform sample)."""
    low, high = bounds
    values = np.asarray(values)
    assert values.min() >= low and values.max() <= high
    span = high - low
    assert values.min() < low + cover * span and values.max() > high - cover * span


@pytest.mark.parametrize('shape', gen.SHAPES)
def test_common_fields_and_tilt_range(shape):
    tilts = []
    for seed in range(N_SEEDS):
        sc = gen.generate(shape, np.random.default_rng(seed))
        # The tilt is the tangent angle at the initial hinge (module docstring).
        tilts.append(math.degrees(sc.surface().tangent_angle(sc.initial_peeled)))
        assert sc.strap_length == pytest.approx(0.60)
        assert sc.initial_peeled == pytest.approx(0.10)
        assert sc.initial_phi == pytest.approx(math.pi / 2)
        assert sc.surface().length == pytest.approx(0.60 + gen.END_MARGIN, abs=1e-12)
        assert isinstance(sc.segments[-1], LineSegment)
    _in_range(tilts, gen.TILT_RANGE_DEG)


def test_flat_is_one_line():
    sc = gen.generate('flat', np.random.default_rng(3))
    assert sc.segments == (LineSegment(0.65),)


def test_arc_radius_range_and_whole_strap_on_the_arc():
    radii = []
    for seed in range(N_SEEDS):
        sc = gen.generate('arc', np.random.default_rng(seed))
        arc, margin = sc.segments
        assert isinstance(arc, ArcSegment) and margin == LineSegment(gen.END_MARGIN)
        radii.append(arc.radius)
        assert arc.angle < 0.0  # convex
        assert arc.arc_length == pytest.approx(sc.strap_length, abs=1e-12)
    _in_range(radii, gen.ARC_RADIUS_RANGE)


def test_corner_radius_angle_and_ratio():
    radii, ratios = [], []
    for seed in range(N_SEEDS):
        sc = gen.generate('corner', np.random.default_rng(seed))
        before, corner, after = sc.segments
        assert isinstance(before, LineSegment) and isinstance(after, LineSegment)
        assert isinstance(corner, ArcSegment)
        assert corner.angle == pytest.approx(math.radians(gen.CORNER_ANGLE_DEG))
        after_on_strap = after.length - gen.END_MARGIN
        flat = before.length + after_on_strap
        assert before.length + corner.arc_length + after_on_strap == pytest.approx(0.60)
        assert before.length > sc.initial_peeled  # the start hinge is on the first flat
        radii.append(corner.radius)
        ratios.append(after_on_strap / flat)
    _in_range(radii, gen.CORNER_RADIUS_RANGE)
    _in_range(ratios, gen.AFTER_RATIO_RANGE)


@pytest.mark.parametrize('shape', gen.SHAPES)
def test_sample_parameters_match_build_and_are_deterministic(shape):
    params = gen.sample_parameters(shape, np.random.default_rng(11))
    assert params == gen.sample_parameters(shape, np.random.default_rng(11))
    sc = gen.build(shape, params)
    assert sc.surface().tangent_angle(sc.initial_peeled) == pytest.approx(
        math.radians(params['tilt_deg']), abs=1e-12)
    if shape != 'flat':
        assert sc.segments[1 if shape == 'corner' else 0].radius == params['radius']
    assert gen.generate(shape, np.random.default_rng(11)) == sc


def test_bad_arguments():
    with pytest.raises(ValueError):
        gen.generate('spiral', np.random.default_rng(0))
    with pytest.raises(TypeError):
        gen.generate('flat', 0)
    with pytest.raises(ValueError):
        gen.GeneratorConfig(arc_radius_range=(0.4, 0.2))
    with pytest.raises(ValueError):
        gen.GeneratorConfig(corner_radius_range=(0.04, 0.5))


@pytest.mark.parametrize('shape', gen.SHAPES)
def test_start_angle_is_inside_the_tilt_band(shape):
    # phi0 - theta0 = 90 deg - tilt in [30, 150] deg for every shape.
    for seed in range(N_SEEDS):
        sc = gen.generate(shape, np.random.default_rng(seed))
        theta0 = sc.surface().tangent_angle(sc.initial_peeled)
        rel = math.degrees(sc.initial_phi - theta0)
        assert 30.0 - 1e-9 <= rel <= 150.0 + 1e-9


def test_tilt_of_the_whole_surface_when_asked():
    config = gen.GeneratorConfig(tilt_at_initial_hinge=False)
    params = gen.sample_parameters('arc', np.random.default_rng(5), config)
    sc = gen.build('arc', params, config)
    assert sc.tilt == pytest.approx(math.radians(params['tilt_deg']))
    radius = sc.segments[0].radius
    assert sc.surface().tangent_angle(sc.initial_peeled) == pytest.approx(
        sc.tilt - sc.initial_peeled / radius)
