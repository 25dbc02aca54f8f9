# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Tests of Algorithm 1, the Full-Obs baseline, the forbidden zone and the guard."""

from dataclasses import dataclass, replace
import math
import os

import numpy as np
import pytest
from velcro_controller.planner import (
    forbidden_zone, FullObsPlanner, HeuristicPlanner, load_planner_yaml, PlannerConfig)


@dataclass
class StubEstimate:
    """The fields of the filter's Estimate the planner reads."""

    mean: np.ndarray
    health_index: float = 0.0
    diverged: bool = False
    reinitialized: bool = False


# Algorithm 1 exactly, and Algorithm 1 with the look-ahead guard (the addition
# these tests exercise) but without the exploration schedule of the defaults.
ALG1 = PlannerConfig().paper_exact()
GUARD = replace(ALG1, guard_enabled=True, explore_on_divergence=True)


def est(theta, phi, z=0.0, r=0.2):
    return StubEstimate(np.array([0.1, 0.02, theta, phi, r]), z)


def test_algorithm1_sequence_with_exploration():
    planner = HeuristicPlanner(ALG1, np.random.default_rng(0))
    theta, phi = 0.3, 0.3 + math.radians(70.0)
    # 1. reorient: A = [0, 0, 1, pi/2 - (phi - theta)], then F1 and F2.
    step = planner.next_step(est(theta, phi))
    assert step.phase == 'reorient'
    assert step.action.s == 1 and step.action.d == 0.0
    assert step.action.dphi == pytest.approx(math.radians(20.0))
    assert step.updates == ('F1', 'F2') and not step.run_theta_estimator
    # 2. peel: A = [theta + pi/4, 1 cm, 0, 0], then F1 only.
    phi = theta + math.pi / 2
    step = planner.next_step(est(theta, phi))
    assert step.phase == 'peel' and step.action.s == 0
    assert step.action.alpha == pytest.approx(theta + math.pi / 4)
    assert step.action.d == pytest.approx(0.01)
    assert step.updates == ('F1',)
    # 3. z = 1 forces s = 1: explore A = [0, 0, 1, -pi/4], F1, F2, theta estimator, F3.
    step = planner.next_step(est(theta, phi, z=1.0))
    assert step.phase == 'explore' and step.action.s == 1
    assert step.action.dphi == pytest.approx(-math.pi / 4)
    assert step.updates == ('F1', 'F2', 'F3') and step.run_theta_estimator
    # 4. back at the top of the loop: reorient by +pi/4.
    step = planner.next_step(est(theta, phi - math.pi / 4))
    assert step.phase == 'reorient'
    assert step.action.dphi == pytest.approx(math.pi / 4)


def test_algorithm1_no_exploration_when_z_is_zero_and_aligned():
    planner = HeuristicPlanner(ALG1, np.random.default_rng(1))
    theta = -0.4
    phi = theta + math.pi / 2
    phases = [planner.next_step(est(theta, phi, z=0.0)).phase for _ in range(6)]
    # Aligned within tolerance: no reorientation; z = 0 never explores.
    assert phases == ['peel'] * 6


def test_exploration_draw_uses_injected_generator():
    z = 0.5
    planner = HeuristicPlanner(ALG1, np.random.default_rng(42))
    reference = np.random.default_rng(42)
    theta = 0.1
    phi = theta + math.pi / 2
    step = planner.next_step(est(theta, phi, z=z))
    assert step.phase == 'peel'
    explored = 0
    for _ in range(40):
        # After each peel the planner draws once: explore if rand() < z.
        expect_explore = reference.random() < z
        step = planner.next_step(est(theta, phi, z=z))
        if expect_explore:
            explored += 1
            assert step.phase == 'explore'
            # The loop then starts with a reorientation back to pi/2, then peels.
            step = planner.next_step(est(theta, phi - math.pi / 4, z=z))
            assert step.phase == 'reorient'
            step = planner.next_step(est(theta, phi, z=z))
        assert step.phase == 'peel'
    assert 5 < explored < 35


def test_same_seed_same_actions():
    def run(seed):
        planner = HeuristicPlanner(GUARD, np.random.default_rng(seed))
        return [planner.next_step(est(0.2, 0.2 + math.pi / 2, z=0.3)).phase
                for _ in range(50)]

    assert run(3) == run(3)


def test_divergence_flag_forces_exploration():
    planner = HeuristicPlanner(replace(ALG1, explore_on_divergence=True), np.random.default_rng(0))
    e = est(0.0, math.pi / 2)
    assert planner.next_step(e).phase == 'peel'
    e.diverged = True
    assert planner.next_step(e).phase == 'explore'


@pytest.mark.parametrize('explore_dphi_deg', [30.0, -45.0])
def test_a_requested_exploration_comes_next_in_any_phase_toward_shallow_peel(
        explore_dphi_deg):
    # The loop requests it after a peel stopped at the force limit: psi is steep.
    cfg = replace(ALG1, explore_dphi=math.radians(explore_dphi_deg))
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    aligned = est(0.0, math.pi / 2)
    assert planner.next_step(aligned).phase == 'peel'
    for _ in range(2):          # after a peel (explore phase) and after an exploration
        planner.request_exploration()
        step = planner.next_step(aligned)
        assert step.phase == 'explore'
        assert step.action.dphi == pytest.approx(-math.radians(abs(explore_dphi_deg)))
    # Then Algorithm 1 goes on: reorient (here already aligned), peel.
    assert planner.next_step(aligned).phase == 'peel'


def test_a_force_limit_stop_in_the_blind_phase_turns_shallow_and_probes_from_there():
    """
    A blind probe that stopped at the force limit is not followed by the steep turn.

    On the ROS graph a steep start (arc 2 of seed 0) stopped three probes in a row
    at 30 N, each followed by +30 deg, and failed; turned shallow, it peels.
    """
    cfg = PlannerConfig()                 # the shipped one: explorations of +30 deg
    assert cfg.explore_until_theta and cfg.explore_dphi > 0.0
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    e = est(0.0, math.pi / 2)
    e.theta_fit = None
    steps = [planner.next_step(e) for _ in range(3)]
    assert [step.phase for step in steps] == ['explore', 'reorient', 'peel']
    planner.request_exploration()
    turn = planner.next_step(e)
    assert turn.phase == 'explore' and turn.action.dphi == pytest.approx(-cfg.explore_dphi)
    # Not undone: the strap turned shallow, and the next probe starts from there
    # (Algorithm 1's alpha on the prior's theta, phi - 90 deg, of the new phi).
    shallow = est(0.0, math.pi / 2 - cfg.explore_dphi)
    shallow.theta_fit = None
    probe = planner.next_step(shallow)
    assert probe.phase == 'peel'
    assert probe.action.alpha == pytest.approx(
        math.pi / 2 - cfg.explore_dphi - math.pi / 2 + cfg.peel_offset - cfg.convex_margin / 2)


def test_forbidden_zone_rule():
    deg = math.radians
    assert forbidden_zone(deg(4.9), 0.0)
    assert not forbidden_zone(deg(5.1), 0.0)
    assert not forbidden_zone(deg(174.9), 0.0)
    assert forbidden_zone(deg(175.1), 0.0)
    assert forbidden_zone(deg(-10.0), 0.0)          # folded over the attached part
    assert forbidden_zone(deg(185.0), 0.0)          # wraps to -175
    assert not forbidden_zone(deg(90.0 + 360.0), 0.0)
    assert not forbidden_zone(deg(30.0) + 1.0, 1.0)
    assert forbidden_zone(deg(12.0), 0.0, margin_deg=15.0)
    mask = forbidden_zone(np.radians([1.0, 90.0, 179.0]), np.zeros(3))
    assert mask.tolist() == [True, False, True]
    with pytest.raises(ValueError):
        forbidden_zone(0.0, 0.0, margin_deg=-1.0)


def _guard_case(fraction_risky, risky_theta_deg=60.0, risky_r=0.01, n=100):
    parts = np.tile(np.array([0.0, 0.0, 0.0, math.pi / 2, 0.2]), (n, 1))
    k = int(round(fraction_risky * n))
    parts[:k, 2] = math.radians(risky_theta_deg)
    parts[:k, 4] = risky_r
    return est(0.0, math.pi / 2), parts


def test_guard_shortens_the_step():
    # 20 % of the particles (theta 60 deg above the mean, r = 1 cm) would end at
    # phi - theta = 9.7 deg after a 1 cm peel (inside 5 + 10 deg) but 17.9 deg
    # after 5 mm: the guard halves the step.
    e, parts = _guard_case(0.2)
    planner = HeuristicPlanner(GUARD, np.random.default_rng(0))
    step = planner.next_step(e, parts)
    assert step.phase == 'peel' and step.guarded
    assert step.action.d == pytest.approx(0.005)
    assert planner.guard_stats.shortened == 1
    # Without the guard the full step is commanded.
    planner = HeuristicPlanner(ALG1, np.random.default_rng(0))
    step = planner.next_step(e, parts)
    assert step.phase == 'peel' and not step.guarded
    assert step.action.d == pytest.approx(0.01)


def test_guard_explores_when_the_hinge_track_is_long_enough():
    # Half of the particles say the strap is folded back (phi - theta = 170 deg):
    # no step is safe.
    e, parts = _guard_case(0.5, risky_theta_deg=-80.0, risky_r=0.2)
    planner = HeuristicPlanner(replace(GUARD, guard_explore_baseline=0.03),
                               np.random.default_rng(0))
    # First call: no hinge track since the start, so the guard peels its shortest step.
    step = planner.next_step(e, parts)
    assert (step.phase, step.guarded) == ('peel', True)
    assert step.action.d == pytest.approx(GUARD.guard_min_step)
    assert planner.guard_stats.gave_up == 1
    # 4 cm later (>= the 3 cm baseline) it explores instead: F1, F2, theta estimator, F3.
    e.mean[4] += 0.04
    step = planner.next_step(e, parts)
    assert (step.phase, step.guarded) == ('explore', True)
    assert step.updates == ('F1', 'F2', 'F3') and step.run_theta_estimator
    assert planner.guard_stats.explorations == 1
    # Right after the exploration the track has not grown: shortest step again.
    e.mean[3] = e.mean[2] + math.pi / 2
    step = planner.next_step(e, parts)
    assert step.phase == 'peel' and step.guarded
    # Weighted: the risky particles carry no weight, so the full step is fine.
    weights = np.where(np.arange(len(parts)) < 50, 1e-6, 1.0)
    planner = HeuristicPlanner(GUARD, np.random.default_rng(0))
    step = planner.next_step(e, parts, weights)
    assert step.phase == 'peel' and step.action.d == pytest.approx(0.01)


def test_guard_flags_run_away_peels():
    # Near phi - theta = 175 deg a 1 cm tip move peels decimetres (eq. 3): at risk.
    planner = HeuristicPlanner(replace(GUARD, guard_margin_deg=0.0, guard_curvature=0.0),
                               np.random.default_rng(0))
    state = np.array([0.0, 0.0, 0.0, math.radians(170.0), 0.1])
    alpha = math.radians(125.0)    # 45 deg below the strap, as after a wrong reorientation
    assert planner.peel_risk(state, None, None, alpha, 0.01) == 1.0
    assert planner.peel_risk(state, None, None, alpha, 0.0005) == 0.0


def test_full_obs_reorients_exactly_then_peels_on_the_bisector():
    planner = FullObsPlanner(PlannerConfig())
    theta = 0.7
    state = np.array([0.1, 0.0, theta, theta + 1.2, 0.1])
    step = planner.next_step(state)
    assert step.phase == 'reorient' and step.updates == ()
    assert step.action.dphi == pytest.approx(math.pi / 2 - 1.2, abs=1e-12)
    state[3] = theta + math.pi / 2
    step = planner.next_step(state)
    assert step.phase == 'peel'
    assert step.action.alpha == pytest.approx(theta + math.pi / 4)
    assert step.action.d == pytest.approx(PlannerConfig().step_length)
    with pytest.raises(ValueError):
        planner.next_step(np.array([0.0, 0.0, np.nan, 0.0, 0.1]))


@pytest.mark.parametrize('kwargs, field', [
    ({'step_length': 0.0}, 'step_length'),
    ({'step_length': float('nan')}, 'step_length'),
    ({'peel_offset': math.pi}, 'peel_offset'),
    ({'explore_dphi': 0.0}, 'explore_dphi'),
    ({'reorient_tolerance': -0.1}, 'reorient_tolerance'),
    ({'guard_risk': 1.5}, 'guard_risk'),
    ({'guard_min_step': 0.02}, 'guard_min_step'),
    ({'guard_explore_baseline': -0.1}, 'guard_explore_baseline'),
    ({'guard_curvature': float('inf')}, 'guard_curvature'),
    ({'guard_enabled': 'yes'}, 'guard_enabled'),
    ({'forbidden_margin_deg': 50.0}, 'forbidden_margin_deg'),
    ({'blind_step': 0.02}, 'blind_step'),
    ({'reorient_gain': 0.0}, 'reorient_gain'),
    ({'reorient_gain': 1.5}, 'reorient_gain'),
    ({'reorient_full': float('nan')}, 'reorient_full'),
    ({'explore_dphi_measured': 0.0}, 'explore_dphi_measured'),
    ({'explore_dphi_measured': 2.0}, 'explore_dphi_measured'),
    ({'explore_drift': -0.1}, 'explore_drift'),
    ({'explore_drift': float('nan')}, 'explore_drift'),
])
def test_config_validation(kwargs, field):
    with pytest.raises((ValueError, TypeError), match=field):
        PlannerConfig(**kwargs)


def test_config_from_dict_and_yaml(tmp_path):
    cfg = PlannerConfig.from_dict({'step_length': 0.005, 'reorient_tolerance_deg': 2.0})
    assert cfg.step_length == 0.005
    assert cfg.reorient_tolerance == pytest.approx(math.radians(2.0))
    with pytest.raises(ValueError, match='unknown'):
        PlannerConfig.from_dict({'bogus': 1})
    path = tmp_path / 'planner.yaml'
    path.write_text('velcro_planner:\n  ros__parameters:\n    guard_enabled: true\n')
    assert load_planner_yaml(str(path)).guard_enabled is True
    path.write_text('other: {}\n')
    with pytest.raises(ValueError, match='ros__parameters'):
        load_planner_yaml(str(path))
    assert replace(cfg, guard_enabled=True).guard_enabled is True


def test_shipped_planner_yaml_loads():
    import os
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, '..', '..', '..', 'config', 'planner.yaml')
    if not os.path.isfile(path):
        pytest.skip('config/planner.yaml not present')
    assert isinstance(load_planner_yaml(path), PlannerConfig)


def test_planner_needs_injected_rng():
    with pytest.raises(ValueError):
        HeuristicPlanner(PlannerConfig())
    with pytest.raises(TypeError):
        HeuristicPlanner(PlannerConfig(), rng=np.random.RandomState(0))
    planner = HeuristicPlanner(GUARD, np.random.default_rng(0))
    with pytest.raises(ValueError):
        planner.next_step(StubEstimate(np.array([0.0, 0.0, np.inf, 0.0, 0.1])))


def test_convex_margin_aims_below_the_right_angle_and_holds_phi_on_a_flat_strap():
    margin = math.radians(10.0)
    planner = HeuristicPlanner(replace(ALG1, convex_margin=margin), np.random.default_rng(0))
    theta = 0.3
    step = planner.next_step(est(theta, theta + math.pi / 2))
    assert step.phase == 'reorient' and step.action.dphi == pytest.approx(-margin)
    step = planner.next_step(est(theta, theta + math.pi / 2 - margin))
    assert step.phase == 'peel'
    # alpha = theta + (phi - theta) / 2: the peel keeps phi on a flat strap (the paper).
    assert step.action.alpha == pytest.approx(theta + (math.pi / 2 - margin) / 2)
    with pytest.raises(ValueError, match='convex_margin'):
        PlannerConfig(convex_margin=math.radians(50.0))


def test_paper_exact_is_algorithm1():
    cfg = PlannerConfig().paper_exact()
    assert not cfg.guard_enabled
    assert not cfg.explore_on_divergence and not cfg.explore_until_theta
    assert cfg.explore_spacing == 0.0
    assert cfg.explore_dphi == pytest.approx(-math.pi / 4)
    assert cfg.convex_margin == 0.0
    assert cfg.reorient_gain == 1.0
    assert cfg.explore_dphi_measured == pytest.approx(-math.pi / 4)
    assert cfg.explore_drift == 0.0


@pytest.mark.parametrize('off_deg, turned_deg', [
    (4.0, 2.0),      # under reorient_full: half the correction
    (-6.0, -3.0),
    (0.4, None),     # within the tolerance: no reorientation
    (12.0, 12.0),    # a large correction (a turn back, a new theta) in full
    (-30.0, -30.0),
])
def test_small_reorientations_turn_a_fraction_of_the_correction(off_deg, turned_deg):
    cfg = replace(ALG1, reorient_gain=0.5, reorient_full=math.radians(10.0),
                  reorient_tolerance=math.radians(0.5))
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    theta = 0.2
    step = planner.next_step(est(theta, theta + math.pi / 2 - math.radians(off_deg)))
    if turned_deg is None:
        assert step.phase == 'peel'
    else:
        assert step.phase == 'reorient'
        assert step.action.dphi == pytest.approx(math.radians(turned_deg))


@dataclass
class FitStub:
    """The part of a theta fit the exploration schedule reads."""

    curvature: float


def _peel_then_decide(planner, r0, r1, fit=None, z=0.0):
    e = est(0.0, math.pi / 2, z=z, r=r0)
    e.theta_fit = fit
    assert planner.next_step(e).phase in ('peel', 'reorient')
    e = est(0.0, math.pi / 2, z=z, r=r1)
    e.theta_fit = fit
    return planner.next_step(e).phase


def test_exploration_spacing_shrinks_with_the_track_curvature():
    cfg = replace(ALG1, explore_spacing=0.05, explore_spacing_min=0.01,
                  explore_turn=math.radians(3.0))
    # Flat (no curvature): 2 cm of peel is below the 5 cm spacing.
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    assert _peel_then_decide(planner, 0.20, 0.22, FitStub(0.0)) == 'peel'
    # A bend of 5 /m: 3 deg / 5 = 1 cm, so 2 cm is enough to explore.
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    assert _peel_then_decide(planner, 0.20, 0.22, FitStub(5.0)) == 'explore'


def test_explore_until_theta_triangulates_before_the_first_peel():
    cfg = replace(ALG1, explore_until_theta=True)
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    # The filter's mean theta has drifted 30 deg off its prior's phi - 90 deg.
    e = est(math.radians(30.0), math.pi / 2)
    e.theta_fit = None
    steps = [planner.next_step(e) for _ in range(4)]
    # Explore, rotate back (the exploration may have turned towards the
    # surface), peel once, explore again (now two hinges: a theta).
    assert [step.phase for step in steps] == ['explore', 'reorient', 'peel', 'explore']
    # The peel takes Algorithm 1's theta + 45 deg on the prior's theta, for blind_step.
    assert steps[2].action.alpha == pytest.approx(math.pi / 4)
    assert steps[2].action.d == pytest.approx(cfg.blind_step)


def test_blind_probes_double_and_are_not_shortened_by_the_guard():
    cfg = replace(GUARD, explore_until_theta=True, blind_step=0.003)
    e = est(0.0, math.pi / 2)
    e.theta_fit = None
    # Every particle at phi - theta = 150 deg: a full step would peel ~5 cm.
    particles = np.tile(e.mean, (300, 1))
    particles[:, 2] = math.pi / 2 - math.radians(150.0)
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    steps = [planner.next_step(e, particles) for _ in range(6)]
    assert [s.phase for s in steps] == ['explore', 'reorient', 'peel'] * 2
    # 3 mm, then 6 mm, neither guarded.
    assert [s.action.d for s in steps[2::3]] == pytest.approx([0.003, 0.006])
    assert not any(s.guarded for s in steps)
    # The doubling stops at step_length.
    planner = HeuristicPlanner(replace(cfg, blind_step=0.008), np.random.default_rng(0))
    steps = [planner.next_step(e, particles) for _ in range(6)]
    assert [s.action.d for s in steps[2::3]] == pytest.approx([0.008, 0.01])
    # With blind_step = 0 the blind peel is the guarded step_length, which these
    # particles shorten.
    planner = HeuristicPlanner(replace(cfg, blind_step=0.0), np.random.default_rng(0))
    peel = [planner.next_step(e, particles) for _ in range(3)][2]
    assert peel.phase == 'peel' and peel.guarded and peel.action.d < cfg.step_length


def test_shipped_planner_yaml_equals_the_defaults():
    from velcro_estimator import params
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, '..', '..', '..', 'config', 'planner.yaml')
    assert params.load(PlannerConfig, path, ['velcro_planner']) == PlannerConfig()
    assert load_planner_yaml(path) == PlannerConfig()
    for spec in params.specs(PlannerConfig):
        assert spec.doc and not spec.doc.startswith('PlannerConfig.'), spec.name


def test_explorations_turn_explore_dphi_blind_and_explore_dphi_measured_once_theta_is_measured():
    cfg = replace(ALG1, explore_until_theta=True, explore_spacing=0.05,
                  explore_dphi=math.radians(30.0), explore_dphi_measured=math.radians(20.0))
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    blind = est(0.0, math.pi / 2)
    blind.theta_fit = None
    first = planner.next_step(blind)
    assert first.phase == 'explore' and first.action.dphi == pytest.approx(math.radians(30.0))
    # The blind turn back undoes the blind turn.
    assert planner.next_step(blind).action.dphi == pytest.approx(-math.radians(30.0))
    # theta measured: the spacing's exploration after 6 cm of peel turns 20 deg.
    e = est(0.0, math.pi / 2, r=0.26)
    e.theta_fit = FitStub(0.0)
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    planner.next_step(e)
    e.mean[4] = 0.32
    step = planner.next_step(e)
    assert step.phase == 'explore' and step.action.dphi == pytest.approx(math.radians(20.0))


def _peels(planner, thetas, fit=FitStub(0.0)):
    """Peel at each theta of ``thetas`` (aligned, r unchanged); return the decisions after them."""
    phases = []
    for theta in thetas:
        e = est(theta, theta + math.pi / 2)
        e.theta_fit = fit
        phases.append(planner.next_step(e).phase)
    return phases


@pytest.mark.parametrize('drift_deg, explores', [(9.0, False), (11.0, True), (-11.0, True)])
def test_a_theta_drift_since_exploring_explores(drift_deg, explores):
    cfg = replace(ALG1, explore_spacing=0.07, explore_drift=math.radians(10.0))
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    # Peel; decide (the reference theta 0.2) and peel; decide on a theta that drifted.
    theta = 0.2
    phases = _peels(planner, [theta, theta, theta + math.radians(drift_deg)])
    assert phases == ['peel', 'peel', 'explore' if explores else 'peel']


def test_the_drift_reference_restarts_at_each_exploration_and_needs_a_theta_fit():
    cfg = replace(ALG1, explore_spacing=0.07, explore_drift=math.radians(10.0))
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    d = math.radians(11.0)
    assert _peels(planner, [0.0, 0.0, d]) == ['peel', 'peel', 'explore']
    # After it (aligned: no turn back) a new reference at d: 20 deg from the old
    # one, 9 deg from the new.
    assert _peels(planner, [d, d, 2 * d - math.radians(2.0)]) == ['peel'] * 3
    # No theta fit (theta not measured): no drift exploration.
    planner = HeuristicPlanner(cfg, np.random.default_rng(0))
    assert _peels(planner, [0.0, 0.0, d], fit=None) == ['peel'] * 3
    # Off with 0 (Algorithm 1).
    planner = HeuristicPlanner(replace(cfg, explore_drift=0.0), np.random.default_rng(0))
    assert _peels(planner, [0.0, 0.0, d]) == ['peel'] * 3
