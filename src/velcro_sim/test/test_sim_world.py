# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The sim world without ROS: config file, scenario selection, start pose, ticks, timing."""

from dataclasses import replace
import math
from pathlib import Path
import time

import numpy as np
import pytest
from sim_helpers import dls_ik

from velcro_estimator import params
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig
from velcro_sim import generators
from velcro_sim.elastic_strap import ElasticStrap
from velcro_sim.scenarios import load_scenario, load_scenarios
from velcro_sim.sim_world import select_scenario, SimNodeConfig, SimWorld, start_configuration

PACKAGE = Path(__file__).resolve().parents[1]


@pytest.fixture(scope='module')
def arm():
    return ArmModel(GeometryConfig())


def world_for(arm, config=SimNodeConfig()):
    scenario = select_scenario(config)
    tip = ElasticStrap(scenario, config.strap, np.random.default_rng(0)).tip
    return SimWorld(config, arm.geometry, scenario, arm, dls_ik(arm, tip))


@pytest.mark.parametrize('path', [PACKAGE / 'config' / 'sim.yaml',
                                  PACKAGE.parents[1] / 'config' / 'sim.yaml'],
                         ids=['package', 'repository'])
def test_yaml_equals_the_dataclass_defaults(path):
    assert params.load(SimNodeConfig, str(path), ['velcro_sim']) == SimNodeConfig()
    keys = set(params.read_params_file(str(path), ['velcro_sim']))
    assert keys == set(params.to_params(SimNodeConfig()))
    assert 'strap.forbidden_margin_deg' in keys and 'sensor.direction_error_std_deg' in keys


def test_config_is_validated():
    with pytest.raises(ValueError, match='rate'):
        SimNodeConfig(rate=0.0)
    with pytest.raises(ValueError, match='shape'):
        SimNodeConfig(shape='sphere')
    with pytest.raises(ValueError, match='stiffness'):
        params.from_params(SimNodeConfig, {'strap.stiffness': -5.0})


@pytest.mark.parametrize('shape', generators.SHAPES)
def test_generated_scenario_is_the_evaluations(shape):
    from velcro_eval.evaluate import make_scenario
    for index in (0, 3):
        ours = select_scenario(SimNodeConfig(shape=shape, seed=11, index=index))
        assert ours == make_scenario(shape, 11, index)


def test_named_scenario_from_a_file():
    share = str(PACKAGE)
    path = PACKAGE / 'config' / 'scenarios' / 'paper_examples.yaml'
    name = load_scenarios(path)[-1].name
    config = SimNodeConfig(scenario_file='paper_examples.yaml', scenario_name=name)
    assert select_scenario(config, share) == load_scenario(path, name)
    assert select_scenario(replace(config, scenario_file=str(path)), None).name == name
    with pytest.raises(ValueError, match='no scenario'):
        select_scenario(replace(config, scenario_name='nope'), share)
    with pytest.raises(ValueError, match='scenario_name is empty'):
        select_scenario(replace(config, scenario_name=''), share)
    with pytest.raises(ValueError, match='does not exist'):
        select_scenario(replace(config, scenario_file='missing.yaml'), share)


def test_start_configuration_is_checked(arm):
    scenario = select_scenario(SimNodeConfig())
    tip = ElasticStrap(scenario, None, np.random.default_rng(0)).tip
    q0 = dls_ik(arm, tip)
    good = SimNodeConfig(use_initial_joints=True, initial_joints=tuple(q0))
    np.testing.assert_allclose(start_configuration(arm, tip, good), q0)
    far = replace(good, initial_joints=tuple(q0 + 0.1))
    with pytest.raises(ValueError, match='from the strap'):
        start_configuration(arm, tip, far)


VERTICAL = GeometryConfig(plane_origin=(-0.4, 0.3, 0.0), plane_rpy=(math.pi / 2, 0.0, 0.3),
                          tool_offset=(0.0, 0.0, 0.16))
#: A UR5 posture with the shoulder lifted past the back (-221 deg, issue 39's stand-in).
BACK_POSTURE = tuple(math.radians(v) for v in (-15.0, -221.0, 85.0, -33.0, -58.0, -90.0))


@pytest.mark.parametrize('rpy, axis', [((math.pi, 0.0, 0.0), (0.0, 0.0, -1.0)),
                                       ((math.pi / 2, 0.0, 0.0), (0.0, -1.0, 0.0)),
                                       ((math.pi / 2, 0.0, math.pi / 2), (1.0, 0.0, 0.0))],
                         ids=['normal', 'in_plane_down', 'in_plane_along'])
def test_the_start_tool_orientation_is_relative_to_the_strap_plane(rpy, axis):
    arm = ArmModel(VERTICAL)
    config = SimNodeConfig(tool_rotation_rpy=rpy)
    tip = ElasticStrap(select_scenario(config), None, np.random.default_rng(0)).tip
    q0 = start_configuration(arm, tip, config)
    rotation, _ = arm.frame_pose(q0)
    # The tool axis (z of tool_frame) in the plane frame, and the tip on the strap's.
    np.testing.assert_allclose(arm.plane.rotation.T @ rotation[:, 2], axis, atol=2e-3)
    np.testing.assert_allclose(arm.tip_plane(q0), tip, atol=1e-4)


def test_the_ik_can_start_from_a_chosen_posture():
    arm = ArmModel(VERTICAL)
    config = SimNodeConfig(tool_rotation_rpy=(math.pi / 2, 0.0, math.pi / 2),
                           use_initial_joints=True, seed_from_initial_joints=True,
                           initial_joints=BACK_POSTURE)
    tip = ElasticStrap(select_scenario(config), None, np.random.default_rng(0)).tip
    q0 = start_configuration(arm, tip, config)
    np.testing.assert_allclose(arm.tip_plane(q0), tip, atol=1e-4)
    # The posture of the seed (not moved by whole turns), not the built-in elbow-up one.
    assert math.degrees(q0[1]) == pytest.approx(-221.0, abs=15.0)
    default = start_configuration(arm, tip, replace(config, use_initial_joints=False))
    assert abs(q0[1] - default[1]) > 1.0
    with pytest.raises(ValueError, match='finite'):
        SimNodeConfig(tool_rotation_rpy=(0.0, math.nan, 0.0))


def test_at_rest_the_sensor_reads_the_bias_and_the_strap_is_slack(arm):
    world = world_for(arm)
    np.testing.assert_allclose(world.tip, world.strap.tip, atol=1e-9)
    forces = np.array([world.tick(0.002).force for _ in range(2000)])
    assert world.strap.slack and world.strap.hinge_s == world.scenario.initial_peeled
    # 2000 samples of 0.2 N noise: the mean is the bias to 0.02 N (> 4 standard errors).
    np.testing.assert_allclose(forces.mean(axis=0), [0.3, -0.2, 0.4], atol=0.02)


def test_a_joint_command_pulls_the_strap_taut_and_the_wrench_points_to_the_hinge(arm):
    config = replace(SimNodeConfig(), sensor=replace(SimNodeConfig().sensor,
                                                     force_noise_std=0.0,
                                                     force_bias=(0.0, 0.0, 0.0)))
    world = world_for(arm, config)
    strap = world.strap
    # Target: 5 mm further out along the peeled part than taut (3 mm slack + 2 mm).
    phi = strap.true_state()[3]
    target_tip = strap.hinge + (strap.hinge_s + 0.002) * np.array(
        [math.cos(phi), math.sin(phi)])
    assert world.arm.command(dls_ik(arm, target_tip, world.arm.q)) is None
    times = []
    for _ in range(1000):
        start = time.perf_counter()
        out = world.tick(0.002)
        times.append(time.perf_counter() - start)
    assert out.strap.taut and out.strap.tension > 1.0
    in_plane = arm.plane.vector_to_plane(out.tool_rotation @ out.force)
    to_hinge = strap.hinge - strap.tip
    cosine = in_plane @ to_hinge / np.linalg.norm(in_plane) / np.linalg.norm(to_hinge)
    assert cosine > math.cos(math.radians(5.0))       # direction error N(0, 1 deg)
    assert np.linalg.norm(in_plane) == pytest.approx(out.strap.tension, rel=1e-9)
    times_ms = 1e3 * np.array(times)
    print(f'\nSimWorld.tick: median {np.median(times_ms):.3f} ms, '
          f'p99 {np.percentile(times_ms, 99):.3f} ms, max {times_ms.max():.3f} ms')
