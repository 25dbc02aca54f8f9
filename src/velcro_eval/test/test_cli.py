# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Command lines of eval, bench and report: JSON keys and bad-argument errors."""

import json

import pytest
from velcro_eval import bench, evaluate, report

SCENARIO = """scenarios:
  - name: short_flat
    tilt_deg: 5.0
    strap_length: 0.30
    initial_peeled: 0.10
    segments:
      - {type: line, length: 0.35}
"""


def test_eval_json_keys(tmp_path, capsys):
    out = tmp_path / 'out.json'
    rc = evaluate.main(['--shapes', 'flat,corner', '--episodes', '2', '--seed', '3',
                        '--workers', '1', '--quiet', '--json', str(out)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert set(doc) >= {'config', 'results'}
    assert doc['config']['episodes'] == 2 and doc['config']['seed'] == 3
    for method in ('full_obs', 'pf_heuristic'):
        for shape in ('flat', 'corner'):
            entry = doc['results'][method][shape]
            assert entry['episodes'] == 2
            for key in ('success_rate', 'mean_cost', 'std_cost', 'failures',
                        'ratio_to_full_obs', 'rmse_hinge_cm', 'rmse_theta_deg', 'mean_steps'):
                assert key in entry
            assert 'forbidden_zone' in entry['failures']
    assert doc['results']['full_obs']['flat']['mean_cost'] == pytest.approx(50.0, rel=0.05)
    table = capsys.readouterr().out
    assert 'full_obs' in table and 'pf_heuristic' in table and 'eta' in table


def test_eval_tension_channel_flag(tmp_path):
    out = tmp_path / 'out.json'
    assert evaluate.main(['--shapes', 'corner', '--episodes', '1', '--workers', '1', '--quiet',
                          '--methods', 'pf_heuristic', '--tension', '--json', str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc['config']['tension'] is True
    assert doc['results']['pf_heuristic']['corner']['mean_tension_rises'] >= 0.0


def test_eval_scenario_file_and_plot(tmp_path):
    path = tmp_path / 'one.yaml'
    path.write_text(SCENARIO)
    out = tmp_path / 'out.json'
    plots = tmp_path / 'plots'
    planner = tmp_path / 'planner.yaml'
    planner.write_text('velcro_planner:\n  ros__parameters:\n    guard_enabled: true\n')
    rc = evaluate.main(['--scenario', str(path), '--episodes', '2', '--workers', '1',
                        '--quiet', '--planner-config', str(planner), '--no-guard',
                        '--plot', str(plots), '--json', str(out)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert list(doc['results']['full_obs']) == ['short_flat']
    assert doc['config']['guard'] is False
    assert (plots / 'short_flat_0.png').stat().st_size > 10000


@pytest.mark.parametrize('argv, message', [
    (['--shapes', 'flat,blob'], 'unknown shape'),
    (['--shapes', 'flat,flat'], 'duplicate'),
    (['--methods', 'oracle'], 'unknown method'),
    (['--scenario', '/nonexistent/file.yaml'], 'no such file'),
    (['--planner-config', '/nonexistent/p.yaml'], 'no such file'),
    (['--json', '/nonexistent/dir/out.json', '--episodes', '1'], 'does not exist'),
    (['--plot-episodes', '5', '--episodes', '2'], 'plot-episodes'),
])
def test_eval_bad_arguments_exit_2(argv, message, capsys):
    assert evaluate.main(argv) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize('argv', [
    ['--episodes', '0'], ['--episodes', 'many'], ['--noise-deg', '-1'],
    ['--noise-deg', 'nan'], ['--particles', '0'], ['--seed', '-3'], ['--c1', '-1'],
    ['--frobnicate'],
])
def test_eval_bad_values_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as err:
        evaluate.main(argv)
    assert err.value.code == 2
    assert 'error' in capsys.readouterr().err


def test_eval_bad_scenario_file(tmp_path, capsys):
    path = tmp_path / 'bad.yaml'
    path.write_text(SCENARIO.replace('length: 0.35', 'length: -0.35'))
    assert evaluate.main(['--scenario', str(path)]) == 2
    err = capsys.readouterr().err
    assert 'bad.yaml' in err and 'short_flat' in err


def test_eval_bad_planner_config(tmp_path, capsys):
    path = tmp_path / 'planner.yaml'
    path.write_text('velcro_planner:\n  ros__parameters:\n    step_length: -1.0\n')
    assert evaluate.main(['--planner-config', str(path)]) == 2
    assert 'step_length' in capsys.readouterr().err


def test_bench_measurements_have_the_json_keys():
    stats = bench.time_filter_step(200, 5)
    assert set(stats) >= {'median', 'p95'} and stats['median'] > 0.0
    loop = bench.time_reference_loop(50, 2)
    assert loop is None or loop['median'] > 0.0
    rss = bench.peak_rss_mb()
    assert rss['max'] > 0.0
    doc = {'pf_step_ms': {'1000': stats, '10000': stats}, 'pf_speedup_vs_loop': 60.0,
           'loop_step_ms': {'1000': stats}, 'eval_600_wall_s': 30.0, 'eval_episodes': 1200,
           'eval_configurations': 600, 'workers': 2, 'peak_rss_mb': rss['max']}
    text = bench.format_bench(doc)
    assert 'median' in text and 'speed-up' in text and '2 workers' in text


def test_report_writes_markdown(tmp_path):
    beyond = tmp_path / 'beyond.yaml'
    beyond.write_text(SCENARIO)
    out = tmp_path / 'results.md'
    rc = report.main(['--episodes', '1', '--beyond-episodes', '1', '--no-sweep',
                      '--ablation-episodes', '1', '--oracle-episodes', '1',
                      '--schedule-episodes', '1',
                      '--workers', '1', '--beyond-file', str(beyond), '--out', str(out)])
    assert rc == 0
    text = out.read_text()
    assert 'Table I' in text and 'Table II' in text and 'short_flat' in text
    assert '67.4' in text and '103.7' in text and '98.5' in text
    assert 'do not edit by hand' in text
    assert "The tension channel (beyond the paper's protocol)" in text
    assert "## Exploration schedules (the paper's protocol)" in text
    assert text.count('| +20 deg every 4.5 cm, 1 cm peels |') == 1
