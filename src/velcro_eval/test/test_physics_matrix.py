# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The physics matrix: its cells' parameter files load, and its table counts right."""

import math

import pytest
from velcro_controller.force_loop import ForceLoopConfig
from velcro_estimator import params
from velcro_estimator.estimator_core import EstimatorNodeConfig
from velcro_eval.physics_matrix import cell_params, markdown, summarize
from velcro_sim.sim_world import SimNodeConfig


@pytest.mark.parametrize('law, plane', [('kendall', 'horizontal'), ('constant', 'vertical'),
                                        ('table', 'vertical_in_plane')])
def test_a_cell_file_sets_the_strap_and_only_the_guess_of_the_nodes(tmp_path, law, plane):
    path = tmp_path / 'cell.yaml'
    path.write_text(cell_params(law, 20000.0, 0.3, 400.0, plane))
    sim = params.load(SimNodeConfig, str(path), ['velcro_sim'])
    assert sim.strap.peel_law == law and sim.strap.stiffness == 20000.0
    assert sim.strap.variation_amplitude == 0.3
    assert sim.sensor.direction_noise_std == pytest.approx(math.radians(1.0))
    if law == 'table':
        assert sim.strap.peel_table_psi[1] == pytest.approx(math.pi / 2)
    in_plane = (math.pi / 2, 0.0, 0.0) if plane == 'vertical_in_plane' else (math.pi, 0.0, 0.0)
    assert sim.tool_rotation_rpy == pytest.approx(in_plane)
    loop = params.load(ForceLoopConfig, str(path), ['velcro_force_loop'])
    assert loop.strap_ea == 400.0 and loop.identify_stiffness
    assert params.load(EstimatorNodeConfig, str(path), ['velcro_estimator']).strap_ea == 400.0


def test_the_summary_counts_false_successes_and_reasons():
    base = {'law': 'constant', 'ea': 1000.0, 'variation': 0.0, 'shape': 'flat',
            'plane': 'vertical', 'lost_tension': 0, 'rotation_taut_fraction': 1.0}
    rows = [dict(base, success=True, false_success=False, cost=60.0, reason='success'),
            dict(base, success=False, false_success=True, cost=70.0, reason='not_finished',
                 lost_tension=1, rotation_taut_fraction=0.5),
            dict(base, success=False, false_success=False, cost=80.0, reason='lost_tension',
                 rotation_taut_fraction=None),
            dict(base, unplaced='no vertical placement')]     # not an episode
    (cell,) = summarize(rows)
    assert cell['eta'] == pytest.approx(1 / 3) and cell['false_successes'] == 1
    assert cell['cost'] == 60.0 and cell['lost_tension'] == 1
    assert cell['rotations_taut'] == 0.75 and cell['reasons'] == ['lost_tension', 'not_finished']
    table = markdown([cell])
    assert '| constant | 1000 | 0.0 | flat | vertical | 3 | 33 % | 1 | 60.0 | 0.750 | 1 |' in table
