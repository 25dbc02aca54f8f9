# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The peel laws (Kendall, constant, table) with a random strength and stick-slip (peel_law)."""

import math

import numpy as np
import pytest
from velcro_estimator import params
from velcro_sim.elastic_strap import ElasticStrap, ElasticStrapConfig
from velcro_sim.generators import generate
from velcro_sim.peel_law import PeelLaw


def test_kendall_law_with_a_uniform_strength():
    law = PeelLaw(4.0, 0.0, 0.0, 0.08, np.random.default_rng(0))
    assert law.strength == 1.0
    for psi_deg in (30.0, 80.0, 90.0, 120.0, 150.0):
        psi = math.radians(psi_deg)
        assert law.peel_force(psi, 0.2) == pytest.approx(4.0 / (1.0 + math.cos(psi)), rel=1e-12)
    # Finite (floored) at 180 deg, where the law has its pole.
    assert math.isfinite(law.peel_force(math.pi, 0.2)) and law.peel_force(math.pi, 0.2) > 1e5


def test_strength_bounds_and_variation():
    laws = [PeelLaw(4.0, 0.2, 0.1, 0.08, np.random.default_rng(k)) for k in range(200)]
    k = np.array([law.strength for law in laws])
    assert k.min() >= 0.8 and k.max() <= 1.2 and k.std() > 0.05
    s = np.linspace(0.0, 0.6, 301)
    ratio = np.array([laws[0].strength_at(v) for v in s]) / laws[0].strength
    assert ratio.min() >= 0.9 - 1e-12 and ratio.max() <= 1.1 + 1e-12 and ratio.std() > 0.01


def test_the_elastic_strap_peels_by_the_same_law():
    # Same seed, same draws: the ROS simulator's strap and the law agree exactly.
    config = ElasticStrapConfig()
    scenario = generate('flat', np.random.default_rng(3))
    strap = ElasticStrap(scenario, config, np.random.default_rng(11))
    law = PeelLaw.from_config(config, np.random.default_rng(11))
    assert strap.strength == law.strength
    for s in (0.1, 0.25, 0.4):
        assert strap.peel_force(1.2, s) == law.peel_force(1.2, s)


def _old_kendall(rng, peel_force=4.0, spread=0.2, amplitude=0.1, wavelength=0.08):
    """Return F(psi, s) of the Kendall-only law as it was before the other laws (same draws)."""
    k = rng.uniform(1.0 - spread, 1.0 + spread)
    phases = rng.uniform(0.0, 2.0 * math.pi, 2)

    def force(psi, s):
        u = 2.0 * math.pi * s / wavelength
        wave = 0.5 * (math.sin(u + phases[0]) + math.sin(u / (1.0 / 1.618033988749895)
                                                         + phases[1]))
        return k * (1.0 + amplitude * wave) * peel_force / max(1.0 + math.cos(psi), 1e-6)
    return force


def test_defaults_are_the_kendall_law_bit_for_bit_and_draw_nothing_more():
    for seed in (0, 5, 11):
        rng, ref = np.random.default_rng(seed), np.random.default_rng(seed)
        law = PeelLaw.from_config(ElasticStrapConfig(), rng)
        old = _old_kendall(ref)
        assert law.law == 'kendall' and not law.stick_slip
        for psi in (0.0, 0.3, 1.0, math.pi / 2, 2.0, 3.1, math.pi, -0.7):
            for s in (0.05, 0.2, 0.41):
                assert law.peel_force(psi, s) == old(psi, s)
        # The same random stream consumed: the next draws agree.
        assert rng.random() == ref.random()


def test_constant_law_is_independent_of_the_angle():
    law = PeelLaw(4.0, 0.2, 0.1, 0.08, np.random.default_rng(3), law='constant')
    for s in (0.1, 0.33):
        expected = law.strength_at(s) * 4.0
        for psi_deg in (0.0, 30.0, 90.0, 150.0, 179.0, -60.0):
            force = law.peel_force(math.radians(psi_deg), s)
            assert force == pytest.approx(expected, rel=1e-15)
    assert law.peel_force(math.radians(30.0), 0.2) == law.peel_force(math.radians(150.0), 0.2)
    # Kendall's law at 90 deg is the constant law; at 150 deg it is 7.5 times larger.
    kendall = PeelLaw(4.0, 0.2, 0.1, 0.08, np.random.default_rng(3))
    assert kendall.peel_force(math.pi / 2, 0.2) == pytest.approx(law.peel_force(0.0, 0.2))
    assert kendall.peel_force(math.radians(150.0), 0.2) > 7.0 * law.peel_force(0.0, 0.2)


def test_table_law_reproduces_its_points_interpolates_and_holds_its_ends():
    psi = [math.radians(v) for v in (20.0, 90.0, 160.0)]
    law = PeelLaw(4.0, 0.0, 0.0, 0.08, np.random.default_rng(0), law='table',
                  table_psi=psi, table_factor=[0.5, 1.0, 3.0])
    assert law.strength_at(0.3) == 1.0

    def force(deg):
        return law.peel_force(math.radians(deg), 0.3)
    for deg, factor in ((20.0, 0.5), (90.0, 1.0), (160.0, 3.0)):
        assert force(deg) == pytest.approx(4.0 * factor, rel=1e-12)
    assert force(55.0) == pytest.approx(4.0 * 0.75, rel=1e-12)        # halfway 0.5 -> 1
    assert force(125.0) == pytest.approx(4.0 * 2.0, rel=1e-12)        # halfway 1 -> 3
    assert force(107.5) == pytest.approx(4.0 * 1.5, rel=1e-12)
    assert force(0.0) == force(5.0) == pytest.approx(2.0, rel=1e-12)  # held below 20 deg
    assert force(175.0) == force(180.0) == pytest.approx(12.0, rel=1e-12)
    # Read at |psi| wrapped to [0, 180] deg, like Kendall's cos psi.
    assert force(-90.0) == pytest.approx(force(90.0), rel=1e-12)
    assert force(90.0 + 360.0) == pytest.approx(force(90.0), rel=1e-12)


def test_table_and_law_are_validated():
    ok = {'peel_law': 'table', 'peel_table_psi': (0.0, 1.0), 'peel_table_factor': (1.0, 2.0)}
    ElasticStrapConfig(**ok)
    bad = [{'peel_table_psi': (0.0,), 'peel_table_factor': (1.0,)},
           {'peel_table_factor': (1.0, 2.0, 3.0)},
           {'peel_table_psi': (1.0, 1.0)},
           {'peel_table_psi': (1.0, 0.5)},
           {'peel_table_psi': (-0.1, 1.0)},
           {'peel_table_psi': (0.0, math.pi + 1e-9)},
           {'peel_table_psi': (0.0, math.nan)},
           {'peel_table_factor': (1.0, 0.0)},
           {'peel_table_factor': (1.0, -2.0)},
           {'peel_table_factor': (1.0, math.inf)}]
    for change in bad:
        with pytest.raises(ValueError, match='peel_table_psi / peel_table_factor'):
            ElasticStrapConfig(**{**ok, **change})
    with pytest.raises(ValueError, match='peel_law'):
        ElasticStrapConfig(peel_law='griffith')
    with pytest.raises(ValueError, match='peel law'):
        PeelLaw(4.0, 0.0, 0.0, 0.08, np.random.default_rng(0), law='griffith')
    with pytest.raises(ValueError, match='table_psi'):
        PeelLaw(4.0, 0.0, 0.0, 0.08, np.random.default_rng(0), law='table')


def test_table_as_ros_parameters_in_degrees():
    config = params.from_params(ElasticStrapConfig, {
        'peel_law': 'table', 'peel_table_psi_deg': [0.0, 90.0, 180.0],
        'peel_table_factor': [2.0, 1.0, 0.5]})
    assert config.peel_table_psi == (0.0, math.pi / 2, math.pi)
    assert config.peel_table_factor == (2.0, 1.0, 0.5)
    assert params.to_params(config)['peel_table_psi_deg'] == [0.0, 90.0, 180.0]
    with pytest.raises(ValueError, match='increase strictly'):
        params.from_params(ElasticStrapConfig, {'peel_table_psi_deg': [0.0, 190.0]})


def test_stick_slip_is_a_sawtooth_of_mean_one_and_range_the_amplitude():
    spacing, amplitude = 0.005, 0.3
    law = PeelLaw(4.0, 0.0, 0.0, 0.08, np.random.default_rng(4), stick_slip_amplitude=amplitude,
                  stick_slip_spacing=spacing)
    assert law.stick_slip
    s = np.arange(0.0, 0.5, 1e-5)                  # 100 periods, 500 samples each
    m = np.array([law.strength_at(v) for v in s])
    # Mean over whole periods 1 (grid error 1e-3 / 2 of the range); range 1 -+ amplitude.
    assert m.mean() == pytest.approx(1.0, abs=1e-3)
    assert m.min() == pytest.approx(1.0 - amplitude, abs=1e-3) and m.min() >= 1.0 - amplitude
    assert m.max() == pytest.approx(1.0 + amplitude, abs=1e-3) and m.max() < 1.0 + amplitude
    # Rises over each period (by 2 a / 500 per sample), then drops by about 2 a once per period.
    steps = np.diff(m)
    drops = steps[steps < 0.0]
    assert len(drops) in (99, 100)
    np.testing.assert_allclose(drops, -2.0 * amplitude, atol=2e-3)
    np.testing.assert_allclose(steps[steps > 0.0], 2.0 * amplitude * 1e-5 / spacing, rtol=1e-6)
    # A drop lies just past before_next_drop, within a margin far below the sample spacing.
    for v in (0.0, 0.1234, 0.3):
        end = law.before_next_drop(v)
        assert v < end <= v + spacing
        assert law.stick_slip_at(end) > 1.0 + amplitude - 1e-6
        assert law.stick_slip_at(end + 1e-9) < 1.0 - amplitude + 1e-6


def test_stick_slip_phase_is_random_and_drawn_only_when_on():
    def law(seed, amplitude):
        return PeelLaw(4.0, 0.2, 0.1, 0.08, np.random.default_rng(seed),
                       stick_slip_amplitude=amplitude)
    assert law(1, 0.2).stick_slip_at(0.1) != law(2, 0.2).stick_slip_at(0.1)
    assert law(1, 0.2).stick_slip_at(0.1) == law(1, 0.2).stick_slip_at(0.1)
    # Off: no phase drawn, the strength is k (1 + v) exactly; on: one more draw.
    off, ref = np.random.default_rng(9), np.random.default_rng(9)
    PeelLaw(4.0, 0.2, 0.1, 0.08, off)
    ref.uniform(size=3)
    assert off.random() == ref.random()
    on, ref = np.random.default_rng(9), np.random.default_rng(9)
    PeelLaw(4.0, 0.2, 0.1, 0.08, on, stick_slip_amplitude=0.2)
    ref.uniform(size=4)
    assert on.random() == ref.random()
    # Combined with k and v: the product of the factors, always positive at the extremes.
    worst = PeelLaw(4.0, 0.9, 0.9, 0.08, np.random.default_rng(0), stick_slip_amplitude=0.9)
    assert min(worst.strength_at(v) for v in np.linspace(0.0, 0.6, 2001)) > 0.0


def test_variation_of_30_percent_is_allowed():
    config = ElasticStrapConfig(variation_amplitude=0.3, strength_spread=0.0)
    law = PeelLaw.from_config(config, np.random.default_rng(1))
    ratio = np.array([law.strength_at(v) for v in np.linspace(0.0, 2.0, 4001)])
    assert ratio.min() >= 0.7 - 1e-12 and ratio.max() <= 1.3 + 1e-12
    assert ratio.max() - ratio.min() > 0.4
