# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The node graph's cores in one process, on a simulated clock (no ROS, no DDS).

``python -m velcro_eval.loop_sim [--shapes flat,arc,corner] [--episodes N]
[--seed S] [--params FILE ...] [--json OUT]`` runs what ``./velcro demo``
runs -- the sim world (:mod:`velcro_sim.sim_world`), the tautness force loop
(:mod:`velcro_controller.force_loop`), the estimator's dwell and filter step
(:mod:`velcro_estimator.estimator_core`) and Algorithm 1 through
:func:`velcro_controller.peeling_loop.run_loop` -- with the same parameter
files and placement, but ticking all of them at the control rate of one
simulated clock.  Commands reach the arm ``delay`` cycles late (the graph's
DDS and scheduling), and every step waits ``overhead`` seconds between the
estimate and the next primitive (planning and messages).

It isolates what the graph adds to the ideal evaluation (compliance, the
force loop's execution about the estimated hinge, the dwell's noise) from
what DDS and the operating system add, deterministically, and faster than
real time.  The episode's ``wall_s`` is simulated time: what the graph would
take on an unloaded machine.
"""

from __future__ import annotations

import argparse
from collections import deque
import json
import math
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
from velcro_controller import conversions
from velcro_controller.force_loop import (
    ForceLoop, ForceLoopConfig, Goal, JointSample, NON_PEELING, PEELING, PRETENSION,
    WrenchSample)
from velcro_controller.peeling_loop import Belief, Outcome, run_loop, search_direction
from velcro_controller.planner import HeuristicPlanner, PlannerConfig
from velcro_controller.planner_config import PlannerNodeConfig
from velcro_estimator import params
from velcro_estimator.estimator_core import (
    EstimatorCore, EstimatorNodeConfig, INITIALIZE, REINITIALIZE, UPDATE)
from velcro_estimator.geometry import GeometryConfig, rpy_matrix
from velcro_estimator.particle_filter import FilterConfig, ParticleFilter
from velcro_estimator.strap_model import HX, HY, path_cost, THETA, wrap_angle
from velcro_eval.graph import config_dir, GEOMETRY_FILE
from velcro_sim.sim_world import select_scenario, SimNodeConfig, SimWorld


#: Where the strap plane goes: fitted horizontal, fitted vertical, or the parameter files'.
PLACEMENTS = ('fit', 'vertical', 'params')


class EpisodeTimeout(RuntimeError):
    """A primitive or a dwell ran past its simulated time limit."""


_load = params.load_files


class GraphSim:
    """The four nodes' cores on one clock (see the module docstring)."""

    def __init__(self, shape: str, seed: int, index: int, extra: Sequence[str] = (),
                 delay: int = 2, overhead: float = 0.03, placement: str = 'fit',
                 strap_length: Optional[float] = None) -> None:
        from velcro_eval.evaluate import make_scenario
        from velcro_eval.placement import episode_tips, fit_placement, fit_vertical_placement

        folder = config_dir()

        def files(own: str) -> List[str]:
            return [str(folder / GEOMETRY_FILE), str(folder / own)] + list(extra)

        if placement not in PLACEMENTS:
            raise ValueError(f'placement must be one of {PLACEMENTS}, got {placement!r}')
        plane = {}                   # 'params': the strap plane of the parameter files
        if placement == 'fit':
            origin, rpy, _ = fit_placement(episode_tips(make_scenario(shape, seed, index), seed,
                                                        shape, index))
            plane = {'plane_origin': list(origin), 'plane_rpy': list(rpy)}
        elif placement == 'vertical':
            sim = _load(SimNodeConfig, files('sim.yaml'), 'velcro_sim', shape=shape, seed=seed,
                        index=index)
            origin, rpy, reached = fit_vertical_placement(
                episode_tips(make_scenario(shape, seed, index), seed, shape, index),
                _load(GeometryConfig, files('sim.yaml'), 'velcro_sim'),
                rpy_matrix(sim.tool_rotation_rpy))
            if reached < 1.0:
                raise ValueError(f'no vertical placement reaches {shape} {index} of seed {seed} '
                                 f'({100 * reached:.0f} % of its path)')
            plane = {'plane_origin': list(origin), 'plane_rpy': list(rpy)}
        self.geometry = _load(GeometryConfig, files('sim.yaml'), 'velcro_sim', **plane)
        self.sim_config = _load(SimNodeConfig, files('sim.yaml'), 'velcro_sim', shape=shape,
                                seed=seed, index=index)
        self.loop_config = _load(ForceLoopConfig, files('force_loop.yaml'), 'velcro_force_loop')
        self.settings = _load(EstimatorNodeConfig, files('estimator.yaml'), 'velcro_estimator')
        filter_config = _load(FilterConfig, files('estimator.yaml'), 'velcro_estimator')
        self.planner_config = _load(PlannerConfig, files('planner.yaml'), 'velcro_planner')
        self.planner_settings = _load(PlannerNodeConfig, files('planner.yaml'),
                                      'velcro_planner')
        self.scenario = select_scenario(self.sim_config)
        # The PeelEpisode goal's: the demo's user knows the strap (negative: unknown).
        self.strap_length = self.scenario.strap_length if strap_length is None \
            else float(strap_length)
        self.world = SimWorld(self.sim_config, self.geometry, self.scenario)
        arm = self.world.arm_model
        self.loop = ForceLoop(self.loop_config, arm)
        pf_seed = None if self.settings.seed < 0 else self.settings.seed
        self.estimator = EstimatorCore(
            arm, ParticleFilter(filter_config, np.random.default_rng(pf_seed)), self.settings)
        self.delay = int(delay)
        self.overhead = float(overhead)
        self.dt = self.loop_config.dt
        self.now = 0.0
        self.queue: deque = deque()
        self.truths: List[np.ndarray] = []      # the true state at each estimate
        self.estimates: List[np.ndarray] = []
        self.kinds: List[int] = []
        self.max_tension = 0.0
        self.rotation_cycles = 0       # of the rotations that did not end released
        self.rotation_taut = 0
        self._turn = [0, 0]            # the running rotation's cycles, taut ones

    # -- the clock -------------------------------------------------------------------------
    def tick(self):
        """Advance one control cycle: sim, force loop, arm command, estimator samples."""
        self.now += self.dt
        tick = self.world.tick(self.dt)
        g = self.geometry
        out = self.loop.cycle(self.now, WrenchSample(self.now, g.tool_frame, tick.force,
                                                     tick.torque),
                              JointSample(self.now, g.joints, tick.q))
        if out.q_command is not None:
            self.queue.append(out.q_command)
        while len(self.queue) > self.delay:
            self.world.arm.command(self.queue.popleft())
        est = self.estimator
        if self.loop.bias_ready:
            est.on_bias(self.loop.bias_frame, self.loop.bias_force)
        est.on_joint_state(g.joints, tick.q)
        est.on_wrench(self.now, g.tool_frame, tick.force)
        tension = float(self.world.strap.tension)
        self.max_tension = max(self.max_tension, tension)
        goal = self.loop.goal
        if goal is not None and goal.type == NON_PEELING:
            self._turn[0] += 1
            self._turn[1] += tension > self.loop_config.tension_threshold
        return out

    def hold(self, seconds: float) -> None:
        """Let ``seconds`` pass with no primitive running (planning, messages)."""
        for _ in range(int(round(seconds / self.dt))):
            self.tick()

    # -- the injected executor and estimator ----------------------------------------------
    def primitive(self, goal: Goal, tare: bool = False):
        """Run one force-loop primitive to its result."""
        early = self.loop.start(goal, self.now, tare=tare)
        if early is not None:
            return early
        self._turn = [0, 0]
        limit = self.now + self.planner_settings.primitive_timeout
        while self.now < limit:
            out = self.tick()
            if out.result is not None:
                if self.loop.stiffness.identified:   # /velcro/strap_stiffness
                    self.estimator.on_strap_ea(self.loop.strap_ea)
                if not out.result.released:          # as the planner node counts them
                    self.rotation_cycles += self._turn[0]
                    self.rotation_taut += self._turn[1]
                return out.result
        self.loop.cancel()
        raise EpisodeTimeout('primitive_timeout')

    def filter_step(self, seq: int, mode: int, plan=None) -> Belief:
        """Request a filter step, tick through its dwell and return the belief."""
        self.hold(self.overhead)
        est = self.estimator
        if plan is None:
            est.request(self.now, seq, mode, None)
        else:
            est.request(self.now, seq, mode, plan.action, plan.updates,
                        plan.run_theta_estimator)
        limit = self.now + self.planner_settings.estimate_timeout
        while self.now < limit:
            self.tick()
            done = est.poll(self.now)
            if done is not None:
                self.truths.append(np.asarray(self.world.strap.true_state(), dtype=float))
                self.estimates.append(np.asarray(done.estimate.mean, dtype=float))
                self.kinds.append(-1 if plan is None else int(plan.action.s))
                return Belief(done.estimate, done.particles)
        raise EpisodeTimeout('estimate_timeout')

    def run(self) -> Dict[str, Any]:
        """Run one episode; return the demo's JSON keys (E from the truth, as the demo)."""
        start_wall = time.monotonic()
        settings = self.planner_settings
        self.hold(0.1)                     # the first samples reach the force loop
        result = self.primitive(Goal(PRETENSION, alpha=settings.pretension_alpha,
                                     distance=settings.pretension_travel), tare=True)
        reason = '' if result.success and result.taut else (result.reason or 'slack')
        out = None
        if not reason:
            seq = [1]
            belief = {'last': self.filter_step(seq[0], INITIALIZE)}

            def execute(plan) -> Outcome:
                action = plan.action
                hinge = np.asarray(belief['last'].estimate.mean)[[HX, HY]]
                hinge = (float(hinge[0]), float(hinge[1]))      # as the planner node sends it
                if action.s == PEELING:
                    goal = Goal(PEELING, alpha=action.alpha, distance=action.d, hinge=hinge)
                else:
                    goal = Goal(NON_PEELING, delta_phi=action.dphi, hinge=hinge)
                return conversions.outcome_from_result(self.primitive(goal))

            def estimate(plan, outcome) -> Belief:
                seq[0] += 1
                belief['last'] = self.filter_step(seq[0], UPDATE, plan)
                return belief['last']

            def recover(last, outcome):
                # As the planner node: a pull along the strap, then REINITIALIZE.
                hinge = np.asarray(last.estimate.mean)[[HX, HY]]
                alpha = search_direction(hinge, outcome.info.tip)
                found = self.primitive(Goal(PRETENSION, alpha=alpha,
                                            distance=settings.lost_tension_search), tare=True)
                if not (found.success and found.taut):
                    return None
                seq[0] += 1
                belief['last'] = self.filter_step(seq[0], REINITIALIZE)
                return belief['last']

            config = self.planner_config
            loop = settings.loop_config(config.forbidden_margin_deg, None,
                                        self.strap_length)
            try:
                out = run_loop(HeuristicPlanner(config, np.random.default_rng(settings.seed)),
                               execute, estimate, belief['last'], loop, recover=recover)
                reason = '' if out.success else out.reason
            except EpisodeTimeout as err:
                reason = str(err)
        return self._summary(reason, out, time.monotonic() - start_wall)

    def _summary(self, reason: str, out, compute_s: float) -> Dict[str, Any]:
        strap = self.world.strap
        truth_ok = bool(strap.finished) and not bool(strap.forbidden)
        claimed = not reason
        success = claimed and truth_ok
        if not reason and not success:
            reason = 'forbidden_zone' if strap.forbidden else 'not_finished'
        truths = np.array(self.truths).reshape(-1, 5)
        ests = np.array(self.estimates).reshape(-1, 5)
        cost = 0.0
        final = np.asarray(strap.true_state(), dtype=float)
        for k in range(1, len(truths) + 1):
            before = truths[k - 1]
            after = truths[k] if k < len(truths) else final
            kind = self.kinds[k] if k < len(self.kinds) else 0
            path = before + np.linspace(0.0, 1.0, 11)[:, None] * (after - before)
            cost += path_cost(path, 0 if kind == PEELING else 1)
        dh = np.hypot(ests[:, HX] - truths[:, HX], ests[:, HY] - truths[:, HY])
        dth = wrap_angle(ests[:, THETA] - truths[:, THETA])
        rms = (lambda e: float(np.sqrt(np.mean(e ** 2))) if len(e) else float('nan'))
        return {
            'success': success, 'reason': reason or 'success', 'cost': cost,
            # The planner said success where the truth disagrees: what must never happen.
            'false_success': claimed and not truth_ok,
            'peeled_m': float(strap.true_state()[4]),
            'strap_length_m': float(self.scenario.strap_length),
            'lost_tension': int(out.lost_tension) if out is not None else 0,
            'recoveries': int(out.recoveries) if out is not None else 0,
            'steps': int(out.steps) if out is not None else 0, 'wall_s': self.now,
            'force_limit_stops': int(out.force_limit_stops) if out is not None else 0,
            'tension_rises': int(out.tension_rises) if out is not None else 0,
            'hinge_rmse_m': rms(dh), 'theta_rmse_deg': math.degrees(rms(dth)),
            'theta_error_deg': [math.degrees(abs(float(dth[k]))) for k in (0, -1)]
            if len(dth) else None,                         # at the first and last estimate
            'max_tension_n': self.max_tension,
            'rotation_taut_fraction': (self.rotation_taut / self.rotation_cycles
                                       if self.rotation_cycles else None),
            'compute_s': compute_s,
        }


def parse_args(argv=None) -> argparse.Namespace:
    """Parse the command line (see the module docstring)."""
    p = argparse.ArgumentParser(prog='python -m velcro_eval.loop_sim', description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--shapes', default='flat', help='comma-separated paper shapes')
    p.add_argument('--episodes', type=int, default=1, help='configurations per shape')
    p.add_argument('--first', type=int, default=0, help='first configuration index')
    p.add_argument('--seed', type=int, default=0, help='root seed of the configurations')
    p.add_argument('--params', action='append', default=[],
                   help='ROS 2 parameter file over the config/ defaults (repeatable)')
    p.add_argument('--delay', type=int, default=2, help='command delay [control cycles]')
    p.add_argument('--overhead', type=float, default=0.03,
                   help='hold between an estimate and the next primitive [s]')
    p.add_argument('--placement', choices=PLACEMENTS, default='fit',
                   help="the strap plane: 'fit' places a horizontal one in the UR5's reach "
                   "per configuration (velcro_eval.placement), 'vertical' a vertical one "
                   "(the sim's tool_rotation_rpy held); 'params': the parameter files' "
                   'plane_origin / plane_rpy')
    p.add_argument('--strap-length', type=float, default=None, metavar='M',
                   help="the strap length the planner is told [m] (default: the scenario's; "
                   'negative: unknown)')
    p.add_argument('--json', metavar='OUT', help='write the per-episode results here')
    return p.parse_args(argv)


def main(argv=None) -> int:
    """Run the episodes; print one line each and the per-shape summary."""
    args = parse_args(argv)
    rows = []
    for shape in args.shapes.split(','):
        for index in range(args.first, args.first + args.episodes):
            sim = GraphSim(shape, args.seed, index, args.params, args.delay, args.overhead,
                           args.placement, args.strap_length)
            row = dict(shape=shape, seed=args.seed, index=index, **sim.run())
            rows.append(row)
            print(f"{shape} {index}: {'ok  ' if row['success'] else 'FAIL'} {row['reason']:14s} "
                  f"E {row['cost']:6.1f} steps {row['steps']:3d} sim {row['wall_s']:6.1f} s "
                  f"hinge {100 * row['hinge_rmse_m']:5.2f} cm theta "
                  f"{row['theta_rmse_deg']:5.1f} deg max T {row['max_tension_n']:5.1f} N "
                  f"rotations taut {row['rotation_taut_fraction'] or 0:.3f} "
                  f"force-limit stops {row['force_limit_stops']} "
                  f"tension rises {row['tension_rises']} lost tension {row['lost_tension']} "
                  f"peeled {100 * row['peeled_m']:.1f} of {100 * row['strap_length_m']:.0f} cm"
                  f"{' FALSE SUCCESS' if row['false_success'] else ''} "
                  f"({row['compute_s']:.0f} s)", flush=True)
    for shape in args.shapes.split(','):
        mine = [r for r in rows if r['shape'] == shape]
        ok = [r for r in mine if r['success']]
        false = sum(bool(r['false_success']) for r in mine)
        print(f'{shape}: eta {100 * len(ok) / len(mine):.0f} % of {len(mine)}, '
              f'false successes {false}, E '
              f"{np.mean([r['cost'] for r in ok]) if ok else float('nan'):.1f}, sim time "
              f"{np.mean([r['wall_s'] for r in mine]):.0f} s")
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(rows, stream, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
