# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Reach check before the first primitive: whether the arm can peel the whole strap.

The force loop holds the tool orientation it has at the pretension and refuses
a primitive whose path the IK cannot reach with it ('unreachable'); that
refusal is often the first sign that the strap plane is where the arm cannot
peel the whole strap.  :func:`check_reach` asks the same IK
(:class:`velcro_controller.ik.IKSolver`, warm-started along the walk, the
orientation of ``q_start``) beforehand, over the worst-case tips the planner
may command on an unknown surface: hinges along the strap plane's x axis (the
paper's world frame: the strap starts at the origin and runs along +x before
tilt) from ``initial_peeled`` to ``strap_length``, tilted by up to +-``tilt``,
the peeled length r equal to the hinge's arc length s, and the tip at
``hinge + (r + o) (cos(t + psi), sin(t + psi))`` for peel angles psi across the
planner's range and o from 0 to ``regulation_max_offset`` (the force loop's
radial tension regulation).  The IK depends on the tip alone, so the tips are
checked one per grid cell of ``spacing``, best first from q_start's tip: each
warm-started from its solved neighbour, as the force loop tracks a path.

``python -m velcro_controller.reach --params FILE [...]`` (``./velcro
check-reach``) runs it on the geometry the nodes load and exits 0 when every
point is reachable.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import heapq
import json
import math
import os
from pathlib import Path
import sys
import time
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from velcro_controller.force_loop import ForceLoopConfig
from velcro_controller.ik import IKSolver, seed_configuration
from velcro_estimator import params
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig

#: Peel angles psi = phi - theta the planner may command: it targets 80 deg and
#: explores 20-30 deg about it [rad].
PSI_RANGE = (math.radians(45.0), math.radians(135.0))
#: Grid spacing of the check along the strap, the peel angle and the tilt [m].
SPACING = 0.02
#: World angle of the peeled part at the start (the pretension pulls along it) [rad].
INITIAL_PHI = math.pi / 2.0
#: IK iteration cap per point (as the force loop's check of a primitive's path).
MAX_ITERATIONS = 100
#: Iterations after which a solve whose residual did not halve gives up.
STALL_CHUNK = 5


class ReachPoint(NamedTuple):
    """A checked tip: hinge arc length s [m], peel angle psi [rad], tip in P and in base_frame."""

    s: float
    psi: float
    tip_xy: Tuple[float, float]
    tip_base: Tuple[float, float, float]


@dataclass(frozen=True)
class ReachReport:
    """Outcome of :func:`check_reach` (``unreachable`` by s, then psi) and what was checked."""

    ok: bool
    checked: int
    unreachable: List[ReachPoint]
    s_range: Tuple[float, float] = (0.0, 0.0)
    psi_range: Tuple[float, float] = PSI_RANGE
    tilt_range: Tuple[float, float] = (0.0, 0.0)
    offset: float = 0.0
    too_far: bool = True        # most failing tips lie farther from the base than the start's

    def summary(self) -> str:
        """Return one line: everything reachable, or where it does not reach and what to change."""
        deg = math.degrees
        if self.ok:
            tilt = _span(deg(self.tilt_range[0]), deg(self.tilt_range[1]), signed=True)
            return (f'reachable: all {self.checked} points of s = {self.s_range[0]:.2f}-'
                    f'{self.s_range[1]:.2f} m, psi {_span(*np.degrees(self.psi_range))} deg, '
                    f'tilt {tilt} deg, +{self.offset:.3f} m radial')
        s = np.array([p.s for p in self.unreachable])
        psi = np.degrees([p.psi for p in self.unreachable])
        s_lo, s_hi = float(s.min()), float(s.max())
        first, last = self.s_range
        tol = 1e-9
        if s_hi - s_lo < tol:
            where = f'at s = {s_lo:.2f} m'
        elif s_hi >= last - tol and s_lo > first + tol:
            where = f'beyond s = {s_lo:.2f} m'
        else:
            where = f'for s = {s_lo:.2f}-{s_hi:.2f} m'
        p_lo, p_hi = float(psi.min()), float(psi.max())
        psi_lo, psi_hi = deg(self.psi_range[0]), deg(self.psi_range[1])
        if p_lo > psi_lo + 1e-6 and p_hi >= psi_hi - 1e-6:
            angles = f'psi >= {p_lo:.0f} deg'
        elif p_hi < psi_hi - 1e-6 and p_lo <= psi_lo + 1e-6:
            angles = f'psi <= {p_hi:.0f} deg'
        else:
            angles = f'psi {_span(p_lo, p_hi)} deg'
        if self.too_far:
            advice = 'move the strap plane toward the base'
            if s_lo > first + tol:
                advice += ' or shorten strap_length'
        else:
            advice = 'move the strap plane away from the base axis'
        return (f'unreachable {where} at {angles} ({len(self.unreachable)} of {self.checked} '
                f'points); {advice}')

    def to_dict(self) -> Dict[str, Any]:
        """Return the report as JSON-ready data (SI units; psi also in degrees)."""
        return {
            'ok': self.ok, 'checked': self.checked, 'summary': self.summary(),
            's_range': list(self.s_range), 'psi_range_deg': [math.degrees(v)
                                                             for v in self.psi_range],
            'tilt_range_deg': [math.degrees(v) for v in self.tilt_range],
            'offset': self.offset,
            'unreachable': [{'s': p.s, 'psi_deg': math.degrees(p.psi), 'tip_xy': list(p.tip_xy),
                             'tip_base': list(p.tip_base)} for p in self.unreachable],
        }


def _span(lo: float, hi: float, signed: bool = False) -> str:
    """Return 'lo-hi' of a range in degrees ('+-hi' when symmetric and signed, 'lo' if one)."""
    if signed and abs(lo + hi) < 1e-9:
        return f'+-{hi:.0f}'
    if abs(hi - lo) < 0.5:
        return f'{lo:.0f}'
    return f'{lo:.0f}..{hi:.0f}' if signed else f'{lo:.0f}-{hi:.0f}'


def _count(extent: float, spacing: float) -> int:
    """Return the samples of an interval of ``extent`` [m] at most ``spacing`` apart."""
    return max(2, int(math.ceil(extent / spacing - 1e-9)) + 1) if extent > 1e-12 else 1


def tip_samples(initial_peeled: float, strap_length: float, tilt_range: Tuple[float, float],
                psi_range: Tuple[float, float], offset: float, spacing: float) -> np.ndarray:
    """
    Return the commanded tips the check covers, (N, 6) ``[s, tilt, psi, o, tip_x, tip_y]``.

    s from ``initial_peeled`` to ``strap_length``, the tilt and the peel angle
    psi across their ranges and the radial offset o in [0, ``offset``], each
    sampled so that neighbouring tips are at most ``spacing`` apart (a step
    in s moves the tip by up to twice as much: s goes in half steps), so their
    ``spacing`` cells touch.
    """
    p_lo, p_hi = psi_range
    t_lo, t_hi = tilt_range
    offsets = np.linspace(0.0, offset, _count(offset, spacing))
    out = []
    for s in np.linspace(initial_peeled, strap_length,
                         _count(strap_length - initial_peeled, 0.5 * spacing)):
        reach = s + offset
        tilts = np.linspace(t_lo, t_hi, _count((t_hi - t_lo) * (s + reach), spacing))
        psis = np.linspace(p_lo, p_hi, _count((p_hi - p_lo) * reach, spacing))
        t, psi, o = (a.ravel() for a in np.meshgrid(tilts, psis, offsets, indexing='ij'))
        phi = t + psi
        out.append(np.column_stack([np.full(t.size, s), t, psi, o,
                                    s * np.cos(t) + (s + o) * np.cos(phi),
                                    s * np.sin(t) + (s + o) * np.sin(phi)]))
    return np.vstack(out)


def _cells(samples: np.ndarray, spacing: float) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return (representatives (M,), cell keys (M, 2)): one sample per ``spacing`` cell of the tip.

    The IK answer depends on the tip alone; a cell's representative is its
    sample of the smallest s, the earliest hinge that commands a tip there.
    """
    keys = np.floor(samples[:, 4:6] / spacing).astype(np.int64)
    order = np.lexsort((samples[:, 0], keys[:, 1], keys[:, 0]))
    sorted_keys = keys[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = np.any(sorted_keys[1:] != sorted_keys[:-1], axis=1)
    return order[first], sorted_keys[first]


def _solve(solver: IKSolver, target: np.ndarray, rotation: np.ndarray, q: np.ndarray,
           max_iterations: int, stall_exit: bool) -> Tuple[bool, np.ndarray]:
    """
    Solve as the force loop's path check does; with ``stall_exit``, give up once stalled.

    In chunks of STALL_CHUNK iterations, a chunk that does not halve the
    residual ends the solve: a point out of reach keeps the residual of the
    stretched pose nearest to it, where a reachable one converges in a few
    iterations from a neighbour.  At the stretched edge of reach the rest of
    the cap can swing the solution through a large error into another IK
    branch, not the continuous path the force loop tracks.
    """
    if not stall_exit:
        result = solver.solve(target, rotation, q, max_iterations=max_iterations)
        return result.success, result.q
    done, previous = 0, math.inf
    while done < max_iterations:
        chunk = min(STALL_CHUNK, max_iterations - done)
        result = solver.solve(target, rotation, q, max_iterations=chunk)
        if result.success:
            return True, result.q
        if result.error > 0.5 * previous:
            break
        done, previous, q = done + chunk, result.error, result.q
    return False, q


def check_reach(arm: ArmModel, q_start: Sequence[float], strap_length: float, *,
                initial_peeled: Optional[float] = None,
                tilt: Union[float, Tuple[float, float]] = 0.0,
                psi_range: Tuple[float, float] = PSI_RANGE,
                offset: Optional[float] = None, spacing: float = SPACING,
                loop_config: Optional[ForceLoopConfig] = None,
                tool_rotation: Optional[np.ndarray] = None,
                max_iterations: int = MAX_ITERATIONS, stall_exit: bool = True) -> ReachReport:
    """
    Check that the IK reaches every tip the planner may command, the tool held as at q_start.

    ``tilt`` bounds the unknown surface's tilt [rad]: +-tilt, or a (low, high)
    pair; ``initial_peeled`` defaults to the geometry's, ``offset`` to the
    force loop's ``regulation_max_offset``; ``loop_config`` (default: the
    shipped ForceLoopConfig) also gives the IK tolerances and damping;
    ``tool_rotation`` (base_frame) is the orientation held, default the tool's
    at q_start (the force loop's ``tool_rotation`` once it holds one).  The
    tips (:func:`tip_samples`) are checked one per ``spacing`` cell, in the
    order of the shortest warm start: from q_start's tip outward, each from
    its solved neighbour (a cell that fails passes its warm start on), as the
    force loop tracks a path from the pretension on.  ``stall_exit`` False
    gives every point the whole ``max_iterations`` (see :func:`_solve`).
    """
    cfg = loop_config or ForceLoopConfig()
    s0 = arm.geometry.initial_peeled if initial_peeled is None else float(initial_peeled)
    offset = cfg.regulation_max_offset if offset is None else float(offset)
    t_range = (-abs(float(tilt)), abs(float(tilt))) if np.ndim(tilt) == 0 else \
        (float(min(tilt)), float(max(tilt)))
    psi_range = (float(min(psi_range)), float(max(psi_range)))
    q_start = np.asarray(q_start, dtype=float).reshape(arm.dof)
    values = (s0, strap_length, offset, spacing) + t_range + psi_range
    if not (all(math.isfinite(v) for v in values) and np.all(np.isfinite(q_start))):
        raise ValueError('check_reach needs finite lengths, angles and q_start')
    if not 0.0 < s0 < strap_length:
        raise ValueError(f'check_reach needs 0 < initial_peeled ({s0}) < strap_length '
                         f'({strap_length})')
    if spacing <= 0.0 or offset < 0.0:
        raise ValueError('check_reach needs spacing > 0 and offset >= 0')
    solver = IKSolver(arm, tolerance=cfg.ik_tolerance, angle_tolerance=cfg.ik_angle_tolerance,
                      max_iterations=max_iterations, damping=cfg.ik_damping)
    rotation = arm.frame_pose(q_start)[0] if tool_rotation is None else \
        np.asarray(tool_rotation, dtype=float).reshape(3, 3)
    samples = tip_samples(s0, float(strap_length), t_range, psi_range, offset, float(spacing))
    chosen, keys = _cells(samples, float(spacing))
    points = samples[chosen]
    tips = points[:, 4:6]
    plane = arm.plane
    targets = plane.origin + tips @ plane.rotation[:, :2].T
    index = {key: i for i, key in enumerate(map(tuple, keys.tolist()))}
    start_tip = arm.tip_plane(q_start)
    # Best first by the length of the warm start: (jump [m], cell, warm-start cell or -1).
    heap = [(float(d), i, -1) for i, d in enumerate(np.hypot(*(tips - start_tip).T))]
    heapq.heapify(heap)
    processed = np.zeros(len(points), dtype=bool)
    solved = np.zeros(len(points), dtype=bool)
    qs = np.empty((len(points), arm.dof))
    while heap:
        _, i, source = heapq.heappop(heap)
        if processed[i]:
            continue
        processed[i] = True
        ok, q = _solve(solver, targets[i], rotation, q_start if source < 0 else qs[source],
                       max_iterations, stall_exit)
        if ok:
            solved[i], qs[i] = True, q
        warm = i if ok else source
        warm_tip = start_tip if warm < 0 else tips[warm]
        kx, ky = keys[i]
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                j = index.get((kx + dx, ky + dy))
                if j is not None and not processed[j]:
                    heapq.heappush(heap, (float(np.hypot(*(tips[j] - warm_tip))), j, warm))
    bad = np.flatnonzero(~solved)
    bad = bad[np.lexsort((points[bad, 2], points[bad, 0]))]
    start_distance = float(np.linalg.norm(arm.tip_base(q_start)))
    too_far = bool(np.mean(np.linalg.norm(targets[bad], axis=1) > start_distance) >= 0.5) \
        if len(bad) else True
    unreachable = [ReachPoint(float(points[i, 0]), float(points[i, 2]),
                              (float(tips[i, 0]), float(tips[i, 1])),
                              (float(targets[i, 0]), float(targets[i, 1]),
                               float(targets[i, 2]))) for i in bad]
    return ReachReport(ok=not len(bad), checked=len(points), unreachable=unreachable,
                       s_range=(s0, float(strap_length)), psi_range=psi_range,
                       tilt_range=t_range, offset=offset, too_far=too_far)


# ----------------------------------------------------------------------------- CLI
#: The node whose parameter sections the CLI reads (the force loop refuses unreachable paths).
NODE = 'velcro_force_loop'


def config_file(name: str) -> Path:
    """Return a shipped parameter file: $VELCRO_CONFIG_DIR, ./config, the source tree, share."""
    candidates = [Path(os.environ['VELCRO_CONFIG_DIR'])] if os.environ.get(
        'VELCRO_CONFIG_DIR') else []
    candidates += [Path.cwd() / 'config', Path(__file__).resolve().parents[3] / 'config']
    for package in ('velcro_estimator', 'velcro_controller'):
        try:
            from ament_index_python.packages import get_package_share_directory

            candidates.append(Path(get_package_share_directory(package)) / 'config')
        except Exception:  # noqa: BLE001 (no ament index, or the package is not installed)
            pass
    for folder in candidates:
        if (folder / name).is_file():
            return folder / name
    raise FileNotFoundError(f'no {name} in {[str(c) for c in candidates]}; set '
                            'VELCRO_CONFIG_DIR to the repository config/ folder')


def load_config(cls, files: Sequence[str], node: str = NODE):
    """Return ``cls`` as ``node`` reads it from ``files`` (keys of other configs skipped)."""
    return params.load_files(cls, files, node)


def initial_joints(files: Sequence[str]) -> Optional[np.ndarray]:
    """Return ``initial_joints`` of the files when they set ``use_initial_joints`` (the sim's)."""
    values = params.read_params_files(files, 'velcro_sim')
    if values.get('use_initial_joints') is True and 'initial_joints' in values:
        return np.asarray(values['initial_joints'], dtype=float)
    return None


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    """Parse the command line (see ``--help``)."""
    p = argparse.ArgumentParser(
        prog='velcro check-reach',
        description='Check that the arm reaches every tip the planner may command on the '
        'strap, with the tool orientation held from the start (exit 0: all reachable).')
    p.add_argument('--params', action='append', default=[], metavar='FILE',
                   help='ROS 2 parameter file over config/geometry.yaml and '
                   'config/force_loop.yaml (repeatable; later wins)')
    p.add_argument('--strap-length', type=float, default=0.6, help='strap length [m] '
                   '(default 0.6)')
    p.add_argument('--tilt-deg', type=float, default=0.0,
                   help='bound of the surface tilt, +- [deg] (default 0)')
    p.add_argument('--psi-deg', type=float, nargs=2, default=[45.0, 135.0],
                   metavar=('LOW', 'HIGH'), help='peel angles the planner may use [deg] '
                   '(default 45 135)')
    p.add_argument('--spacing', type=float, default=SPACING,
                   help=f'grid spacing [m] (default {SPACING})')
    p.add_argument('--initial-joints', type=float, nargs='+', metavar='Q',
                   help='start configuration [rad] in joints order (default: initial_joints '
                   'of the files with use_initial_joints, else the IK seed of the initial tip)')
    p.add_argument('--full-iterations', action='store_true',
                   help="give every point the force loop's whole IK iteration cap instead of "
                   'giving up once the residual stalls (slower; may count points only a '
                   'swing into another IK branch reaches)')
    p.add_argument('--json', metavar='OUT', help='write the report as JSON')
    args = p.parse_args(argv)
    for path in args.params:
        if not Path(path).is_file():
            p.error(f'--params {path}: no such file')
    if args.spacing <= 0.0:
        p.error('--spacing must be > 0')
    return args


def check_param_files(files: Sequence[str], strap_length: float = 0.6,
                      q_start: Optional[Sequence[float]] = None,
                      joint_state: Optional[Tuple[Sequence[str], Sequence[float]]] = None,
                      **options) -> Tuple[ReachReport, Dict[str, Any]]:
    """
    Check the geometry the force loop node loads from ``files``; return (report, context).

    The files overlay config/geometry.yaml and config/force_loop.yaml.  The
    start is ``q_start`` (command order), else ``joint_state`` (names,
    positions: a running arm's), else ``initial_joints`` of the files with
    ``use_initial_joints``, else the IK seed of the strap's initial tip (hinge
    at ``initial_peeled`` on the untilted strap, peeled part along +y).
    ``options`` go to :func:`check_reach`.  Raises ValueError (one line naming
    what to change).
    """
    geometry_files = [str(config_file('geometry.yaml'))] + [str(p) for p in files]
    geometry = load_config(GeometryConfig, geometry_files)
    loop_config = load_config(ForceLoopConfig, geometry_files[:1] + [
        str(config_file('force_loop.yaml'))] + geometry_files[1:])
    arm = ArmModel(geometry)
    source = 'q_start'
    if q_start is None and joint_state is not None:
        q_start, source = arm.from_joint_state(*joint_state), 'joint_state'
    if q_start is None:
        q_start, source = initial_joints(files), 'initial_joints'
    s0 = geometry.initial_peeled
    start_tip = np.array([s0 + s0 * math.cos(INITIAL_PHI), s0 * math.sin(INITIAL_PHI)])
    if q_start is None:
        source = 'seed'
        try:
            q_start = seed_configuration(arm, start_tip)
        except ValueError:
            raise ValueError(f"the strap's initial tip ({start_tip[0]:.3f}, {start_tip[1]:.3f})"
                             ' m is out of reach with the tool pointing into the plane; move '
                             'plane_origin toward the base or give initial_joints') from None
    q_start = np.asarray(q_start, dtype=float)
    if q_start.shape != (arm.dof,):
        raise ValueError(f'initial_joints has {q_start.size} values; give {arm.dof} '
                         f'({", ".join(geometry.joints)})')
    t0 = time.perf_counter()
    report = check_reach(arm, q_start, strap_length,
                         **{'loop_config': loop_config, **options})
    context = {'seconds': time.perf_counter() - t0, 'q_start': q_start.tolist(),
               'q_start_source': source, 'start_tip': arm.tip_plane(q_start).tolist(),
               'plane_origin': list(geometry.plane_origin),
               'plane_rpy': list(geometry.plane_rpy), 'strap_length': strap_length,
               'params': [str(p) for p in files]}
    return report, context


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Print the summary; exit 0 when every point is reachable, 1 otherwise or on an error."""
    import yaml   # read_params_file's reader, for its errors

    args = parse_args(argv)
    try:
        report, context = check_param_files(
            args.params, args.strap_length, args.initial_joints,
            tilt=math.radians(args.tilt_deg),
            psi_range=tuple(math.radians(v) for v in args.psi_deg), spacing=args.spacing,
            stall_exit=not args.full_iterations)
    except (ValueError, OSError, yaml.YAMLError) as err:
        print('check-reach: error: ' + ' '.join(str(err).split()), file=sys.stderr)
        return 1
    print(report.summary())
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump({**report.to_dict(), **context}, stream, indent=2)
            stream.write('\n')
    return 0 if report.ok else 1


if __name__ == '__main__':
    raise SystemExit(main())
