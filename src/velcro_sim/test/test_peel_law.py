# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Kendall's peel law with a strap's random strength (velcro_sim.peel_law)."""

import math

import numpy as np
import pytest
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
