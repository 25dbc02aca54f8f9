# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
r"""
``./velcro demo``: one peeling episode through the ROS node graph.

Usage::

    python -m velcro_eval.demo_node [--shape flat|arc|corner --seed S --index I |
        --scenario FILE --name NAME] [--method pf_heuristic|full_obs]
        [--json OUT] [--plot OUT.png] [--timeout S]
    python -m velcro_eval.demo_node --no-sim --params FILE [--json OUT]

Starts the sim, force loop, estimator and planner as separate processes
(:mod:`velcro_eval.graph`), sends one ``PeelEpisode`` goal, prints progress
and the result, and exits 0 on success.  The planner claims success only when
the strap let go in a peel at its known length (``--strap-length``, default the
simulated strap's).  With the sim, success means the
planner reports success *and* the ground truth agrees (the strap is off and
phi - theta never entered the forbidden zone); E is the true energy cost the
sim integrates.  ``--no-sim`` peels against whatever arm publishes the
driver's topics (``/joint_states`` and the wrench), with FILE a ROS 2
parameter file (geometry and anything else); it reports what it can without
ground truth.  With the sim, the strap plane is placed where the UR5 reaches
the configuration's whole tip path (:mod:`velcro_eval.placement`), and that
placement is given to every node.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import sys
import tempfile
import threading
import time
from typing import Any, Dict, List, Optional

from geometry_msgs.msg import WrenchStamped
import numpy as np
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import (
    qos_profile_sensor_data, QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy)
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from velcro_estimator.strap_model import wrap_angle
from velcro_eval.graph import Graph
from velcro_msgs.action import PeelEpisode
from velcro_msgs.msg import FilterStep, PeelingEstimate, StrapState

TRUTH_TOPIC = '/velcro/strap_state'
SIM_STALE_TIMEOUT = 0.2   # s: the force loop's stale-input limit against the simulated arm
LATCHED = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)


def parse_args(argv: Optional[List[str]] = None) -> argparse.Namespace:
    """Parse the command line (see the module docstring)."""
    parser = argparse.ArgumentParser(prog='velcro demo', description=__doc__.split('\n\n')[1])
    source = parser.add_argument_group('the simulated strap')
    source.add_argument('--shape', default='flat', choices=('flat', 'arc', 'corner'))
    source.add_argument('--seed', type=int, default=0)
    source.add_argument('--index', type=int, default=0)
    source.add_argument('--scenario', help='scenario file (velcro_sim format)')
    source.add_argument('--name', help='scenario name in --scenario')
    parser.add_argument('--method', default='pf_heuristic', choices=('pf_heuristic', 'full_obs'))
    parser.add_argument('--strap-length', type=float, metavar='M',
                        help="the strap's length the planner judges its end by [m] (default: "
                        "the simulated strap's; --no-sim: the planner's strap_length "
                        'parameter); negative: unknown')
    parser.add_argument('--no-sim', action='store_true', help='peel with an arm already running')
    parser.add_argument('--params', help='ROS 2 parameter file for every node (--no-sim: needed)')
    parser.add_argument('--skip-reach-check', action='store_true',
                        help='--no-sim: peel without first checking that the arm reaches the '
                        "strap's whole worst-case tip path (velcro_controller.reach)")
    parser.add_argument('--json', help='write the result as JSON here')
    parser.add_argument('--plot', help='write the true and estimated hinge tracks (PNG) here')
    parser.add_argument('--timeout', type=float, default=300.0, help='episode wall-time limit [s]')
    parser.add_argument('--truth-topic', default=TRUTH_TOPIC,
                        help='where the sim publishes its ground truth (tests move it away to '
                        'prove no peeling node reads it)')
    parser.add_argument('--log-dir', help='node logs (default: a temporary folder)')
    parser.add_argument('--quiet', action='store_true', help='no per-step progress lines')
    parser.add_argument('--trace', action='store_true',
                        help='add every estimate and the truth at its arrival to the JSON')
    args = parser.parse_args(argv)
    if args.no_sim and not args.params:
        parser.error('--no-sim needs --params FILE (the geometry of your arm and strap)')
    if args.no_sim and args.method == 'full_obs':
        parser.error('full_obs needs the simulator (ground truth)')
    if bool(args.scenario) != bool(args.name):
        parser.error('--scenario and --name go together')
    if args.params and not Path(args.params).is_file():
        parser.error(f'--params {args.params}: no such file')
    return args


def _state(msg) -> np.ndarray:
    return np.array([msg.hinge_x, msg.hinge_y, msg.theta, msg.phi, msg.peeled_length])


class Monitor:
    """Collects ground truth and estimates while the episode runs (a plain rclpy node)."""

    def __init__(self, node, truth_topic: Optional[str]) -> None:
        self.node = node
        self.truth_topic = truth_topic
        self.lock = threading.Lock()
        self.truths: List[StrapState] = []
        self.estimates: List[PeelingEstimate] = []
        self.pairs: List[tuple] = []
        self.sensors = {'joint_states': 0, 'wrench': 0}
        self.kinds: Dict[int, int] = {}       # FilterStep seq -> primitive type
        self.last_joint_state = None          # (names, positions): the reach check's start
        self.strap_ea: Optional[float] = None   # the force loop's measured EA [N]
        node.create_subscription(Float64, '/velcro/strap_stiffness', self._on_stiffness, LATCHED)
        node.create_subscription(PeelingEstimate, '/velcro/estimate', self._on_estimate, LATCHED)
        node.create_subscription(FilterStep, '/velcro/filter_step', self._on_step, RELIABLE)
        # Only to see that the arm is up; dropped once it is (they arrive at 500 Hz).
        self.sensor_subs = [
            node.create_subscription(JointState, '/joint_states', self._on_joint_state,
                                     qos_profile_sensor_data),
            node.create_subscription(WrenchStamped, '/force_torque_sensor_broadcaster/wrench',
                                     lambda _: self._count('wrench'), qos_profile_sensor_data)]
        if truth_topic:
            node.create_subscription(StrapState, truth_topic, self._on_truth, RELIABLE)

    def _on_step(self, msg: FilterStep) -> None:
        if msg.mode == FilterStep.UPDATE:
            self.kinds[int(msg.seq)] = int(msg.primitive.type)

    def action_cost(self) -> Optional[float]:
        """
        Return the true E of eq. (9) action by action, as the core evaluation sums it.

        Each action's cost is ``path_cost`` between the true states when the
        estimates before and after it arrived, with its own s (the sim's own
        running integral also counts the tip's sub-millimetre jitter as rotation).
        """
        from velcro_estimator.strap_model import path_cost

        with self.lock:
            pairs = list(self.pairs)
            final = self.truths[-1] if self.truths else None
        states = {int(e.primitive_seq): _state(t) for e, t in pairs}
        if not states or final is None:
            return None
        total = 0.0
        seqs = sorted(states)
        for seq in seqs[1:] + [seqs[-1] + 1]:
            kind = self.kinds.get(seq)
            before = states.get(seq - 1)
            after = states.get(seq, _state(final))
            if kind is None or before is None:
                continue
            path = before + np.linspace(0.0, 1.0, 11)[:, None] * (after - before)
            total += path_cost(path, 0 if kind == 0 else 1)
        return total

    def _count(self, key: str) -> None:
        self.sensors[key] += 1

    def _on_stiffness(self, msg: Float64) -> None:
        self.strap_ea = float(msg.data)

    def _on_joint_state(self, msg: JointState) -> None:
        self.last_joint_state = (list(msg.name), list(msg.position))
        self._count('joint_states')

    def _on_truth(self, msg: StrapState) -> None:
        with self.lock:
            self.truths.append(msg)

    def _on_estimate(self, msg: PeelingEstimate) -> None:
        with self.lock:
            self.estimates.append(msg)
            if self.truths:
                self.pairs.append((msg, self.truths[-1]))

    def metrics(self) -> Dict[str, Any]:
        """Return the hinge/theta RMSE, the largest true tension and the true E."""
        with self.lock:
            pairs = list(self.pairs)
            truths = list(self.truths)
        out: Dict[str, Any] = {'hinge_rmse_m': None, 'theta_rmse_deg': None,
                               'max_tension_n': None, 'true_cost': None,
                               'truth_finished': None, 'truth_forbidden': None,
                               'true_peeled_m': None}
        if pairs:
            dh = [math.hypot(e.hinge_x - t.hinge_x, e.hinge_y - t.hinge_y) for e, t in pairs]
            dth = [wrap_angle(e.theta - t.theta) for e, t in pairs]
            out['hinge_rmse_m'] = float(np.sqrt(np.mean(np.square(dh))))
            out['theta_rmse_deg'] = math.degrees(float(np.sqrt(np.mean(np.square(dth)))))
        if truths:
            out['max_tension_n'] = max(float(t.tension) for t in truths)
            out['true_cost'] = self.action_cost()
            out['sim_integrated_cost'] = float(truths[-1].cost)
            out['truth_finished'] = bool(truths[-1].finished)
            out['true_peeled_m'] = float(truths[-1].peeled_length)
            out['truth_forbidden'] = any(bool(t.forbidden) for t in truths)
        out.update(self._estimate_checks())
        return out

    def _estimate_checks(self) -> Dict[str, Any]:
        """Summarize the published estimates: count, finite, peeled-length range, theta fits."""
        with self.lock:
            estimates = list(self.estimates)
        values = np.array([[e.hinge_x, e.hinge_y, e.theta, e.phi, e.peeled_length]
                           + list(e.covariance)
                           + [e.theta_fit, e.theta_fit_std, e.surface_curvature]
                           for e in estimates]).reshape(-1, 33)
        angles = values[:, 2:4]
        return {'estimates': len(estimates),
                'estimates_finite': bool(np.all(np.isfinite(values))),
                'estimate_angles_wrapped': bool(np.all((angles > -math.pi)
                                                       & (angles <= math.pi))),
                'peeled_range_m': [float(values[:, 4].min()), float(values[:, 4].max())]
                if len(values) else None,
                'estimates_with_theta_fit': sum(bool(e.theta_fit_valid) for e in estimates)}

    def trace(self) -> List[Dict[str, Any]]:
        """Return every estimate (with the primitive it reflects) and the truth at its arrival."""
        with self.lock:
            pairs = list(self.pairs)
        fields = ('hinge_x', 'hinge_y', 'theta', 'phi', 'peeled_length')
        return [{'seq': int(e.primitive_seq), 'primitive': self.kinds.get(int(e.primitive_seq)),
                 'estimate': [float(getattr(e, f)) for f in fields],
                 'truth': [float(getattr(t, f)) for f in fields],
                 'true_tip': [float(t.tip_x), float(t.tip_y)], 'tension': float(t.tension)}
                for e, t in pairs]

    def readers(self, topic: str) -> List[str]:
        """Return the names of the nodes subscribed to ``topic``."""
        return sorted(info.node_name for info in self.node.get_subscriptions_info_by_topic(topic))


def _check_reach(args, joint_state) -> None:
    """Before the first primitive: the arm reaches the strap's worst-case tip path, or stop."""
    from velcro_controller.reach import check_param_files

    length = _strap_length(args)
    try:
        report, _ = check_param_files([args.params], length if length > 0.0 else 0.6,
                                      joint_state=joint_state)
    except ValueError as err:
        raise RuntimeError(f'reach check: {err}') from None
    if not report.ok:
        raise RuntimeError(f'reach check: {report.summary()} (--skip-reach-check to peel anyway)')
    print(f'[demo] reach check: {report.summary()}', flush=True)


def _strap_length(args) -> float:
    """Return the goal's strap length: the option's, else the simulated strap's (0: configured)."""
    if args.strap_length is not None:
        return float(args.strap_length) if args.strap_length >= 0.0 else -1.0
    if args.no_sim:
        return 0.0
    from velcro_eval.evaluate import load_scenario_file, make_scenario

    scenario = load_scenario_file(args.scenario)[args.name] if args.scenario \
        else make_scenario(args.shape, args.seed, args.index)
    return float(scenario.strap_length)


def _sim_params(args) -> Dict[str, Any]:
    if args.scenario:
        return {'scenario_file': str(Path(args.scenario).resolve()), 'scenario_name': args.name}
    return {'shape': args.shape, 'seed': args.seed, 'index': args.index}


def _placement(args, log_dir: Path) -> List[Path]:
    """Fit the strap plane for the simulated configuration; return its parameter file."""
    from velcro_eval.placement import configuration_placement, placement_params_file

    origin, rpy, margin = configuration_placement(args.scenario, args.name, args.shape,
                                                  args.seed, args.index)
    if margin <= 0.0:
        print(f'[demo] warning: the strap does not fit in the UR5 reach ({margin:.3f} m)',
              file=sys.stderr)
    path = log_dir / 'placement.yaml'
    placement_params_file(path, origin, rpy)
    with open(path, 'a', encoding='utf-8') as stream:
        # The Python sim on a small machine can stall for longer than a real driver
        # (50 ms); the force loop still stops on a stall of this length.
        stream.write(f'velcro_force_loop:\n  ros__parameters:\n'
                     f'    stale_timeout: {SIM_STALE_TIMEOUT}\n')
    return [path]


def run(args) -> Dict[str, Any]:
    """Run one episode; return the JSON-ready result."""
    log_dir = Path(args.log_dir or tempfile.mkdtemp(prefix='velcro-demo-'))
    log_dir.mkdir(parents=True, exist_ok=True)
    # The sim's strap goes where the arm reaches it; a --params file still has the last word.
    extra = [] if args.no_sim else _placement(args, log_dir)
    extra += [Path(args.params)] if args.params else []
    wall0 = time.monotonic()
    with Graph(log_dir, extra) as graph:
        if not args.no_sim:
            remaps = {} if args.truth_topic == TRUTH_TOPIC else {TRUTH_TOPIC: args.truth_topic}
            graph.start('sim', _sim_params(args), remaps)
        graph.start('force_loop')
        graph.start('estimator')
        planner_params = ({'ground_truth_topic': args.truth_topic}
                          if args.method == 'full_obs' else {})
        graph.start('planner', planner_params)
        rclpy.init()
        node = rclpy.create_node('velcro_demo')
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            monitor = Monitor(node, None if args.no_sim else args.truth_topic)
            result = _episode(args, node, executor, monitor, graph, wall0)
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()
    result['log_dir'] = str(log_dir)
    result['node_exit_codes'] = graph.exit_codes    # < 0: a node needed SIGTERM or SIGKILL
    return result


def _spin_until(executor, done, deadline: float, graph: Graph) -> bool:
    while not done():
        if time.monotonic() > deadline:
            return False
        graph.check()
        executor.spin_once(timeout_sec=0.05)
    return True


def _episode(args, node, executor, monitor: Monitor, graph: Graph, wall0: float):
    client = ActionClient(node, PeelEpisode, '/velcro/peel_episode')
    deadline = time.monotonic() + 60.0
    if not _spin_until(executor, lambda: client.server_is_ready(), deadline, graph):
        raise RuntimeError('the planner did not come up within 60 s (logs: '
                           f'{graph.log_dir})')
    if not _spin_until(executor, lambda: min(monitor.sensors.values()) > 10, deadline, graph):
        raise RuntimeError(f'no /joint_states or wrench arriving: {monitor.sensors} samples')
    for subscription in monitor.sensor_subs:
        node.destroy_subscription(subscription)
    if args.no_sim and not args.skip_reach_check:
        _check_reach(args, monitor.last_joint_state)
    goal = PeelEpisode.Goal(method=args.method, strap_length=_strap_length(args))
    future = client.send_goal_async(goal, feedback_callback=lambda fb: _progress(args, fb))
    t_start = time.monotonic()
    if not _spin_until(executor, future.done, time.monotonic() + 30.0, graph):
        raise RuntimeError('the PeelEpisode goal was not answered')
    handle = future.result()
    if not handle.accepted:
        raise RuntimeError('the planner rejected the PeelEpisode goal (see its log)')
    result_future = handle.get_result_async()
    timed_out = not _spin_until(executor, result_future.done, t_start + args.timeout, graph)
    if timed_out:
        handle.cancel_goal_async()
        if not _spin_until(executor, result_future.done, time.monotonic() + 10.0, graph):
            raise RuntimeError(f'the episode did not end within {args.timeout} s and did '
                               'not stop when canceled')
    # Let the last ground-truth samples arrive.
    _spin_until(executor, lambda: False, time.monotonic() + 0.3, graph)
    episode = result_future.result().result
    goal_length = goal.strap_length
    if timed_out:
        episode.failure_reason = 'timeout'
    wall = time.monotonic() - t_start
    metrics = monitor.metrics()
    metrics['truth_readers'] = monitor.readers(args.truth_topic)
    truth_ok = (metrics['truth_finished'] is not False and not metrics['truth_forbidden'])
    success = bool(episode.success) and (args.no_sim or truth_ok)
    reason = episode.failure_reason or ('' if success else 'forbidden_zone'
                                        if metrics['truth_forbidden'] else 'not_finished')
    out = {
        'success': success, 'reason': reason or 'success',
        'cost': metrics['true_cost'] if metrics['true_cost'] is not None
        else float(episode.total_cost),
        'steps': int(episode.steps), 'wall_s': wall,
        'hinge_rmse_m': metrics['hinge_rmse_m'], 'theta_rmse_deg': metrics['theta_rmse_deg'],
        'max_tension_n': metrics['max_tension_n'],
        'planner_success': bool(episode.success), 'planner_cost': float(episode.total_cost),
        'peeling_steps': int(episode.peeling_steps),
        'non_peeling_steps': int(episode.non_peeling_steps),
        'force_limit_stops': int(episode.force_limit_stops),
        'tension_rises': int(episode.tension_rises),
        'lost_tension_events': int(episode.lost_tension_events),
        'measured_strap_ea_n': monitor.strap_ea,
        'recoveries': int(episode.recoveries),
        'strap_length_m': float(goal_length) if goal_length > 0.0 else None,
        'peeled_length_m': float(episode.peeled_length),
        'true_peeled_m': metrics['true_peeled_m'],
        'rotation_taut_fraction': float(episode.rotation_taut_fraction),
        'method': args.method, 'startup_s': t_start - wall0,
        'sim_integrated_cost': metrics.get('sim_integrated_cost'),
        **{k: metrics[k] for k in ('estimates', 'estimates_finite', 'estimate_angles_wrapped',
                                   'peeled_range_m', 'estimates_with_theta_fit',
                                   'truth_readers')},
    }
    if args.plot:
        _plot(monitor, args.plot)
        out['plot'] = args.plot
    if args.trace:
        out['trace'] = monitor.trace()
    return out


def _progress(args, feedback_msg) -> None:
    if args.quiet:
        return
    fb = feedback_msg.feedback
    print(f'[demo] step {fb.step:3d} {fb.phase:<10s} r = {100 * fb.peeled_length:5.1f} cm  '
          f'E so far = {fb.cost_so_far:6.1f}', flush=True)


def _plot(monitor: Monitor, path: str) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    with monitor.lock:
        truths = list(monitor.truths)
        estimates = list(monitor.estimates)
    fig, ax = plt.subplots(figsize=(6, 5))
    if truths:
        ax.plot([t.hinge_x for t in truths], [t.hinge_y for t in truths], 'r-', lw=2,
                label='true hinge')
    ax.plot([e.hinge_x for e in estimates], [e.hinge_y for e in estimates], 'b.', ms=4,
            label='estimated hinge')
    ax.set_xlabel('x [m] (strap plane)')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal')
    ax.legend()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches='tight')
    plt.close(fig)


def main(argv: Optional[List[str]] = None) -> int:
    """Run the demo; return the exit status (0 on success)."""
    args = parse_args(argv)
    try:
        out = run(args)
    except (RuntimeError, FileNotFoundError) as err:
        print(f'[demo] error: {err}', file=sys.stderr)
        return 1
    print(f"[demo] {'SUCCESS' if out['success'] else 'FAILED'}: reason={out['reason']} "
          f"E={out['cost']:.1f} steps={out['steps']} wall={out['wall_s']:.1f} s "
          f"hinge RMSE={_fmt(out['hinge_rmse_m'], 100, 'cm')} "
          f"theta RMSE={_fmt(out['theta_rmse_deg'], 1, 'deg')} "
          f"max tension={_fmt(out['max_tension_n'], 1, 'N')} "
          f"rotations taut={100 * out['rotation_taut_fraction']:.1f} % "
          f"peeled={_fmt(out['peeled_length_m'], 100, 'cm')} (estimate) "
          f"{_fmt(out['true_peeled_m'], 100, 'cm')} (truth) of "
          f"{_fmt(out['strap_length_m'], 100, 'cm')} "
          f"lost tension={out['lost_tension_events']} (found again {out['recoveries']})",
          flush=True)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=2) + '\n', encoding='utf-8')
    return 0 if out['success'] else 1


def _fmt(value, scale: float, unit: str) -> str:
    return '-' if value is None else f'{scale * value:.2f} {unit}'


if __name__ == '__main__':
    sys.exit(main())
