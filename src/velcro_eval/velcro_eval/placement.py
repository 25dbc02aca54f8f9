# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Place a simulated strap where the UR5 can peel it: the strap plane per scenario.

The paper's configurations are 60 cm straps at tilts of +-60 deg; over all of
them the tip paths span about 1.4 m x 1.9 m, more than the UR5's reach with
the tool pointing down (the annulus :data:`RING` about the base axis in the
horizontal plane through the base, measured with the IK), so no single
placement of the strap plane serves every configuration -- just as a user
puts a real strap where their arm reaches it.  :func:`fit_placement` takes
the tip path of a configuration (from the core loop: Full-Obs and the
particle-filter heuristic, :func:`episode_tips`) and returns the
``plane_origin`` / ``plane_rpy`` (a horizontal plane turned about the base
axis) that keeps every tip deepest inside the annulus; the demo and the
comparisons hand it to every node.  The strap plane's frame stays the
paper's world frame, so the method sees the same problem whatever the
placement.
"""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np
from velcro_estimator.hinge_track import rotate_planar
from velcro_estimator.strap_model import wrap_angle

#: Reach of the UR5's tip with the default tool orientation (pointing down) in the
#: horizontal plane through the base: inner and outer radius about the base axis [m].
RING = (0.11, 0.91)
#: Rotation about the hinge the placement leaves room for at every state [rad].
SWING = math.radians(45.0)


def episode_tips(scenario, seed: int, shape: str, index: int, swing: float = None
                 ) -> np.ndarray:
    """Return the tip positions (K, 2) of the core loop's episodes, turned by +-``swing``."""
    from velcro_eval.episode import EpisodeConfig, make_rngs, run_episode

    tips = []
    for method in ('full_obs', 'pf_heuristic'):
        result = run_episode(scenario, method, make_rngs(seed, shape, index),
                             EpisodeConfig(record_trace=True), shape, index)
        true = result.trace['true']
        # The tips, and where a rotation of up to SWING about the hinge would take them
        # (the graph's estimates, and so its rotations, differ from the core's).
        swing = SWING if swing is None else float(swing)
        for turn in (np.linspace(-swing, swing, 5) if swing > 0.0 else (0.0,)):
            phi = true[:, 3] + turn
            tips.append(true[:, 0:2] + true[:, 4:5] * np.stack([np.cos(phi), np.sin(phi)], 1))
    return np.vstack(tips)


def fit_placement(tips: np.ndarray, ring: Tuple[float, float] = RING, height: float = 0.0
                  ) -> Tuple[Tuple[float, float, float], Tuple[float, float, float], float]:
    """
    Return (plane_origin, plane_rpy, margin [m]) keeping ``tips`` (K, 2) inside ``ring``.

    Searches the plane's yaw and the position of the tips in the annulus (by
    its symmetry, along +y of the base); ``margin`` is the smallest distance of
    a tip to the annulus' edges (negative: some tip is out of reach).
    """
    tips = np.asarray(tips, dtype=float)
    if tips.ndim != 2 or tips.shape[1] != 2 or not np.all(np.isfinite(tips)):
        raise ValueError('tips must be a finite (K, 2) array')
    centre = 0.5 * (tips.min(axis=0) + tips.max(axis=0))
    pts = tips - centre
    best = (-math.inf, 0.0, 0.0, 0.0)
    inner, outer = ring
    for yaw in np.radians(np.arange(0.0, 360.0, 5.0)):
        rotated = rotate_planar(pts, yaw)
        for rho in np.arange(0.30, 0.75, 0.01):
            for shift in np.arange(-0.2, 0.201, 0.02):
                x = rotated[:, 0] + shift
                y = rotated[:, 1] + rho
                radius = np.hypot(x, y)
                margin = float(min(np.min(radius - inner), np.min(outer - radius)))
                if margin > best[0]:
                    best = (margin, float(yaw), float(rho), float(shift))
    margin, yaw, rho, shift = best
    # base = origin + Rz(yaw) @ plane: the plane point `centre` lands at (shift, rho).
    origin_xy = np.array([shift, rho]) - rotate_planar(centre, yaw)
    yaw = wrap_angle(yaw)
    return ((float(origin_xy[0]), float(origin_xy[1]), float(height)), (0.0, 0.0, yaw),
            margin)


def matrix_rpy(rotation: np.ndarray) -> Tuple[float, float, float]:
    """Return the fixed-axis (roll, pitch, yaw) of a rotation matrix (``geometry.rpy_matrix``)."""
    r = np.asarray(rotation, dtype=float)
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    if abs(r[2, 0]) < 1.0 - 1e-9:
        return (math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0]))
    return (math.atan2(-r[1, 2], r[1, 1]), pitch, 0.0)      # gimbal lock: yaw folded into roll


def fit_vertical_placement(tips: np.ndarray, geometry, tool_rotation_plane=None,
                           samples: int = 60) -> Tuple[Tuple[float, float, float],
                                                       Tuple[float, float, float], float]:
    """
    Return (plane_origin, plane_rpy, reached) for a vertical strap plane the arm reaches.

    The plane stands in front of the arm, facing its base axis at a distance
    ``rho``, its x axis (the strap) turned by ``gamma`` within the plane; the
    tips' bounding-box centre sits at height ``h`` above the base.  Every
    candidate of a small grid is checked with the IK (the tool held at
    ``tool_rotation_plane`` relative to the plane, default
    ``ik.DEFAULT_TOOL_ROTATION``: the tool axis normal to the plane) on
    ``samples`` tips along the path, warm-started from tip to tip;
    ``reached`` is the fraction of them solved (1.0: all), the best first.
    """
    from velcro_controller.ik import (_SEED_POSTURES, DEFAULT_TOOL_ROTATION, IKSolver)
    from velcro_estimator.arm_kinematics import ArmModel
    from velcro_estimator.geometry import rpy_matrix

    tips = np.asarray(tips, dtype=float)
    if tips.ndim != 2 or tips.shape[1] != 2 or not np.all(np.isfinite(tips)):
        raise ValueError('tips must be a finite (K, 2) array')
    rel = DEFAULT_TOOL_ROTATION if tool_rotation_plane is None else \
        np.asarray(tool_rotation_plane, dtype=float)
    arm = ArmModel(geometry)
    solver = IKSolver(arm)
    path = tips[np.linspace(0, len(tips) - 1, max(2, int(samples))).astype(int)]
    centre = 0.5 * (tips.min(axis=0) + tips.max(axis=0))
    best = (-1.0, None, None)
    for gamma in np.radians(np.arange(0.0, 360.0, 45.0)):
        for rho in (0.25, 0.35, 0.45, 0.55):
            for height in (-0.2, 0.0, 0.2, 0.4):
                # Facing the base from +y: the plane's normal z points along -y (into the
                # plane, away from the arm with the default tool), its y up after gamma = 0.
                rotation = rpy_matrix((math.pi / 2, 0.0, math.pi)) @ rpy_matrix((0.0, 0.0, gamma))
                origin = np.array([0.0, rho, height]) - rotation[:, :2] @ centre
                points = origin + path @ rotation[:, :2].T
                tool = rotation @ rel
                reached = _walk(solver, arm, points, tool, _SEED_POSTURES)
                if reached > best[0]:
                    best = (reached, origin, rotation)
                if reached >= 1.0:
                    break
            if best[0] >= 1.0:
                break
        if best[0] >= 1.0:
            break
    reached, origin, rotation = best
    return (tuple(float(v) for v in origin), matrix_rpy(rotation), float(reached))


def _walk(solver, arm, points: np.ndarray, tool: np.ndarray, postures) -> float:
    """Return the fraction of ``points`` (base frame) the IK reaches, walking from the first."""
    q = None
    pan = math.atan2(points[0, 1], points[0, 0])
    for posture in postures:
        for offset in (math.pi / 2, -math.pi / 2, 0.0, math.pi):
            q0 = np.zeros(arm.dof)
            q0[:min(arm.dof, len(posture))] = posture[:arm.dof]
            q0[0] = wrap_angle(pan + offset)
            res = solver.solve(points[0], tool, q0, max_iterations=200)
            if res.success:
                q = res.q
                break
        if q is not None:
            break
    if q is None:
        return 0.0
    solved = 1
    for point in points[1:]:
        res = solver.solve(point, tool, q, max_iterations=100)
        if not res.success:
            break
        q, solved = res.q, solved + 1
    return solved / len(points)


def configuration_placement(scenario_file: str, name: str, shape: str, seed: int,
                            index: int):
    """
    Return (origin, rpy, margin) of one configuration's fitted placement.

    The scenario is ``name`` of ``scenario_file`` when a file is given, else
    the generated ``shape`` of ``seed`` and ``index``; see ``fit_placement``.
    """
    from velcro_eval.evaluate import load_scenario_file, make_scenario

    if scenario_file:
        scenario = load_scenario_file(scenario_file)[name]
    else:
        scenario = make_scenario(shape, seed, index)
    return fit_placement(episode_tips(scenario, seed, shape, index))


def placement_params_file(path, origin, rpy) -> None:
    """Write a ``/**`` parameter file with the placement (for every node)."""
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write('# The strap plane placed for this configuration '
                     '(velcro_eval.placement).\n/**:\n  ros__parameters:\n')
        stream.write(f'    plane_origin: [{origin[0]:.6f}, {origin[1]:.6f}, {origin[2]:.6f}]\n')
        stream.write(f'    plane_rpy: [{rpy[0]:.6f}, {rpy[1]:.6f}, {rpy[2]:.6f}]\n')


def main(argv=None) -> int:
    """Print the placement parameter file of one configuration (for ros2 launch users)."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(description='Write the strap-plane placement of one '
                                     'configuration as a /** ROS 2 parameter file.')
    parser.add_argument('--shape', default='flat')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--index', type=int, default=0)
    parser.add_argument('--scenario', help='scenario file (with --name)')
    parser.add_argument('--name')
    parser.add_argument('--out', default='-', help='file to write (default: stdout)')
    args = parser.parse_args(argv)
    origin, rpy, margin = configuration_placement(args.scenario, args.name, args.shape,
                                                  args.seed, args.index)
    out = '/dev/stdout' if args.out == '-' else args.out
    placement_params_file(out, origin, rpy)
    print(f'# margin inside the reach annulus: {margin:.3f} m', file=sys.stderr)
    return 0 if margin > 0.0 else 1


if __name__ == '__main__':
    raise SystemExit(main())
