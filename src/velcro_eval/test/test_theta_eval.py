# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Issue 7: corners in a reduced evaluation, the oracle ladder and the paper-exact switch."""

from dataclasses import replace
import json
import math

import pytest
from velcro_estimator import params
from velcro_estimator.particle_filter import FilterConfig
from velcro_eval import evaluate
from velcro_eval.episode import EpisodeConfig, make_rngs, ORACLES, run_episode
from velcro_eval.evaluate import aggregate, make_scenario, run_evaluation

# The bounds the full protocol also meets (seed 0 and the held-out seed 7,
# 200 corners each: docs/results.md); tuned on seeds 11-19.
CORNER_EPISODES = 40
CORNER_MIN_SUCCESS = 0.9
CORNER_MAX_THETA_RMSE_DEG = 12.0
CORNER_MAX_HINGE_RMSE_CM = 1.0


@pytest.fixture(scope='module')
def corners():
    rows = run_evaluation(('corner',), CORNER_EPISODES, 0, EpisodeConfig(),
                          methods=('pf_heuristic',), workers=2, progress=False)
    return aggregate(rows, ('corner',), methods=('pf_heuristic',))['pf_heuristic']['corner']


def test_reduced_corner_evaluation_meets_the_full_run_bounds(corners):
    assert corners['success_rate'] >= CORNER_MIN_SUCCESS
    assert corners['rmse_theta_deg'] <= CORNER_MAX_THETA_RMSE_DEG
    assert corners['rmse_hinge_cm'] <= CORNER_MAX_HINGE_RMSE_CM


def _corner(oracle, index=2, paper=False):
    cfg = EpisodeConfig(oracle=oracle)
    if paper:
        cfg = replace(cfg, planner=cfg.planner.paper_exact(),
                      filter_overrides=params.to_params(FilterConfig().paper_exact()))
    return run_episode(make_scenario('corner', 0, index), 'pf_heuristic',
                       make_rngs(0, 'corner', index), cfg, 'corner', index)


def test_oracle_changes_results_only_when_asked():
    plain = run_episode(make_scenario('corner', 0, 2), 'pf_heuristic', make_rngs(0, 'corner', 2),
                        EpisodeConfig(), 'corner', 2)
    none = _corner('none')
    assert (none.cost, none.steps, none.rmse_theta_deg) == (
        plain.cost, plain.steps, plain.rmse_theta_deg)
    told = _corner('theta_all')
    assert told.rmse_theta_deg == pytest.approx(0.0, abs=1e-9)
    assert told.cost != plain.cost
    hinge = _corner('hinge')
    assert hinge.rmse_hinge_cm == pytest.approx(0.0, abs=1e-9)
    # theta_f3 hands theta over only where F3 runs: the paper's planner
    # explores rarely, so theta is still estimated most of the time.
    f3 = _corner('theta_f3', paper=True)
    assert f3.rmse_theta_deg > 0.5
    with pytest.raises(ValueError, match='oracle'):
        EpisodeConfig(oracle='truth')
    assert ORACLES == ('none', 'theta_f3', 'theta_all', 'hinge')


def test_cli_paper_exact_and_oracle_are_marked(tmp_path):
    out = tmp_path / 'out.json'
    rc = evaluate.main(['--shapes', 'corner', '--episodes', '2', '--workers', '1', '--quiet',
                        '--paper-exact', '--oracle', 'theta_all', '--methods', 'pf_heuristic',
                        '--json', str(out)])
    assert rc == 0
    doc = json.loads(out.read_text())
    config = doc['config']
    assert config['paper_exact'] is True and config['oracle'] == 'theta_all'
    assert config['diagnostic_only'] is True
    assert config['planner']['guard_enabled'] is False
    assert config['planner']['explore_spacing'] == 0.0
    assert config['filter_overrides']['decomposition'] == 'paper'
    assert config['filter_overrides']['rotation_update'] is False
    assert doc['results']['pf_heuristic']['corner']['rmse_theta_deg'] == pytest.approx(0.0)
    rc = evaluate.main(['--shapes', 'flat', '--episodes', '1', '--workers', '1', '--quiet',
                        '--methods', 'pf_heuristic', '--json', str(out)])
    doc = json.loads(out.read_text())
    assert doc['config']['paper_exact'] is False and doc['config']['diagnostic_only'] is False
    assert math.isfinite(doc['results']['pf_heuristic']['flat']['mean_cost'])
