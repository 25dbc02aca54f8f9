# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The elastic strap: tension laws (EA, spring), peel laws, stick-slip, slack, cost, seeds."""

from dataclasses import replace
import math

import numpy as np
import pytest

from velcro_sim import generators
from velcro_sim.elastic_strap import ElasticStrap, ElasticStrapConfig
from velcro_sim.scenarios import Scenario
from velcro_sim.strap_sim import SimConfig, StrapSim
from velcro_sim.surface import ArcSegment, LineSegment

# Uniform strength: no random factor, no spatial variation.
UNIFORM = ElasticStrapConfig(stiffness=400.0, strength_spread=0.0, variation_amplitude=0.0)


def flat(tilt=0.0, phi_deg=90.0):
    return Scenario('flat', (LineSegment(0.65),), tilt=tilt,
                    initial_phi=math.radians(phi_deg))


def curved():
    return Scenario('curved', (LineSegment(0.15), ArcSegment(0.25, -1.2), LineSegment(0.3)),
                    tilt=0.2)


def unit(angle):
    return np.array([math.cos(angle), math.sin(angle)])


def steady_direction(psi, stiffness=400.0):
    """Tip direction that keeps phi - theta = psi on a flat strap: H' + (1 + e) u(psi)."""
    stretch = 1.0 + 4.0 / (1.0 + math.cos(psi)) / stiffness
    return math.atan2(stretch * math.sin(psi), 1.0 + stretch * math.cos(psi))


def drive(strap, direction, distance, step=2e-5):
    """Move the tip in ticks of ``step`` metres along world angle ``direction``."""
    tip = strap.tip
    ticks = []
    for _ in range(int(round(distance / step))):
        tip = tip + step * unit(direction)
        ticks.append(strap.step(tip))
    return ticks


def test_starts_slack_by_initial_slack():
    strap = ElasticStrap(flat(), None, np.random.default_rng(0))
    assert strap.slack and not strap.taut and strap.tension == 0.0
    gap = np.linalg.norm(strap.tip - strap.hinge)
    assert gap == pytest.approx(0.1 - 0.003, abs=1e-12)
    np.testing.assert_allclose(strap.true_state(), [0.1, 0.0, 0.0, math.pi / 2, 0.1],
                               atol=1e-12)


def test_tension_is_axial_strain_times_stiffness():
    strap = ElasticStrap(flat(), UNIFORM, np.random.default_rng(0))
    hinge = strap.hinge
    tick = strap.step(hinge + (0.1 + 0.0005) * unit(math.pi / 2))
    # 400 N * 0.5 mm / 0.1 m = 2 N, below the 4 N peel force at 90 deg: no peel.
    assert tick.peeled == 0.0 and tick.taut
    assert tick.tension == pytest.approx(2.0, rel=1e-9)
    assert tick.peel_force == pytest.approx(4.0, rel=1e-12)


@pytest.mark.parametrize('psi_deg', [30.0, 60.0, 90.0, 135.0, 160.0])
def test_steady_peel_tension_follows_kendall(psi_deg):
    # On a flat strap a tip moving along steady_direction keeps phi - theta near psi;
    # every peeling tick ends with the tension at F(phi - theta) = G*w / (1 + cos psi).
    psi = math.radians(psi_deg)
    strap = ElasticStrap(flat(phi_deg=psi_deg), UNIFORM, np.random.default_rng(0))
    # Take up the slack and stretch along the strap, to just below the peel force.
    ticks = drive(strap, psi, 0.003 + 0.1 * 4.0 / (1.0 + math.cos(psi)) / 400.0 - 1e-4)
    ticks += drive(strap, steady_direction(psi), 0.05)
    peeling = [t for t in ticks if t.peeled > 0.0]
    assert len(peeling) > 100
    for t in peeling[-20:]:
        assert t.peel_force == pytest.approx(t.tension, rel=1e-6)
    actual = strap.relative_angle()
    assert actual == pytest.approx(psi, abs=math.radians(0.5))
    assert ticks[-1].tension == pytest.approx(4.0 / (1.0 + math.cos(actual)), rel=1e-6)
    # The force-limited peel: no tick peels before the tension reached F.
    first = next(i for i, t in enumerate(ticks) if t.peeled > 0.0)
    assert all(t.tension < t.peel_force for t in ticks[:first])
    assert ticks[first - 1].tension > 0.5 * ticks[first].tension


def test_peel_force_is_finite_at_90_and_steep_towards_180():
    strap = ElasticStrap(flat(), UNIFORM, np.random.default_rng(0))
    assert strap.peel_force(math.pi / 2, 0.2) == pytest.approx(4.0)
    assert strap.peel_force(0.0, 0.2) == pytest.approx(2.0)
    ratio = strap.peel_force(math.radians(170.0), 0.2) / strap.peel_force(math.pi / 2, 0.2)
    assert ratio > 60.0
    assert math.isfinite(strap.peel_force(math.pi, 0.2))


@pytest.mark.parametrize('scenario', [flat(), curved()], ids=['flat', 'curved'])
def test_inextensible_limit_is_strap_sim(scenario):
    # EA -> inf: the hinge solves |E - C(s)| = s exactly as StrapSim does.
    config = replace(UNIFORM, stiffness=1e15, initial_slack=0.0)
    elastic = ElasticStrap(scenario, config, np.random.default_rng(0))
    exact = StrapSim(scenario, SimConfig(substeps=1), np.random.default_rng(0))
    np.testing.assert_allclose(elastic.tip, exact.tip, atol=1e-15)
    theta = exact.true_state()[2]
    for offset_deg, distance in ((45.0, 0.03), (70.0, 0.02), (20.0, 0.04)):
        alpha = theta + math.radians(offset_deg)
        for _ in range(100):
            motion = exact.move_tip(alpha, distance / 100)
            elastic.step(motion.tips[-1])
            assert elastic.hinge_s == pytest.approx(exact.hinge_s, abs=1e-9)
        np.testing.assert_allclose(elastic.true_state(), exact.true_state(), atol=1e-8)
        theta = exact.true_state()[2]
    assert exact.hinge_s > 0.15   # peeled onto the arc


def test_slack_tip_feels_nothing_and_peeling_is_irreversible():
    strap = ElasticStrap(flat(), UNIFORM, np.random.default_rng(0))
    drive(strap, math.pi / 2, 0.02)
    peeled = strap.hinge_s
    assert peeled > 0.1
    ticks = drive(strap, -math.pi / 2, 0.01)
    assert strap.hinge_s == peeled
    assert all(t.peeled == 0.0 for t in ticks)
    assert strap.slack and ticks[-1].tension == 0.0 and not ticks[-1].taut


def test_finishes_when_the_end_comes_off():
    strap = ElasticStrap(flat(), UNIFORM, np.random.default_rng(0))
    ticks = drive(strap, math.pi / 2, 0.6, step=1e-4)
    assert strap.finished and strap.hinge_s == strap.strap_length
    last = [t for t in ticks if t.finished]
    assert last and all(t.tension == 0.0 for t in last)
    # Later ticks change nothing.
    state, cost = strap.true_state(), strap.cost
    strap.step(strap.tip + 0.01)
    assert strap.hinge_s == strap.strap_length and strap.cost >= cost
    assert strap.true_state()[4] == state[4]


def test_cost_of_a_flat_peel_at_90_deg_is_the_peeled_centimetres():
    strap = ElasticStrap(flat(), UNIFORM, np.random.default_rng(0))
    ticks = drive(strap, math.pi / 2, 0.0035)
    ticks += drive(strap, steady_direction(math.pi / 2), 0.05)
    peeled_cm = 100.0 * (strap.hinge_s - 0.1)
    # phi - theta stays within a degree of 90 deg: U < 1.0004, E = c1 * cm peeled (eq. 9)
    assert abs(math.degrees(strap.relative_angle()) - 90.0) < 0.5
    assert sum(t.cost for t in ticks if t.peeled > 0.0) == pytest.approx(peeled_cm, rel=5e-4)
    assert strap.cost == pytest.approx(sum(t.cost for t in ticks), rel=1e-12)
    assert not strap.forbidden


def test_rotation_costs_c2_times_angle():
    strap = ElasticStrap(flat(), UNIFORM, np.random.default_rng(0))
    hinge = strap.hinge
    radius = 0.1 - 0.003
    angles = np.linspace(math.pi / 2, math.pi / 2 + 0.2, 201)
    for angle in angles[1:]:
        strap.step(hinge + radius * unit(angle))
    assert strap.hinge_s == 0.1
    # path_cost of a rotation from psi = 0 to 0.2 about the normal: 0.2 + 0.2^3 / 3.
    assert strap.cost == pytest.approx(0.2 + 0.2 ** 3 / 3.0, rel=1e-6)


def test_forbidden_latches_on_a_peel_in_the_zone():
    strap = ElasticStrap(flat(phi_deg=3.0), UNIFORM, np.random.default_rng(0))
    drive(strap, math.radians(3.0), 0.02)
    assert strap.hinge_s > 0.1 and strap.forbidden
    ok = ElasticStrap(flat(phi_deg=10.0), UNIFORM, np.random.default_rng(0))
    drive(ok, math.radians(10.0), 0.02)
    assert ok.hinge_s > 0.1 and not ok.forbidden


def test_strength_is_seeded_and_bounded():
    scenario = generators.generate('arc', np.random.default_rng(3))
    config = ElasticStrapConfig()
    a = ElasticStrap(scenario, config, np.random.default_rng(7))
    b = ElasticStrap(scenario, config, np.random.default_rng(7))
    c = ElasticStrap(scenario, config, np.random.default_rng(8))
    assert a.strength == b.strength != c.strength
    strengths = [ElasticStrap(scenario, config, np.random.default_rng(k)).strength
                 for k in range(200)]
    assert 0.8 <= min(strengths) < 0.85 and 1.15 < max(strengths) <= 1.2
    s = np.linspace(0.0, 0.6, 601)
    variation = np.array([a.strength_at(v) for v in s]) / a.strength
    assert variation.min() >= 0.9 - 1e-12 and variation.max() <= 1.1 + 1e-12
    assert np.abs(np.diff(variation)).max() < 0.02        # smooth along s (1 mm steps)
    theta = a.true_state()[2]
    ta = drive(a, theta + math.radians(80.0), 0.03)
    tb = drive(b, theta + math.radians(80.0), 0.03)
    assert [t.tension for t in ta] == [t.tension for t in tb]
    assert a.cost == b.cost and a.hinge_s == b.hinge_s


def test_bad_input_is_rejected():
    strap = ElasticStrap(flat(), None, np.random.default_rng(0))
    with pytest.raises(ValueError, match='tip x'):
        strap.step((math.nan, 0.1))
    with pytest.raises(ValueError, match='stiffness'):
        ElasticStrapConfig(stiffness=-1.0)
    with pytest.raises(ValueError, match='peel_force'):
        ElasticStrapConfig(peel_force=math.inf)
    with pytest.raises(ValueError, match='initial_slack'):
        ElasticStrap(Scenario('short', (LineSegment(0.5),), strap_length=0.4,
                              initial_peeled=0.002), None,
                     np.random.default_rng(0))
    with pytest.raises(TypeError):
        ElasticStrap(flat(), None, 0)


def straight(peeled):
    """Return a flat strap with ``peeled`` metres peeled, the tip straight up at 90 deg."""
    return Scenario('flat', (LineSegment(0.65),), initial_peeled=peeled,
                    initial_phi=math.pi / 2)


def excess(strap, s, tip):
    """Return h(s) = |E - C(s)| - s - F(psi(s), s) c(s) from public views (c: s / EA or 1 / k)."""
    x, y, theta = strap.surface.pose(s)
    stretch = math.hypot(tip[0] - x, tip[1] - y) - s
    force = strap.peel_force(math.atan2(tip[1] - y, tip[0] - x) - theta, s)
    config = strap.config
    if config.spring_rate > 0.0:
        return stretch - force / config.spring_rate
    return stretch - force * s / config.stiffness


def test_defaults_are_the_previous_strap_bit_for_bit():
    # Regression against the strap before spring_rate, peel_law and stick-slip: every tick's
    # tension is EA * stretch / r and its peel force Kendall's; the end state equals the one the
    # previous code computed (bit-identical here; 1e-12 leaves room for brentq across scipy).
    scenario = generators.generate('arc', np.random.default_rng(3))
    strap = ElasticStrap(scenario, ElasticStrapConfig(), np.random.default_rng(7))
    ref = np.random.default_rng(7)
    k = ref.uniform(0.8, 1.2)
    phases = ref.uniform(0.0, 2.0 * math.pi, 2)
    assert strap.strength == k
    theta = strap.true_state()[2]
    tip = strap.tip
    tensions = []
    for i in range(400):
        a = theta + math.radians(70.0 + 30.0 * math.sin(i / 150.0))
        tip = tip + 1e-4 * unit(a)
        tick = strap.step(tip)
        s = strap.hinge_s
        x, y, _ = strap.surface.pose(s)
        gap = math.hypot(tip[0] - x, tip[1] - y)
        assert tick.tension == 4000.0 * max(0.0, gap - s) / s
        u = 2.0 * math.pi * s / 0.08
        wave = 0.5 * (math.sin(u + phases[0]) + math.sin(u * 1.618033988749895 + phases[1]))
        psi = math.atan2(tip[1] - strap.hinge[1], tip[0] - strap.hinge[0]) \
            - strap.surface.pose(s)[2]
        assert tick.peel_force == pytest.approx(
            k * (1.0 + 0.1 * wave) * 4.0 / max(1.0 + math.cos(psi), 1e-6), rel=1e-12)
        tensions.append(tick.tension)
    assert strap.hinge_s == pytest.approx(0.20353435696175068, rel=1e-12)
    assert strap.cost == pytest.approx(24.07562523442535, rel=1e-12)
    assert sum(tensions) == pytest.approx(28328.26399112835, rel=1e-12)


@pytest.mark.parametrize('peeled', [0.1, 0.25])
def test_spring_rate_tension_is_rate_times_stretch_whatever_r(peeled):
    config = replace(UNIFORM, spring_rate=2000.0)
    strap = ElasticStrap(straight(peeled), config, np.random.default_rng(0))
    tick = strap.step(strap.hinge + (peeled + 0.0005) * unit(math.pi / 2))
    # 2000 N/m * 0.5 mm = 1 N at r = 10 cm and 25 cm, below the 4 N peel force: no peel.
    assert tick.peeled == 0.0 and tick.taut
    assert tick.tension == pytest.approx(1.0, rel=1e-9)
    # EA's law at the same stretch scales with 1 / r: 400 N * 0.5 mm / r.
    elastic = ElasticStrap(straight(peeled), UNIFORM, np.random.default_rng(0))
    tick = elastic.step(elastic.hinge + (peeled + 0.0005) * unit(math.pi / 2))
    assert tick.tension == pytest.approx(400.0 * 0.0005 / peeled, rel=1e-9)
    assert ElasticStrapConfig().spring_rate == 0.0
    with pytest.raises(ValueError, match='spring_rate'):
        ElasticStrapConfig(spring_rate=-1.0)


@pytest.mark.parametrize('spring_rate', [0.0, 2000.0], ids=['EA', 'spring'])
@pytest.mark.parametrize('psi_deg', [45.0, 135.0])
def test_constant_law_peels_at_tension_equal_to_the_peel_force(spring_rate, psi_deg):
    # The hinge solve and the tension use the same law: after every peeling tick T = F, and
    # with the constant law F = G*w = 4 N at any angle.
    config = replace(UNIFORM, peel_law='constant', spring_rate=spring_rate)
    strap = ElasticStrap(flat(phi_deg=psi_deg), config, np.random.default_rng(0))
    ticks = drive(strap, math.radians(psi_deg), 0.03)
    peeling = [t for t in ticks if t.peeled > 0.0]
    assert len(peeling) > 100 and strap.hinge_s > 0.1 + 0.01
    for t in peeling:
        assert t.peel_force == pytest.approx(4.0, rel=1e-12)
        assert t.tension == pytest.approx(t.peel_force, rel=1e-6)
    assert abs(excess(strap, strap.hinge_s, strap.tip)) < 1e-12
    first = next(i for i, t in enumerate(ticks) if t.peeled > 0.0)
    assert all(t.tension < 4.0 for t in ticks[:first])


def test_table_law_peels_at_the_tabulated_force():
    table = {'peel_law': 'table', 'peel_table_psi': (0.0, math.radians(60.0), math.pi),
             'peel_table_factor': (2.0, 2.0, 0.5)}
    strap = ElasticStrap(flat(phi_deg=60.0), replace(UNIFORM, **table), np.random.default_rng(0))
    ticks = drive(strap, math.radians(60.0), 0.03)
    peeling = [t for t in ticks if t.peeled > 0.0]
    assert peeling
    psi = math.degrees(strap.relative_angle())
    expected = 4.0 * (2.0 if psi <= 60.0 else 2.0 - 1.5 * (psi - 60.0) / 120.0)
    assert peeling[-1].tension == pytest.approx(expected, rel=1e-6)


def test_stick_slip_hinge_sticks_and_slips_at_the_first_balance():
    config = replace(UNIFORM, peel_law='constant', stick_slip_amplitude=0.3,
                     stick_slip_spacing=0.005)
    strap = ElasticStrap(flat(), config, np.random.default_rng(2))
    tip = strap.tip
    peeling = []
    for _ in range(1500):
        s_old = strap.hinge_s
        tip = tip + 2e-5 * unit(math.pi / 2)
        tick = strap.step(tip)
        if tick.peeled > 0.0:
            peeling.append(tick)
            # Force balance at the new hinge, and no earlier balance was skipped: h > 0 on a
            # grid from the old hinge to the new one (the hinge stops at the first root).
            assert tick.tension == pytest.approx(tick.peel_force, rel=1e-6)
            grid = np.linspace(s_old, strap.hinge_s, 200)[:-1]
            assert all(excess(strap, s, tip) > 0.0 for s in grid)
    assert strap.hinge_s > 0.1 + 5 * 0.005
    # The tension follows the sawtooth (constant law: F = 4 N * m(s), m in 1 -+ 0.3): it builds
    # up to near 1.3 * 4 N while the hinge sticks (advancing 0.02 mm a tick with the tip), then
    # the hinge slips over half a millimetre in one tick and holds early in the next period.
    tensions = np.array([t.tension for t in peeling])
    assert tensions.min() < 0.8 * 4.0 and tensions.max() > 1.25 * 4.0
    assert tensions.max() <= 1.3 * 4.0 + 1e-6
    slips = [i for i, t in enumerate(peeling) if t.peeled > 4e-4]
    assert len(slips) >= 5
    assert all(peeling[i - 1].tension > 1.2 * 4.0 and peeling[i].tension < 0.8 * 4.0
               for i in slips)


def test_a_grip_that_slips_loses_the_tension_and_keeps_the_hinge():
    # The strap slides 3 cm through the gripper once its hinge reaches 12 cm: the free
    # part is 3 cm longer, so the taut tip is slack until it is 3 cm further out.
    config = replace(UNIFORM, grip_slip_at=0.12, grip_slip_length=0.03)
    strap = ElasticStrap(flat(), config, np.random.default_rng(0))
    plain = ElasticStrap(flat(), UNIFORM, np.random.default_rng(0))
    direction = steady_direction(math.pi / 2)
    while plain.hinge_s < 0.12:
        for one in (strap, plain):
            drive(one, direction, 1e-4)
        if plain.hinge_s < 0.12:
            assert strap.tension == pytest.approx(plain.tension)     # the same before
    assert plain.tension > 1.0 and strap.slack and strap.tension == 0.0
    slipped = strap.hinge_s
    assert strap.true_state()[4] == pytest.approx(slipped)          # r: the length peeled
    out = strap.tip - strap.hinge
    gap = float(np.linalg.norm(out))
    drive(strap, math.atan2(out[1], out[0]), slipped + 0.03 - gap - 5e-4)
    assert strap.slack and strap.hinge_s == slipped                 # 0.5 mm short
    drive(strap, math.atan2(out[1], out[0]), 1e-3)
    assert strap.taut and strap.tension > 0.0 and strap.hinge_s == slipped
