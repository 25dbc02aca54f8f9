# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The node graph end to end: four separate processes over real DDS peel a strap.

Each test runs ``velcro_eval.demo_node`` (which starts the nodes with the
config files and stops them by pid) on a ROS domain of its own, with
localhost discovery and a bounded timeout.  The sim's ground truth is moved
to a private topic that only the demo's monitor reads, so the estimator, the
force loop and the planner provably peel without it.  The sim-swap test
replaces velcro_sim by ``fake_arm.py``: another strap model, plane pose and
tool offset, with the geometry parameters changed to match.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest
from velcro_eval.demo_node import SIM_STALE_TIMEOUT
from velcro_eval.graph import EXIT_CODES_FILE

HERE = Path(__file__).resolve().parent
SCENARIOS = HERE / 'graph_scenarios.yaml'
TIMEOUT = 240.0   # s: one episode with start-up, far above the ~60 s it takes


def domain_env(offset: int) -> dict:
    env = dict(os.environ)
    base = int(env.get('ROS_DOMAIN_ID', '0') or 0)
    env['ROS_DOMAIN_ID'] = str((base + 7 + offset) % 90 + 10)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


def run_demo(tmp_path: Path, env: dict, *args: str) -> dict:
    out = tmp_path / 'result.json'
    command = [sys.executable, '-m', 'velcro_eval.demo_node', '--quiet', '--json', str(out),
               '--log-dir', str(tmp_path / 'logs'), '--timeout', str(TIMEOUT), *args]
    process = subprocess.run(command, env=env, capture_output=True, text=True,
                             timeout=TIMEOUT + 90.0)
    assert out.exists(), f'no result; stdout:\n{process.stdout}\nstderr:\n{process.stderr}'
    result = json.loads(out.read_text())
    result['returncode'] = process.returncode
    result['output'] = process.stdout + process.stderr
    return result


def check_sane(result: dict, max_tension: float = 30.0) -> None:
    assert result['estimates'] > 10
    assert result['estimates_finite'] and result['estimate_angles_wrapped']
    low, high = result['peeled_range_m']
    assert 0.005 <= low <= high <= 0.8
    # The auxiliary theta fit reaches the planner over DDS (its blind phase and its
    # exploration spacing read it), once the hinge track has two hinges.
    assert 0 < result['estimates_with_theta_fit'] < result['estimates']
    assert 0.0 <= result['rotation_taut_fraction'] <= 1.0


@pytest.mark.parametrize('name, offset, guard', [('short_flat', 0, False), ('short_arc', 1, True)])
def test_graph_peels_a_strap_without_ground_truth(tmp_path, name, offset, guard):
    truth = f'/test_private/truth_{os.getpid()}_{offset}'
    extra = []
    if guard:
        # The look-ahead guard (off by default) plans on the particle cloud.
        params = tmp_path / 'guard.yaml'
        params.write_text('velcro_planner:\n  ros__parameters:\n    guard_enabled: true\n')
        extra = ['--params', str(params)]
    result = run_demo(tmp_path, domain_env(offset), '--scenario', str(SCENARIOS), '--name', name,
                      '--truth-topic', truth, *extra)
    assert result['success'], result['output'][-3000:]
    assert result['returncode'] == 0
    # Every node stops by itself on SIGINT: none needed Graph.stop's SIGTERM or SIGKILL.
    assert min(result['node_exit_codes'].values()) >= 0, result['node_exit_codes']
    # Only the demo's monitor reads the ground truth.
    assert result['truth_readers'] == ['velcro_demo']
    check_sane(result)
    # Rotations taut in >= 90 % of their control cycles (issue 6 targets 99 %, met in about
    # half of the paper's configurations; a run whose filter lost the hinge had 56 %).
    assert result['rotation_taut_fraction'] >= 0.9
    # The true E of eq. (9) for 20 cm peeled: Full-Obs costs about 20.
    assert 15.0 < result['cost'] < 60.0
    assert result['max_tension_n'] < 30.0
    assert result['hinge_rmse_m'] < 0.03
    planner_log = (tmp_path / 'logs' / 'planner.log').read_text()
    assert f'look-ahead guard {"on" if guard else "off"}' in planner_log
    # With the guard on, every step's particle cloud arrived and was decoded.
    assert 'no particle cloud' not in planner_log and 'refused' not in planner_log


def test_graph_peels_a_constant_strength_soft_strap_it_was_not_told_about(tmp_path):
    """A strap off the paper's model: 5 N whatever the peel angle, a 2000 N/m spring."""
    cell = HERE.parents[2] / 'config' / 'cells' / 'constant_soft_strap.yaml'
    truth = f'/test_private/truth_{os.getpid()}_soft'
    result = run_demo(tmp_path, domain_env(3), '--scenario', str(SCENARIOS), '--name',
                      'shorter_flat', '--truth-topic', truth, '--params', str(cell))
    # Success is the truth's too: the strap came off at its 20 cm, out of the zone.
    assert result['success'], result['output'][-3000:]
    assert result['true_peeled_m'] == pytest.approx(0.20, abs=1e-6)
    check_sane(result)
    # strap_ea stayed at its 4000 N guess; the force loop measured the spring instead,
    # an equivalent EA = k r of 200-400 N over r = 0.1-0.2 m (2000 N/m, within 30 %).
    assert 0.7 * 200.0 < result['measured_strap_ea_n'] < 1.3 * 400.0
    assert result['rotation_taut_fraction'] >= 0.9
    assert result['max_tension_n'] < 30.0


def test_sim_swap_with_another_arm_publisher(tmp_path):
    """Estimator, planner and force loop against fake_arm.py, a different plane and tool."""
    params = tmp_path / 'my_arm.yaml'
    params.write_text(
        '/**:\n  ros__parameters:\n'
        '    plane_origin: [-0.2, 0.25, 0.1]\n'
        '    plane_rpy: [0.0, 0.0, 0.5]\n'
        '    tool_offset: [0.0, 0.0, 0.05]\n'
        # A Python arm on a loaded machine stalls for longer than a real driver: the
        # allowance the demo gives its own Python sim (demo_node.SIM_STALE_TIMEOUT).
        f'velcro_force_loop:\n  ros__parameters:\n    stale_timeout: {SIM_STALE_TIMEOUT}\n'
        # The strap's stiffness, for the tautness loop's gain schedule and the estimator's
        # stretch (fake_arm.py simulates the strap this file describes: a soft one).
        '    strap_ea: 300.0\n'
        'velcro_estimator:\n  ros__parameters:\n    strap_ea: 300.0\n')
    env = domain_env(2)
    arm = subprocess.Popen([sys.executable, str(HERE / 'fake_arm.py'), '--params', str(params)],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           start_new_session=True)
    try:
        # fake_arm.py's strap is 30 cm long: the user says so, or its end is no success.
        result = run_demo(tmp_path, env, '--no-sim', '--params', str(params),
                          '--strap-length', '0.3')
    finally:
        os.killpg(arm.pid, signal.SIGINT)
        try:
            arm_output = arm.communicate(timeout=10)[0]
        except subprocess.TimeoutExpired:
            os.killpg(arm.pid, signal.SIGKILL)
            arm_output = arm.communicate()[0]
    assert result['success'], result['output'][-3000:] + arm_output[-2000:]
    assert 'strap off' in arm_output
    check_sane(result)
    assert result['cost'] > 0.0


def test_ctrl_c_mid_episode_stops_every_node_cleanly(tmp_path):
    """SIGINT to the demo mid-episode (a user's Ctrl-C): every node stops by itself, promptly."""
    logs = tmp_path / 'logs'
    command = [sys.executable, '-m', 'velcro_eval.demo_node', '--quiet', '--log-dir', str(logs),
               '--scenario', str(SCENARIOS), '--name', 'short_flat']
    demo = subprocess.Popen(command, env=domain_env(3), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + TIMEOUT
        force_log = logs / 'force_loop.log'
        # Mid-episode: the planner waits on a primitive or an estimate.
        while time.monotonic() < deadline and demo.poll() is None:
            if force_log.exists() and force_log.read_text().count(' ended: ') >= 4:
                break
            time.sleep(0.2)
        assert demo.poll() is None, demo.communicate()[0][-3000:]
        stopped = time.monotonic()
        os.killpg(demo.pid, signal.SIGINT)
        output = demo.communicate(timeout=30)[0]
        took = time.monotonic() - stopped
    finally:
        if demo.poll() is None:
            os.killpg(demo.pid, signal.SIGKILL)
            demo.communicate()
    codes = json.loads((logs / EXIT_CODES_FILE).read_text())
    assert set(codes) == {'sim', 'force_loop', 'estimator', 'planner'}
    # Graph.stop escalates to SIGTERM after 5 s: a node that needed it exits -15.  (Before,
    # the planner's episode thread waited out its 60 s primitive timeout.)
    assert min(codes.values()) >= 0, (codes, output[-2000:])
    assert took < 5.0
