# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The node graph's cores on one simulated clock: a short run of the default flat strap."""

from pathlib import Path

from velcro_eval.loop_sim import GraphSim


def test_the_cores_peel_on_a_simulated_clock(tmp_path: Path):
    limit = tmp_path / 'short.yaml'
    limit.write_text('velcro_planner:\n  ros__parameters:\n    max_steps: 16\n')
    sim = GraphSim('flat', 0, 0, [str(limit)])
    out = sim.run()
    # 16 actions of a 60 cm strap: the episode stops there, with the state tracked.
    assert out['reason'] == 'max_steps' and out['steps'] == 16
    assert out['hinge_rmse_m'] < 0.01
    first, last = out['theta_error_deg']
    assert first > 10.0                  # the prior (theta = 0): this strap is tilted by -18.5 deg
    assert last < 8.0                    # learnt within the first 16 actions
    assert 0.0 < out['max_tension_n'] < sim.loop_config.max_tension
    assert out['wall_s'] > 16 * sim.settings.dwell_duration
    assert out['rotation_taut_fraction'] is not None and out['rotation_taut_fraction'] > 0.8
