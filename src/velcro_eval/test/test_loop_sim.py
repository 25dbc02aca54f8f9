# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The node graph's cores on one simulated clock: short runs of three flat straps."""

import math
from pathlib import Path

import numpy as np
from velcro_controller.force_loop import Goal, NON_PEELING, PRETENSION
from velcro_estimator.strap_model import HX, HY
from velcro_eval.loop_sim import GraphSim


def test_the_cores_peel_on_a_simulated_clock(tmp_path: Path):
    limit = tmp_path / 'short.yaml'
    limit.write_text('velcro_planner:\n  ros__parameters:\n    max_steps: 16\n')
    last_errors = []
    for index in range(3):
        sim = GraphSim('flat', 0, index, [str(limit)])
        out = sim.run()
        # 16 actions of a 60 cm strap: the episode stops there, with the state tracked.
        assert out['reason'] == 'max_steps' and out['steps'] == 16
        assert out['hinge_rmse_m'] < 0.01
        first, last = out['theta_error_deg']
        assert first > 10.0              # the prior (theta = 0): these straps are tilted
        last_errors.append(last)
        assert 0.0 < out['max_tension_n'] < sim.loop_config.max_tension
        assert out['wall_s'] > 16 * sim.settings.dwell_duration
        assert out['rotation_taut_fraction'] is not None
        assert out['rotation_taut_fraction'] > 0.8
    # Learnt within the first 16 actions. The median: one episode's error at a given
    # step moves by degrees with any change of the motion (the noise streams follow it).
    assert np.median(last_errors) < 8.0


def test_a_rotation_that_ends_detached_is_not_counted_in_the_tautness():
    # The strap's end came off before the rotation: nothing was left to keep taut.
    sim = GraphSim('flat', 0, 0)
    sim.hold(0.1)
    settings = sim.planner_settings
    assert sim.primitive(Goal(PRETENSION, alpha=settings.pretension_alpha,
                              distance=settings.pretension_travel), tare=True).taut
    truth = sim.world.strap.true_state()
    turn = Goal(NON_PEELING, delta_phi=math.radians(10.0),
                hinge=(float(truth[HX]), float(truth[HY])))
    assert sim.primitive(turn).taut
    counted = (sim.rotation_cycles, sim.rotation_taut)
    assert counted[0] > 0 and counted[1] > 0.99 * counted[0]
    sim.world.strap._finished = True       # its end came off (the sim's own flag)
    result = sim.primitive(turn)
    assert result.detached
    assert (sim.rotation_cycles, sim.rotation_taut) == counted


def test_a_soft_strap_is_tracked_through_its_stretch(tmp_path: Path):
    # EA = 300 N (an elastic strap; nylon webbing is kN): each peel first stretches the
    # strap by millimetres.  Measured over these 150 actions: hinge 0.17 cm and a final
    # theta error of 4 deg; with strap_ea 0 (the commanded d, the FK tips) 1.8 cm and 121 deg.
    soft = tmp_path / 'soft.yaml'
    soft.write_text('velcro_sim:\n  ros__parameters:\n    strap:\n      stiffness: 300.0\n'
                    'velcro_force_loop:\n  ros__parameters:\n    strap_ea: 300.0\n'
                    'velcro_estimator:\n  ros__parameters:\n    strap_ea: 300.0\n'
                    'velcro_planner:\n  ros__parameters:\n    max_steps: 150\n')
    out = GraphSim('flat', 0, 0, [str(soft)]).run()
    assert out['reason'] == 'max_steps' and out['steps'] == 150
    assert out['hinge_rmse_m'] < 0.01
    assert out['theta_error_deg'][-1] < 10.0
