# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Closed-loop episodes: a reduced evaluation with the bounds the full run meets."""

from dataclasses import replace
import math

import numpy as np
import pytest
from velcro_controller.planner import PlannedStep
from velcro_estimator.strap_model import Action, wrap_angle
from velcro_eval import episode as ep
from velcro_eval.episode import episode_seeds, EpisodeConfig, make_rngs, run_episode
from velcro_eval.evaluate import aggregate, make_scenario, run_evaluation

PAPER_FULL_OBS = {'flat': 50.0, 'arc': 51.3, 'corner': 50.6}
SHAPES = ('flat', 'arc', 'corner')


@pytest.fixture(scope='module')
def reduced():
    """Three configurations per shape, both methods, seed 0 (about two seconds)."""
    rows = run_evaluation(SHAPES, 3, 0, EpisodeConfig(), workers=1, progress=False)
    return rows, aggregate(rows, SHAPES)


def test_full_obs_matches_table1_within_5_percent(reduced):
    _, results = reduced
    for shape in SHAPES:
        entry = results['full_obs'][shape]
        assert entry['success_rate'] == 1.0
        assert entry['mean_cost'] == pytest.approx(PAPER_FULL_OBS[shape], rel=0.05)
        assert entry['failures']['forbidden_zone'] == 0


def test_pf_heuristic_reduced_bounds(reduced):
    rows, results = reduced
    flat = results['pf_heuristic']['flat']
    # Flat: every episode succeeds, E within 1.6 x Full-Obs (the full run: about 1.3).
    assert flat['success_rate'] == 1.0
    assert flat['ratio_to_full_obs'] <= 1.6
    assert flat['rmse_hinge_cm'] < 2.0
    for r in rows:
        assert r['reason'] in ('success', 'forbidden_zone', 'slack', 'max_steps')
        if r['method'] == 'pf_heuristic' and r['success']:
            # A successful PF episode costs more than Full-Obs but less than 3 x.
            full = PAPER_FULL_OBS[r['shape']]
            assert 0.95 * full < r['cost'] < 3.0 * full
            assert r['peel_actions'] >= 20 and r['nonpeel_actions'] >= 1
        if not r['success']:
            assert r['failure_stage'] in ('start', 'middle', 'detach')


def test_deterministic_for_a_seed():
    scenario = make_scenario('arc', 7, 1)
    a = run_episode(scenario, 'pf_heuristic', make_rngs(7, 'arc', 1), EpisodeConfig())
    b = run_episode(scenario, 'pf_heuristic', make_rngs(7, 'arc', 1), EpisodeConfig())
    assert a.cost == b.cost and a.steps == b.steps and a.reason == b.reason
    c = run_episode(scenario, 'pf_heuristic', make_rngs(8, 'arc', 1), EpisodeConfig())
    assert (c.cost, c.steps) != (a.cost, a.steps)


def test_seed_streams_are_independent_and_stable():
    s1 = episode_seeds(0, 'flat', 3)
    s2 = episode_seeds(0, 'flat', 3)
    assert set(s1) == {'scenario', 'sim', 'filter', 'planner', 'strap'}
    draws = {k: np.random.default_rng(v).random() for k, v in s1.items()}
    assert len(set(draws.values())) == 5
    # The tension channel's stream came last: the paper protocol's four are unchanged.
    first = np.random.SeedSequence(entropy=0, spawn_key=(ep.shape_code('flat'), 3)).spawn(4)
    for key, seq in zip(('scenario', 'sim', 'filter', 'planner'), first):
        assert draws[key] == np.random.default_rng(seq).random()
    assert draws == {k: np.random.default_rng(v).random() for k, v in s2.items()}
    other = np.random.default_rng(episode_seeds(0, 'arc', 3)['scenario']).random()
    assert other != draws['scenario']
    # The same configuration for both methods: the scenario depends on (seed, shape, index).
    assert make_scenario('corner', 0, 2) == make_scenario('corner', 0, 2)


def test_trace_and_rmse_are_recorded():
    scenario = make_scenario('flat', 0, 0)
    cfg = EpisodeConfig(record_trace=True, trace_particles=20)
    res = run_episode(scenario, 'pf_heuristic', make_rngs(0, 'flat', 0), cfg, 'flat', 0)
    tr = res.trace
    k = res.steps + 1
    assert tr['true'].shape == (k, 5) and tr['mean'].shape == (k, 5)
    assert tr['particles'].shape == (k, 20, 5)
    assert res.rmse_hinge_cm is not None and res.rmse_theta_deg is not None
    assert res.peel_actions + res.nonpeel_actions == res.steps
    summary = res.summary()
    assert 'trace' not in summary and summary['method'] == 'pf_heuristic'
    fo = run_episode(scenario, 'full_obs', make_rngs(0, 'flat', 0), cfg, 'flat', 0)
    assert fo.rmse_hinge_cm is None
    assert fo.summary()['min_angle_deg'] == pytest.approx(90.0, abs=1.0)


def test_max_steps_failure():
    scenario = make_scenario('flat', 0, 0)
    res = run_episode(scenario, 'full_obs', make_rngs(0, 'flat', 0),
                      EpisodeConfig(max_steps=5))
    assert not res.success and res.reason == 'max_steps' and res.steps == 5


class _BadPlanner:
    """Moves the tip towards the hinge (slack) or folds the strap over (forbidden)."""

    def __init__(self, mode):
        self.mode = mode

    def next_step(self, state):
        theta, phi = state[2], state[3]
        if self.mode == 'slack':
            return PlannedStep(Action(phi + math.pi, 0.01, 0, 0.0), ())
        if abs(wrap_angle(phi - theta - math.radians(160.0))) > 1e-9:
            dphi = wrap_angle(math.radians(160.0) - (phi - theta))
            return PlannedStep(Action(0.0, 0.0, 1, dphi), (), phase='reorient')
        return PlannedStep(Action(theta + math.radians(150.0), 0.01, 0, 0.0), ())


@pytest.mark.parametrize('mode, reason', [('slack', 'slack'),
                                          ('fold', 'forbidden_zone')])
def test_failure_reasons(monkeypatch, mode, reason):
    monkeypatch.setattr(ep, 'FullObsPlanner', lambda config: _BadPlanner(mode))
    scenario = make_scenario('flat', 0, 0)
    res = run_episode(scenario, 'full_obs', make_rngs(0, 'flat', 0), EpisodeConfig())
    assert not res.success and res.reason == reason


def test_guard_switch_and_config_validation():
    cfg = ep.with_guard(EpisodeConfig(), True)
    assert cfg.planner.guard_enabled is True
    assert ep.with_guard(cfg, False).planner.guard_enabled is False
    assert replace(cfg, noise_deg=2.0).noise_deg == 2.0
    with pytest.raises(ValueError, match='noise_deg'):
        EpisodeConfig(noise_deg=-1.0)
    with pytest.raises(ValueError, match='num_particles'):
        EpisodeConfig(num_particles=0)
    with pytest.raises(ValueError, match='path_samples'):
        EpisodeConfig(path_samples=0)
    with pytest.raises(ValueError, match='method'):
        run_episode(make_scenario('flat', 0, 0), 'oracle', make_rngs(0, 'flat', 0))


def test_filter_sigma_beta_follows_the_simulated_noise():
    from velcro_eval.episode import make_filter
    rng = np.random.default_rng(0)
    pf = make_filter(EpisodeConfig(noise_deg=3.0, filter_overrides={'sigma_beta_deg': 1.0}), rng)
    assert pf.config.sigma_beta == pytest.approx(math.radians(3.0))
    keep = EpisodeConfig(noise_deg=3.0, sigma_beta_from_noise=False,
                         filter_overrides={'sigma_beta_deg': 1.0})
    assert make_filter(keep, rng).config.sigma_beta == pytest.approx(math.radians(1.0))
    # No noise: sigma_1 must stay > 0, so the parameters' value is kept.
    exact = EpisodeConfig(noise_deg=0.0, filter_overrides={'sigma_beta_deg': 1.0})
    assert make_filter(exact, rng).config.sigma_beta == pytest.approx(math.radians(1.0))


@pytest.mark.parametrize('samples', (12, 60))
def test_rotations_about_the_estimate_give_the_path_fit_path_samples_tips(monkeypatch, samples):
    seen = []
    fit = ep.executed_rotation

    def spy(path, *args):
        seen.append(len(path))
        return fit(path, *args)

    monkeypatch.setattr(ep, 'executed_rotation', spy)
    cfg = EpisodeConfig(execution='estimated_hinge', path_samples=samples, max_steps=4)
    run_episode(make_scenario('flat', 0, 0), 'pf_heuristic', make_rngs(0, 'flat', 0), cfg)
    # The tips strictly between the rotation's start and end.
    assert seen and set(seen) == {samples - 1}


def _shipped(**changes) -> EpisodeConfig:
    from velcro_eval.evaluate import estimator_params_from, planner_config_from
    return EpisodeConfig(planner=planner_config_from(None),
                         filter_overrides=estimator_params_from(None), **changes)


def test_the_tension_channel_reports_each_peel_s_peel_force(monkeypatch):
    outcomes = []
    loop = ep.run_loop

    def spy(planner, execute, *args):
        def recorded(plan):
            out = execute(plan)
            outcomes.append((plan.action.s, out))
            return out
        return loop(planner, recorded, *args)

    monkeypatch.setattr(ep, 'run_loop', spy)
    scenario = make_scenario('corner', 0, 1)
    run_episode(scenario, 'pf_heuristic', make_rngs(0, 'corner', 1),
                _shipped(tension=True, tension_noise=0.0))
    peels = [(o.tension, o.truth) for s, o in outcomes if s == 0 and not o.finished]
    assert len(peels) > 30
    for tension, truth in peels:
        # Kendall's law at the end state, times the strap's strength k (1 + v(s)):
        # k in 1 +- 0.2 and v within +- 0.1 (ElasticStrapConfig's defaults).
        kendall = 4.0 / (1.0 + math.cos(wrap_angle(truth[3] - truth[2])))
        assert 0.72 - 1e-9 <= tension / kendall <= 1.32 + 1e-9
    assert all(o.tension is None for s, o in outcomes if s == 1)
    outcomes.clear()
    run_episode(scenario, 'pf_heuristic', make_rngs(0, 'corner', 1), _shipped())
    assert outcomes and all(o.tension is None for _, o in outcomes)


def test_a_tension_rise_saves_a_run_away_corner_and_leaves_flat_straps_alone():
    # Seed 31337, corner 8, 3 deg noise: with the force direction only, the peel runs
    # away (one of the 11 losses of corners 0-399 there, each saved by the tension).
    cfg = _shipped(noise_deg=3.0)
    scenario = make_scenario('corner', 31337, 8)
    blind = run_episode(scenario, 'pf_heuristic', make_rngs(31337, 'corner', 8), cfg)
    assert not blind.success and blind.reason == 'forbidden_zone' and blind.tension_rises == 0
    felt = run_episode(scenario, 'pf_heuristic', make_rngs(31337, 'corner', 8),
                       replace(cfg, tension=True))
    assert felt.success and felt.tension_rises >= 1
    # On a flat strap psi stays at its target, so the tension never rises 1.5 x.
    for index in range(2):
        flat = make_scenario('flat', 0, index)
        a = run_episode(flat, 'pf_heuristic', make_rngs(0, 'flat', index), cfg)
        b = run_episode(flat, 'pf_heuristic', make_rngs(0, 'flat', index),
                        replace(cfg, tension=True))
        assert b.tension_rises == 0 and (a.cost, a.steps) == (b.cost, b.steps)


def test_tension_settings_are_validated():
    with pytest.raises(ValueError, match='tension_rise'):
        EpisodeConfig(tension_rise=0.5)
    with pytest.raises(ValueError, match='tension_noise'):
        EpisodeConfig(tension_noise=float('nan'))


def test_the_filter_gets_each_peel_s_tension(monkeypatch):
    # The estimator node passes a peel's tension to F1's peel-force bound; so does the channel.
    from velcro_estimator.particle_filter import ParticleFilter
    seen = []
    bound = ParticleFilter.update_peel_force

    def spy(self, tension):
        seen.append(tension)
        return bound(self, tension)

    monkeypatch.setattr(ParticleFilter, 'update_peel_force', spy)
    scenario = make_scenario('flat', 0, 0)
    res = run_episode(scenario, 'pf_heuristic', make_rngs(0, 'flat', 0), _shipped(tension=True))
    assert len(seen) == res.peel_actions - 1     # the detaching peel reports no tension
    # After the blind probes (at the start's psi): G w / (1 + cos psi) near psi = 80 deg
    # (3.4 N) times the strength (0.72-1.32), with room for psi off its target.
    assert all(2.0 < t < 8.0 for t in seen[5:])
    seen.clear()
    run_episode(scenario, 'pf_heuristic', make_rngs(0, 'flat', 0), _shipped())
    assert not seen


def test_theta_rmse_per_length_peeled_weights_each_step_by_its_peel():
    assert ep._rms([1.0, 3.0], [1.0, 0.0]) == pytest.approx(1.0)
    assert ep._rms([1.0, 3.0], [1.0, 1.0]) == pytest.approx(math.sqrt(5.0))
    scenario = make_scenario('corner', 0, 0)
    res = run_episode(scenario, 'pf_heuristic', make_rngs(0, 'corner', 0), EpisodeConfig(),
                      'corner', 0)
    assert res.rmse_theta_peeled_deg is not None and math.isfinite(res.rmse_theta_peeled_deg)
    # Rotations peel nothing, so the two figures differ.
    assert res.rmse_theta_peeled_deg != pytest.approx(res.rmse_theta_deg, rel=1e-3)
    assert aggregate([res.summary()], ['corner'], ['pf_heuristic'])['pf_heuristic']['corner'][
        'rmse_theta_peeled_deg'] \
        == pytest.approx(res.rmse_theta_peeled_deg)
