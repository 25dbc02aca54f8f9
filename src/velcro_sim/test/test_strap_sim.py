# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Tests of velcro_sim.strap_sim: exact hinge advance, irreversibility, slack, noise, finish."""

import math
import pathlib

import numpy as np
import pytest
from scipy.optimize import brentq

from velcro_estimator.strap_model import wrap_angle
from velcro_sim import generators as gen
from velcro_sim.scenarios import load_scenarios, Scenario
from velcro_sim.strap_sim import (hinge_root, HX, HY, Motion, PHI, R, ROOT_XTOL, SimConfig,
                                  StrapSim, THETA)
from velcro_sim.surface import ArcSegment, LineSegment, Surface

REPO = pathlib.Path(__file__).resolve().parents[3]
EXACT = 1e-9          # m / rad: the exactness the brief asks for
NOISELESS = SimConfig(beta_noise_std=0.0, tip_noise_std=0.0, force_noise_rel=0.0)


def _flat(tilt_deg=0.0, phi_deg=None):
    phi = math.radians(tilt_deg + 90.0 if phi_deg is None else phi_deg)
    return Scenario('flat', (LineSegment(0.65),), tilt=math.radians(tilt_deg), initial_phi=phi)


def _sims():
    """Return simulators on a few different surfaces (fixed seeds)."""
    scenarios = [_flat(), _flat(-35.0)]
    scenarios += [gen.generate(shape, np.random.default_rng(seed))
                  for shape in ('arc', 'corner') for seed in (1, 2)]
    scenarios += load_scenarios(REPO / 'config' / 'scenarios' / 'beyond_paper.yaml')
    return [StrapSim(sc, SimConfig(), np.random.default_rng(0)) for sc in scenarios]


def _right_angle_step(sim, d=0.02):
    """Bring φ - θ to 90° about the true hinge, then peel along θ + 45° (Full-Obs style)."""
    rot = sim.rotate_about_hinge(math.pi / 2 - sim.relative_angle())
    move = sim.move_tip(sim.true_state()[THETA] + math.pi / 4, d)
    return rot, move


def test_initial_state():
    sc = gen.generate('corner', np.random.default_rng(5))
    sim = StrapSim(sc, None, np.random.default_rng(0))
    state = sim.true_state()
    hinge = sc.surface().point(0.10)
    np.testing.assert_allclose(state[[HX, HY]], hinge, atol=1e-15)
    assert state[THETA] == pytest.approx(float(sc.surface().tangent_angle(0.10)))
    assert state[PHI] == pytest.approx(math.pi / 2) and state[R] == 0.10
    np.testing.assert_allclose(sim.tip, hinge + 0.10 * np.array([0.0, 1.0]), atol=1e-15)
    assert sim.hinge_s == 0.10 and not sim.finished and sim.taut
    assert sim.relative_angle() == pytest.approx(wrap_angle(math.pi / 2 - state[THETA]))


def test_flat_right_angle_peels_d_over_sqrt2_and_keeps_phi():
    sim = StrapSim(_flat(), NOISELESS, np.random.default_rng(0))
    for d in (0.01, 0.02, 0.05):
        s0, phi0 = sim.hinge_s, sim.true_state()[PHI]
        motion = sim.move_tip(sim.true_state()[THETA] + math.pi / 4, d)
        assert motion.peeled == pytest.approx(d / math.sqrt(2.0), abs=EXACT)
        assert sim.hinge_s - s0 == pytest.approx(d / math.sqrt(2.0), abs=EXACT)
        np.testing.assert_allclose(motion.path[:, PHI], phi0, atol=EXACT)
        np.testing.assert_allclose(motion.path[:, THETA], 0.0, atol=EXACT)
        assert not motion.slack


def test_tilted_flat_right_angle_also_keeps_phi():
    sim = StrapSim(_flat(-35.0), NOISELESS, np.random.default_rng(0))
    motion = sim.move_tip(math.radians(-35.0 + 45.0), 0.03)
    assert motion.peeled == pytest.approx(0.03 / math.sqrt(2.0), abs=EXACT)
    np.testing.assert_allclose(motion.path[:, PHI], math.radians(55.0), atol=EXACT)


def test_flat_matches_closed_form_of_eq3():
    """On a flat surface eq. (3) is exact: compare with its closed-form dr for many actions."""
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(200):
        sim = StrapSim(_flat(10.0, float(rng.uniform(40.0, 160.0))), NOISELESS,
                       np.random.default_rng(0))
        theta, phi, r = sim.true_state()[[THETA, PHI, R]]
        alpha, d = float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(0.0, 0.05))
        num = d * d + 2.0 * r * d * math.cos(alpha - phi)
        den = 2.0 * (r + r * math.cos(phi - theta) + d * math.cos(alpha - theta))
        expected = max(num / den, 0.0) if num > 0.0 else 0.0
        motion = sim.move_tip(alpha, d)
        if num > 0.0 and den > 0.0 and r + expected < sim.strap_length:
            checked += 1
            assert motion.peeled == pytest.approx(expected, abs=EXACT)
        elif num <= 0.0:
            assert motion.peeled == 0.0
    assert checked > 50


def test_inextensibility_on_many_surfaces():
    """After every move (and along every path) the taut tip is at distance r = s_h of C(s_h)."""
    rng = np.random.default_rng(3)
    for sim in _sims():
        surface = sim.scenario.surface()
        for step in range(12):
            if sim.finished:
                break
            if step % 3 == 2:
                motion = sim.move_tip(float(rng.uniform(-math.pi, math.pi)), 0.01)
            else:
                _, motion = _right_angle_step(sim, 0.03)
            state = sim.true_state()
            assert state[R] == sim.hinge_s
            np.testing.assert_allclose(state[[HX, HY]], surface.point(sim.hinge_s), atol=1e-15)
            assert state[THETA] == pytest.approx(float(surface.tangent_angle(sim.hinge_s)))
            gaps = np.linalg.norm(motion.tips - motion.path[:, [HX, HY]], axis=1)
            if not motion.slack:
                assert abs(np.linalg.norm(sim.tip - sim.hinge) - sim.hinge_s) < EXACT
            assert np.all(gaps <= motion.path[:, R] + EXACT)
            np.testing.assert_allclose(motion.path[:, [HX, HY]],
                                       surface.point(motion.path[:, R]), atol=1e-12)
            phis = np.arctan2(*(motion.tips - motion.path[:, [HX, HY]]).T[::-1])
            np.testing.assert_allclose(np.cos(phis - motion.path[:, PHI]), 1.0, atol=1e-9)


def test_irreversibility_and_slack_when_moving_back():
    sim = StrapSim(gen.generate('arc', np.random.default_rng(4)), None, np.random.default_rng(1))
    _right_angle_step(sim, 0.05)
    s_peeled = sim.hinge_s
    assert s_peeled > 0.10
    towards = math.atan2(*(sim.hinge - sim.tip)[::-1])
    motion = sim.move_tip(towards, 0.04)
    assert motion.peeled == 0.0 and sim.hinge_s == s_peeled
    assert np.all(np.diff(motion.path[:, R]) == 0.0)
    assert motion.slack and sim.slack and not sim.taut
    obs = sim.observe()
    assert not obs.taut and math.isnan(obs.beta)
    np.testing.assert_array_equal(obs.force, [0.0, 0.0])
    # A rotation keeps it slack; retension makes it taut again without peeling.
    assert sim.rotate_about_hinge(0.1).slack
    tense = sim.retension()
    assert not tense.slack and sim.hinge_s == s_peeled
    assert abs(np.linalg.norm(sim.tip - sim.hinge) - sim.hinge_s) < EXACT
    assert sim.observe().taut


def test_hinge_never_decreases_over_random_moves():
    rng = np.random.default_rng(9)
    sim = StrapSim(load_scenarios(REPO / 'config' / 'scenarios' / 'beyond_paper.yaml')[0],
                   None, np.random.default_rng(0))
    last = sim.hinge_s
    for _ in range(60):
        motion = sim.move_tip(float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(0, 0.03)))
        assert np.all(np.diff(motion.path[:, R]) >= 0.0)
        assert sim.hinge_s >= last and motion.peeled >= 0.0
        assert motion.peeled == pytest.approx(sim.hinge_s - last, abs=1e-15)
        last = sim.hinge_s


def test_rotation_does_not_peel():
    sim = StrapSim(gen.generate('corner', np.random.default_rng(2)), None,
                   np.random.default_rng(0))
    state0 = sim.true_state()
    motion = sim.rotate_about_hinge(-0.4)
    assert motion.peeled == 0.0 and not motion.slack and sim.hinge_s == state0[R]
    np.testing.assert_allclose(motion.path[:, PHI], state0[PHI] + np.linspace(0, -0.4, 11),
                               atol=1e-15)
    assert sim.true_state()[PHI] == pytest.approx(state0[PHI] - 0.4, abs=1e-15)
    gaps = np.linalg.norm(motion.tips - state0[[HX, HY]], axis=1)
    np.testing.assert_allclose(gaps, state0[R], atol=EXACT)
    # A move straight along the peeled part then peels (taut, pulls directly).
    assert sim.move_tip(sim.true_state()[PHI], 0.01).peeled > 0.0


def test_path_shape_follows_substeps():
    cfg = SimConfig(substeps=7)
    sim = StrapSim(_flat(), cfg, np.random.default_rng(0))
    for motion in (sim.move_tip(0.5, 0.02), sim.rotate_about_hinge(0.2), sim.retension()):
        assert isinstance(motion, Motion)
        assert motion.path.shape == (8, 5) and motion.tips.shape == (8, 2)
    motion = sim.move_tip(math.pi / 4, 0.0)
    assert motion.peeled == 0.0 and not motion.slack


def test_a_rotation_samples_its_arc_as_asked_and_ends_the_same():
    dense, plain = (StrapSim(_flat(), SimConfig(substeps=7), np.random.default_rng(0))
                    for _ in range(2))
    motion = dense.rotate_about_hinge(0.2, samples=40)
    assert motion.path.shape == (41, 5) and motion.tips.shape == (41, 2)
    plain.rotate_about_hinge(0.2)
    np.testing.assert_allclose(dense.true_state(), plain.true_state(), atol=1e-15)
    np.testing.assert_allclose(dense.tip, plain.tip, atol=1e-15)
    with pytest.raises(ValueError, match='samples'):
        dense.rotate_about_hinge(0.2, samples=0)


def test_finished_when_the_whole_strap_is_peeled():
    sc = gen.generate('arc', np.random.default_rng(6))
    sim = StrapSim(sc, None, np.random.default_rng(0))
    motion = sim.move_tip(sim.true_state()[PHI], 2.0)  # pull far along the strap
    assert motion.finished and sim.finished
    assert sim.hinge_s == sc.strap_length
    assert motion.peeled == pytest.approx(sc.strap_length - sc.initial_peeled)
    end = sc.surface().point(sc.strap_length)
    assert abs(np.linalg.norm(sim.tip - end) - sc.strap_length) < EXACT  # stops at detachment
    np.testing.assert_allclose(motion.path[-1], sim.true_state())
    assert not sim.observe().taut
    tip = sim.tip
    again = sim.move_tip(0.3, 0.1)
    assert again.finished and again.peeled == 0.0
    np.testing.assert_array_equal(sim.tip, tip)
    assert sim.rotate_about_hinge(0.3).peeled == 0.0


@pytest.mark.parametrize('shape', gen.SHAPES)
def test_right_angle_policy_peels_every_generated_shape(shape):
    for seed in range(5):
        sim = StrapSim(gen.generate(shape, np.random.default_rng(seed)), None,
                       np.random.default_rng(0))
        for _ in range(80):
            _right_angle_step(sim, 0.02)
            if sim.finished:
                break
        assert sim.finished


def test_noise_statistics():
    """Fixed seed, 20000 samples: β error std = 1° within 3 %, force std 5 % within 3 %."""
    n = 20000
    sim = StrapSim(gen.generate('arc', np.random.default_rng(0)), SimConfig(),
                   np.random.default_rng(12345))
    true_beta, tip = sim.true_beta(), sim.tip
    betas, forces, tips = np.empty(n), np.empty((n, 2)), np.empty((n, 2))
    for i in range(n):
        obs = sim.observe()
        assert obs.taut
        betas[i], forces[i], tips[i] = obs.beta, obs.force, obs.tip
    errors = np.array([wrap_angle(b - true_beta) for b in betas])
    assert np.std(errors) == pytest.approx(math.radians(1.0), rel=0.03)
    assert abs(np.mean(errors)) < 4 * math.radians(1.0) / math.sqrt(n)
    np.testing.assert_allclose(np.arctan2(forces[:, 1], forces[:, 0]), betas, atol=1e-12)
    magnitude = np.linalg.norm(forces, axis=1)
    assert np.mean(magnitude) == pytest.approx(5.0, rel=0.01)
    assert np.std(magnitude) / 5.0 == pytest.approx(0.05, rel=0.03)
    assert np.std(tips - tip, axis=0) == pytest.approx([0.0005, 0.0005], rel=0.03)
    # β = φ + π (eq. 5): the noise-free force points from the tip to the hinge.
    assert true_beta == pytest.approx(wrap_angle(sim.true_state()[PHI] + math.pi))


def test_randomness_only_from_the_injected_rng():
    def run(seed):
        np.random.seed(seed)  # the global RNG must not matter
        sim = StrapSim(_flat(), None, np.random.default_rng(42))
        sim.move_tip(math.pi / 4, 0.02)
        return [sim.observe() for _ in range(3)]

    a, b = run(1), run(2)
    for oa, ob in zip(a, b):
        np.testing.assert_array_equal(oa.tip, ob.tip)
        assert oa.beta == ob.beta
    noiseless = StrapSim(_flat(), NOISELESS, np.random.default_rng(0)).observe()
    assert noiseless.beta == pytest.approx(-math.pi / 2)
    np.testing.assert_allclose(noiseless.force, [0.0, -5.0], atol=1e-12)


@pytest.mark.parametrize('call', [
    lambda s: s.move_tip(float('nan'), 0.01), lambda s: s.move_tip(0.0, float('nan')),
    lambda s: s.move_tip(float('inf'), 0.01), lambda s: s.move_tip(0.0, float('inf')),
    lambda s: s.move_tip(0.0, -0.01), lambda s: s.rotate_about_hinge(float('nan')),
    lambda s: s.rotate_about_hinge(float('-inf')), lambda s: s.move_tip('a', 0.01),
])
def test_bad_action_arguments(call):
    sim = StrapSim(_flat(), None, np.random.default_rng(0))
    state = sim.true_state()
    with pytest.raises(ValueError):
        call(sim)
    np.testing.assert_array_equal(sim.true_state(), state)


@pytest.mark.parametrize('kwargs', [
    {'beta_noise_std': -0.1}, {'beta_noise_std': float('nan')}, {'tip_noise_std': float('inf')},
    {'force_noise_rel': -1.0}, {'tension': 0.0}, {'tension': float('nan')}, {'substeps': 0},
    {'substeps': 2.5}, {'substeps': True}, {'tip_noise_std': 'x'},
])
def test_bad_config(kwargs):
    with pytest.raises(ValueError):
        SimConfig(**kwargs)


def test_bad_constructor_arguments():
    with pytest.raises(TypeError):
        StrapSim(_flat(), None, None)
    with pytest.raises(TypeError):
        StrapSim('flat', None, np.random.default_rng(0))


def test_convex_arc_hinge_on_circle():
    sc = Scenario('arc', (ArcSegment(0.3, -2.2), LineSegment(0.05)))
    sim = StrapSim(sc, NOISELESS, np.random.default_rng(0))
    for _ in range(10):
        _right_angle_step(sim, 0.03)
        assert np.linalg.norm(sim.hinge - np.array([0.0, -0.3])) == pytest.approx(0.3, abs=1e-12)
        assert abs(np.linalg.norm(sim.tip - sim.hinge) - sim.hinge_s) < EXACT


def test_hinge_root_matches_brentq_on_a_bend_also_when_newton_leaves_the_bracket():
    # A line, a 90 deg bend of radius 4 cm, a line: tips around the bend, from near the
    # current hinge (Newton's case) to folded back along the strap (g' ~ 0 at the start:
    # bisection). 300 tips, seed 3; the root agrees with brentq's to 1e-12 m.
    surface = Surface((LineSegment(0.2), ArcSegment(0.04, math.pi / 2), LineSegment(0.3)))
    length = surface.length
    rng = np.random.default_rng(3)
    bisections = 0
    for _ in range(300):
        low = rng.uniform(0.01, 0.35)
        x, y, theta = surface.pose(low)
        ang = theta + math.pi + rng.uniform(-1.0, 1.0) * math.pi
        tip = (x + (low + rng.uniform(1e-4, 0.05)) * math.cos(ang),
               y + (low + rng.uniform(1e-4, 0.05)) * math.sin(ang))

        def g(s):
            px, py, _ = surface.pose(s)
            return math.hypot(tip[0] - px, tip[1] - py) - s
        if not g(low) > 0.0 > g(length):
            continue
        s, pose = hinge_root(surface.pose, tip, low, (x, y, theta), length)
        assert s == pytest.approx(brentq(g, low, length, xtol=ROOT_XTOL), abs=1e-12)
        assert pose == pytest.approx(surface.pose(s), abs=1e-15)
        assert abs(g(s)) < 1e-12
        slope = -((tip[0] - x) * math.cos(theta) + (tip[1] - y) * math.sin(theta)) \
            / math.hypot(tip[0] - x, tip[1] - y) - 1.0
        bisections += not low < low - g(low) / slope < length if slope < 0.0 else 1
    assert bisections >= 5
