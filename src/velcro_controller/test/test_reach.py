# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The reach check on the real UR5 (Pinocchio): a placement that peels, one that does not."""

from dataclasses import replace
import json
import math
from pathlib import Path

import numpy as np
import pytest

from velcro_controller import reach
from velcro_controller.force_loop import ForceLoopConfig
from velcro_controller.ik import IKSolver, seed_configuration
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig

REPO = Path(__file__).resolve().parents[3]
GEOMETRY_YAML = REPO / 'config' / 'geometry.yaml'
#: How far the failing plane is shifted along the strap (its far end goes this much farther out).
SHIFT = 0.8


def _start(arm, tilt=0.0, s0=0.1, phi0=math.pi / 2):
    """Return the IK seed of the strap's initial tip: hinge at s0 along the tilt, r = s0."""
    tip = s0 * np.array([math.cos(tilt) + math.cos(phi0), math.sin(tilt) + math.sin(phi0)])
    return seed_configuration(arm, tip)


@pytest.fixture(scope='module')
def yaml_arm():
    """Return the arm with the strap plane of config/geometry.yaml (as the CLI loads it)."""
    return ArmModel(reach.load_config(GeometryConfig, [str(GEOMETRY_YAML)]))


@pytest.fixture(scope='module')
def far_arm(yaml_arm):
    """Return the arm with that plane shifted SHIFT along its x axis (the strap's direction)."""
    plane = yaml_arm.plane
    origin = plane.origin + SHIFT * plane.rotation[:, 0]
    return ArmModel(replace(yaml_arm.geometry, plane_origin=tuple(origin)))


@pytest.fixture(scope='module')
def far_report(far_arm):
    return reach.check_reach(far_arm, _start(far_arm), 0.6)


@pytest.fixture(scope='module')
def flat0():
    """Return flat configuration 0 of seed 0, the strap geometry.yaml's plane was placed for."""
    generators = pytest.importorskip('velcro_sim.generators')
    return generators.episode_scenario('flat', 0, 0)


def test_the_geometry_yaml_plane_reaches_its_strap(yaml_arm, flat0):
    assert yaml_arm.geometry.plane_origin == GeometryConfig().plane_origin
    report = reach.check_reach(yaml_arm, _start(yaml_arm, flat0.tilt), flat0.strap_length,
                               tilt=(flat0.tilt, flat0.tilt))
    assert report.ok, report.summary()
    assert report.checked > 500 and not report.unreachable
    assert report.summary().startswith(f'reachable: all {report.checked} points of s = 0.10-0.60')


def test_the_fitted_placement_reaches_its_strap(flat0):
    placement = pytest.importorskip('velcro_eval.placement')
    origin, rpy, margin = placement.configuration_placement(None, None, 'flat', 0, 0)
    assert margin > 0.0
    arm = ArmModel(GeometryConfig(plane_origin=origin, plane_rpy=rpy))
    report = reach.check_reach(arm, _start(arm, flat0.tilt), flat0.strap_length,
                               tilt=(flat0.tilt, flat0.tilt))
    assert report.ok, report.summary()


def test_a_plane_08_m_farther_out_fails_at_the_far_end(far_arm, far_report):
    report = far_report
    assert not report.ok
    s = np.array([p.s for p in report.unreachable])
    assert s.max() == pytest.approx(0.6)
    assert 0.25 < s.min() < 0.5          # the near end peels; the far end does not
    summary = report.summary()
    assert summary.startswith(f'unreachable beyond s = {s.min():.2f} m at psi')
    assert f'({len(s)} of {report.checked} points)' in summary
    assert summary.endswith('move the strap plane toward the base or shorten strap_length')
    for point in report.unreachable:
        # The tips out of reach lie beyond the UR5's reach with the tool pointing down.
        assert np.allclose(far_arm.plane.to_base(point.tip_xy), point.tip_base)
        assert math.hypot(*point.tip_base[:2]) > 0.85
        assert reach.PSI_RANGE[0] - 1e-9 <= point.psi <= reach.PSI_RANGE[1] + 1e-9


def test_the_answer_agrees_with_solve_plane_point_by_point(far_arm, far_report):
    cfg = ForceLoopConfig()
    solver = IKSolver(far_arm, tolerance=cfg.ik_tolerance,
                      angle_tolerance=cfg.ik_angle_tolerance, damping=cfg.ik_damping)
    q0 = _start(far_arm)
    rotation, _ = far_arm.frame_pose(q0)
    held = far_arm.plane.rotation.T @ rotation
    listed = {p.tip_xy for p in far_report.unreachable}
    # The start's row (s = 0.1) is reachable, a step from the start.
    for psi in np.radians([45.0, 90.0, 135.0]):
        tip = 0.1 * np.array([1.0 + math.cos(psi), math.sin(psi)])
        assert solver.solve_plane(tip, rotation, q0).success
        assert not any(np.hypot(*(np.subtract(t, tip))) < 0.01 for t in listed)
    # The farthest points it lists are out of reach from every seed posture.
    far = sorted(far_report.unreachable, key=lambda p: -math.hypot(*p.tip_base[:2]))[:3]
    for point in far:
        assert not solver.solve_plane(point.tip_xy, rotation, q0).success
        with pytest.raises(ValueError):
            seed_configuration(far_arm, point.tip_xy, held, solver)


@pytest.mark.parametrize('psi_deg,tilt_deg', [(60.0, 0.0), (90.0, 0.0), (45.0, 20.0),
                                              (120.0, 10.0)])
def test_the_reach_boundary_is_where_a_warm_started_walk_fails(far_arm, psi_deg, tilt_deg):
    # The force loop's check: solve_plane warm-started along the path, every 5 mm.
    psi, tilt = math.radians(psi_deg), math.radians(tilt_deg)
    q0 = _start(far_arm, tilt)
    cfg = ForceLoopConfig()
    solver = IKSolver(far_arm, tolerance=cfg.ik_tolerance,
                      angle_tolerance=cfg.ik_angle_tolerance, damping=cfg.ik_damping)
    rotation, _ = far_arm.frame_pose(q0)
    q, walk_fails = q0, None
    for s in np.arange(0.1, 0.6 + 1e-9, cfg.check_spacing):
        tip = s * np.array([math.cos(tilt) + math.cos(tilt + psi),
                            math.sin(tilt) + math.sin(tilt + psi)])
        result = solver.solve_plane(tip, rotation, q, max_iterations=100)
        if not result.success:
            walk_fails = s
            break
        q = result.q
    report = reach.check_reach(far_arm, q0, 0.6, tilt=(tilt, tilt), psi_range=(psi, psi),
                               offset=0.0, spacing=cfg.check_spacing)
    if walk_fails is None:
        assert report.ok, report.summary()      # psi = 120 deg turns back toward the base
        return
    assert not report.ok
    s = [p.s for p in report.unreachable]
    assert min(s) == pytest.approx(walk_fails, abs=2 * cfg.check_spacing)
    assert max(s) == pytest.approx(0.6)


def test_tips_are_sampled_within_spacing_and_on_the_strap_geometry():
    tilt, spacing = (-0.2, 0.3), 0.02
    samples = reach.tip_samples(0.1, 0.6, tilt, reach.PSI_RANGE, 0.03, spacing)
    s, t, psi, o, x, y = samples.T
    hinge = np.column_stack([s * np.cos(t), s * np.sin(t)])
    tip = np.column_stack([x, y])
    assert np.allclose(np.linalg.norm(tip - hinge, axis=1), s + o)
    assert np.allclose(np.arctan2(*(tip - hinge).T[::-1]), t + psi)
    assert s.min() == 0.1 and s.max() == 0.6 and o.max() == 0.03
    assert t.min() == -0.2 and t.max() == 0.3
    # The s rows: a step moves the tip by at most the spacing.
    rows = np.unique(s)
    assert np.max(np.diff(rows)) * 2.0 <= spacing + 1e-12


def test_summary_names_the_range_and_the_remedy():
    def point(s, psi_deg):
        return reach.ReachPoint(s, math.radians(psi_deg), (0.0, 0.0), (0.0, 0.0, 0.0))

    far = reach.ReachReport(False, 180, [point(0.42, 110.0), point(0.6, 135.0)],
                            s_range=(0.1, 0.6))
    assert far.summary() == ('unreachable beyond s = 0.42 m at psi >= 110 deg (2 of 180 '
                             'points); move the strap plane toward the base or shorten '
                             'strap_length')
    near = reach.ReachReport(False, 180, [point(0.1, 45.0), point(0.2, 60.0)],
                             s_range=(0.1, 0.6), too_far=False)
    assert near.summary() == ('unreachable for s = 0.10-0.20 m at psi <= 60 deg (2 of 180 '
                              'points); move the strap plane away from the base axis')


def _params_file(path, origin=None, extra=''):
    text = '/**:\n  ros__parameters:\n'
    if origin is not None:
        text += f'    plane_origin: [{origin[0]}, {origin[1]}, {origin[2]}]\n'
    path.write_text(text + extra, encoding='utf-8')
    return str(path)


def test_cli_exit_status_summary_and_json(tmp_path, capsys, far_arm, yaml_arm):
    good = _params_file(tmp_path / 'good.yaml')
    assert reach.main(['--params', good]) == 0
    assert capsys.readouterr().out.startswith('reachable: all ')
    far = _params_file(tmp_path / 'far.yaml', far_arm.geometry.plane_origin)
    out = tmp_path / 'reach.json'
    assert reach.main(['--params', good, '--params', far, '--json', str(out)]) == 1
    line = capsys.readouterr().out.strip()
    assert line.startswith('unreachable beyond s = ') and '\n' not in line
    doc = json.loads(out.read_text())
    assert doc['ok'] is False and doc['summary'] == line
    assert doc['q_start_source'] == 'seed'
    assert doc['plane_origin'] == pytest.approx(list(far_arm.geometry.plane_origin))
    assert doc['start_tip'] == pytest.approx([0.1, 0.1], abs=1e-4)
    # The start configuration from the sim's initial_joints, as the nodes read them.
    q0 = _start(yaml_arm).tolist()
    joints = _params_file(tmp_path / 'joints.yaml', extra='velcro_sim:\n  ros__parameters:\n'
                          f'    use_initial_joints: true\n    initial_joints: {q0}\n')
    assert reach.main(['--params', joints, '--json', str(out)]) == 0
    assert json.loads(out.read_text())['q_start'] == pytest.approx(q0)


def test_cli_errors_are_one_line_naming_the_fix(tmp_path, capsys):
    away = _params_file(tmp_path / 'away.yaml', (3.0, 0.0, 0.0))
    assert reach.main(['--params', away]) == 1
    err = capsys.readouterr().err.strip()
    assert '\n' not in err and 'plane_origin' in err and 'initial_joints' in err
    assert reach.main(['--strap-length', '0.05']) == 1
    err = capsys.readouterr().err.strip()
    assert '\n' not in err and 'strap_length' in err


def test_a_running_arms_joint_state_is_the_start(yaml_arm):
    q0 = _start(yaml_arm)
    names = list(reversed(yaml_arm.geometry.joints))           # any order, by name
    report, context = reach.check_param_files([], 0.6, joint_state=(names, q0[::-1]))
    assert report.ok and context['q_start_source'] == 'joint_state'
    assert context['q_start'] == pytest.approx(q0.tolist())


def test_the_early_exit_changes_no_answer(far_arm, far_report):
    full = reach.check_reach(far_arm, _start(far_arm), 0.6, stall_exit=False)
    assert [p.tip_xy for p in full.unreachable] == [p.tip_xy for p in far_report.unreachable]


def test_the_orientation_held_is_the_one_given(far_arm):
    # The tool leaning about the plane's x axis moves the reach boundary along the strap.
    q0 = _start(far_arm)
    rotation, _ = far_arm.frame_pose(q0)
    plane = far_arm.plane.rotation

    def first_unreachable(lean):
        c, s = math.cos(lean), math.sin(lean)
        held = plane @ np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]) @ plane.T \
            @ rotation
        report = reach.check_reach(far_arm, q0, 0.6, psi_range=(math.pi / 2, math.pi / 2),
                                   tool_rotation=held)
        return min(p.s for p in report.unreachable)

    level = min(p.s for p in reach.check_reach(
        far_arm, q0, 0.6, psi_range=(math.pi / 2, math.pi / 2)).unreachable)
    assert first_unreachable(0.0) == level
    assert first_unreachable(-0.6) < level < first_unreachable(0.6)
