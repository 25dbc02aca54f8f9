# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The node graph's cores on one simulated clock: short runs of three flat straps."""

import math
from pathlib import Path

import numpy as np
import pytest
from velcro_controller.force_loop import Goal, NON_PEELING, PEELING, PRETENSION
from velcro_estimator.strap_model import HX, HY, THETA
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


@pytest.mark.parametrize('before', ['peel', 'rotation'])
def test_only_a_rotation_that_finds_the_strap_released_is_left_out_of_the_tautness(before):
    # The strap's end came off in the tail of a peel: nothing was left to keep taut. After
    # a rotation the strap did not reach its end there: the rotation lost it, and counts.
    sim = GraphSim('flat', 0, 0)
    sim.hold(0.1)
    settings = sim.planner_settings
    assert sim.primitive(Goal(PRETENSION, alpha=settings.pretension_alpha,
                              distance=settings.pretension_travel), tare=True).taut
    truth = sim.world.strap.true_state()
    hinge = (float(truth[HX]), float(truth[HY]))
    turn = Goal(NON_PEELING, delta_phi=math.radians(10.0), hinge=hinge)
    assert sim.primitive(turn).taut
    if before == 'peel':
        peel = Goal(PEELING, alpha=float(truth[THETA]) + math.radians(45.0), distance=0.005,
                    hinge=hinge)
        assert sim.primitive(peel).taut
    counted = (sim.rotation_cycles, sim.rotation_taut)
    assert counted[0] > 0 and counted[1] > 0.99 * counted[0]
    sim.world.strap._finished = True       # its end came off (the sim's own flag)
    result = sim.primitive(turn)
    assert result.detached and result.released == (before == 'peel')
    if before == 'peel':
        assert (sim.rotation_cycles, sim.rotation_taut) == counted
    else:
        assert sim.rotation_cycles > counted[0]          # counted, and mostly slack
        assert sim.rotation_taut - counted[1] < 0.5 * (sim.rotation_cycles - counted[0])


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


@pytest.mark.parametrize('slip, found', [(0.06, True), (0.25, False)])
def test_a_strap_that_slips_in_the_gripper_is_searched_for(tmp_path: Path, slip, found):
    # Past 13 cm the strap slides through the gripper, further than the force loop's pull-out
    # reaches: the tension is lost away from the strap's end, never its end.  The planner
    # searches along the strap (5 cm): 6 cm of slip is found again (with the pull-out's
    # 2 cm and the slack search's offset) and the episode goes on; 25 cm is not, and the
    # episode ends with lost_tension -- in neither case with a success.
    cell = tmp_path / 'slip.yaml'
    cell.write_text('velcro_sim:\n  ros__parameters:\n    strap:\n'
                    f'      grip_slip_at: 0.13\n      grip_slip_length: {slip}\n'
                    'velcro_planner:\n  ros__parameters:\n    max_steps: 70\n')
    out = GraphSim('flat', 0, 1, [str(cell)]).run()
    assert out['lost_tension'] >= 1 and not out['false_success'] and not out['success']
    if found:
        assert out['recoveries'] == out['lost_tension'] and out['reason'] == 'max_steps'
        assert out['peeled_m'] > 0.14 and out['hinge_rmse_m'] < 0.015
    else:
        assert out['recoveries'] == 0 and out['reason'] == 'lost_tension'
        assert out['steps'] < 70
