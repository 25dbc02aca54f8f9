# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The node graph's benchmarks (part of ``./velcro bench``): figures printed, never asserted.

* ``control_cycle_ms``: the force loop core's cycle compute (wrench and joint
  state in -> joint command out) over thousands of cycles of real primitives
  against the simulator's world (``velcro_sim.sim_world``) in this process;
* ``period_ms``: the force loop *node*'s command period at 500 Hz, measured
  from the commands' arrival here (median, p99, std: the jitter);
* ``wrench_to_command_ms``: across processes over DDS, the age of the newest
  wrench this process had published when each command arrived (this process
  plays the arm at 500 Hz, the force loop node runs a rotation);
* ``node_rss_mb``: peak RSS (VmHWM) of each of the four nodes after a short
  episode through the whole graph;
* ``demo``: one default flat demo episode (success, wall time, E), with the
  tip speed limits it ran at.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Dict, List, Optional

from geometry_msgs.msg import WrenchStamped
import numpy as np
import rclpy
from rclpy.action import ActionClient
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from velcro_controller.force_loop import (
    ForceLoop, ForceLoopConfig, Goal, JointSample, NON_PEELING, PEELING, PRETENSION,
    WrenchSample)
from velcro_estimator import params
from velcro_estimator.geometry import GeometryConfig
from velcro_eval.graph import config_dir, Graph
from velcro_msgs.action import ExecutePrimitive, PeelEpisode
from velcro_sim.sim_world import select_scenario, SimNodeConfig, SimWorld

RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)


def _stats(values_ms) -> Dict[str, float]:
    arr = np.asarray(values_ms, dtype=float)
    return {'median': float(np.median(arr)), 'p99': float(np.percentile(arr, 99)),
            'mean': float(np.mean(arr)), 'std': float(np.std(arr)), 'max': float(arr.max()),
            'samples': int(arr.size)}


def _configs():
    folder = config_dir()
    geometry = params.load(GeometryConfig, str(folder / 'geometry.yaml'), [])
    loop = params.load(ForceLoopConfig, str(folder / 'force_loop.yaml'), ['velcro_force_loop'])
    sim = params.load(SimNodeConfig, str(folder / 'sim.yaml'), ['velcro_sim'])
    return geometry, loop, sim


def control_cycle_ms() -> Dict[str, float]:
    """Time ForceLoop.cycle over a pretension, peels and rotations against the sim world."""
    geometry, config, sim_config = _configs()
    world = SimWorld(sim_config, geometry, select_scenario(sim_config))
    loop = ForceLoop(config, world.arm_model)
    dt = config.dt
    samples: List[float] = []
    now = 0.0

    def run(goal: Goal) -> None:
        nonlocal now
        started = False
        for _ in range(20000):
            now += dt
            tick = world.tick(dt)
            wrench = WrenchSample(now, geometry.tool_frame, tick.force, tick.torque)
            joints = JointSample(now, geometry.joints, tick.q)
            t0 = time.perf_counter()
            out = loop.cycle(now, wrench, joints)
            if started:
                samples.append(time.perf_counter() - t0)
            if out.q_command is not None:
                world.arm.command(out.q_command)
            if not started:
                if loop.start(goal, now) is not None:
                    return
                started = True
            elif out.result is not None:
                return

    run(Goal(PRETENSION, alpha=math.pi / 2))
    for _ in range(3):
        run(Goal(PEELING, alpha=math.radians(45.0), distance=0.01))
        hinge = tuple(float(v) for v in world.strap.hinge)
        run(Goal(NON_PEELING, delta_phi=math.radians(-30.0), hinge=hinge))
    return _stats(np.asarray(samples) * 1e3)


def _env(offset: int) -> dict:
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str((int(env.get('ROS_DOMAIN_ID', '0') or 0) + 40 + offset) % 90 + 10)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


def latency_and_period(seconds: float = 6.0) -> Dict[str, Dict[str, float]]:
    """Play the arm here at 500 Hz; measure command period and wrench -> command age."""
    env = _env(0)
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    geometry, config, sim_config = _configs()
    world = SimWorld(sim_config, geometry, select_scenario(sim_config))
    log_dir = Path(tempfile.mkdtemp(prefix='velcro-bench-'))
    with Graph(log_dir, env=env) as graph:
        graph.start('force_loop')
        rclpy.init()
        node = rclpy.create_node('velcro_bench_arm')
        try:
            return _play_arm(node, world, geometry, graph, seconds)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()


def _play_arm(node, world: SimWorld, geometry: GeometryConfig, graph: Graph,
              seconds: float) -> Dict[str, Dict[str, float]]:
    joints_pub = node.create_publisher(JointState, '/joint_states', RELIABLE)
    wrench_pub = node.create_publisher(WrenchStamped, '/force_torque_sensor_broadcaster/wrench',
                                       RELIABLE)
    published: List[float] = []
    arrivals: List[float] = []
    ages: List[float] = []

    def on_command(msg) -> None:
        t = time.monotonic()
        arrivals.append(t)
        if published:
            ages.append(t - published[-1])
        world.arm.command(np.asarray(msg.data, dtype=float))

    node.create_subscription(Float64MultiArray, '/forward_position_controller/commands',
                             on_command, RELIABLE)
    client = ActionClient(node, ExecutePrimitive, '/velcro/execute_primitive')
    period = 0.002
    pending = None
    goals = [(PRETENSION, 0.0), (NON_PEELING, math.radians(-30.0)),
             (NON_PEELING, math.radians(30.0))] * 4
    end = time.monotonic() + 60.0
    measuring = None
    next_tick = time.monotonic()
    while time.monotonic() < end:
        now = time.monotonic()
        if now >= next_tick:
            next_tick += period
            tick = world.tick(period)
            stamp = node.get_clock().now().to_msg()
            js = JointState(name=list(geometry.joints), position=[float(v) for v in tick.q])
            js.header.stamp = stamp
            w = WrenchStamped()
            w.header.stamp, w.header.frame_id = stamp, geometry.tool_frame
            w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in tick.force)
            joints_pub.publish(js)
            wrench_pub.publish(w)
            published.append(time.monotonic())
        rclpy.spin_once(node, timeout_sec=0.0)
        if pending is None and goals and client.server_is_ready():
            kind, dphi = goals.pop(0)
            goal = ExecutePrimitive.Goal()
            goal.primitive.type = kind
            goal.primitive.alpha = math.pi / 2
            goal.primitive.delta_phi = dphi
            goal.hinge_x, goal.hinge_y = (float(v) for v in world.strap.hinge)
            pending = ('goal', client.send_goal_async(goal))
            if kind == NON_PEELING and measuring is None:
                measuring = (len(arrivals), len(ages), time.monotonic())
        elif pending is not None and pending[1].done():
            if pending[0] == 'goal' and pending[1].result().accepted:
                pending = ('result', pending[1].result().get_result_async())
            else:
                pending = None
        if measuring is not None and time.monotonic() - measuring[2] > seconds:
            break
        graph.check()
    if measuring is None:
        raise RuntimeError('the force loop never started a rotation')
    gaps = np.diff(np.asarray(arrivals[measuring[0]:])) * 1e3
    return {'period_ms': _stats(gaps), 'wrench_to_command_ms':
            _stats(np.asarray(ages[measuring[1]:]) * 1e3)}


def node_rss_mb(max_steps: int = 20) -> Dict[str, float]:
    """Run a short episode through the four nodes; return each node's peak RSS (VmHWM)."""
    env = _env(1)
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    log_dir = Path(tempfile.mkdtemp(prefix='velcro-bench-'))
    with Graph(log_dir, env=env) as graph:
        for key in ('sim', 'force_loop', 'estimator', 'planner'):
            graph.start(key)
        rclpy.init()
        node = rclpy.create_node('velcro_bench_client')
        try:
            client = ActionClient(node, PeelEpisode, '/velcro/peel_episode')
            deadline = time.monotonic() + 60.0
            while not client.server_is_ready() and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
                graph.check()
            time.sleep(1.0)
            future = client.send_goal_async(PeelEpisode.Goal(max_steps=max_steps))
            rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
            result = future.result().get_result_async()
            rclpy.spin_until_future_complete(node, result, timeout_sec=180.0)
            return {key: _vm_hwm_mb(p.pid) for key, p in graph.processes.items()}
        finally:
            node.destroy_node()
            rclpy.try_shutdown()


def _vm_hwm_mb(pid: int) -> Optional[float]:
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmHWM:'):
                return float(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def demo_episode() -> Dict[str, object]:
    """Run ``velcro_eval.demo_node`` on the default flat scenario; return its JSON."""
    import json

    out = Path(tempfile.mkdtemp(prefix='velcro-bench-')) / 'demo.json'
    subprocess.run([sys.executable, '-m', 'velcro_eval.demo_node', '--quiet', '--json',
                    str(out)], env=_env(2), capture_output=True, text=True, timeout=600)
    doc = json.loads(out.read_text()) if out.exists() else {'success': False}
    _, config, _ = _configs()
    doc['tip_speed_limits'] = {'velocity_m_s': config.path_velocity,
                               'acceleration_m_s2': config.path_acceleration,
                               'jerk_m_s3': config.path_jerk,
                               'rotation_rad_s': config.rotation_rate}
    return doc


def run_graph_bench(demo: bool = True) -> dict:
    """Run every graph measurement; return the JSON-ready figures."""
    out = {'control_cycle_ms': control_cycle_ms()}
    out.update(latency_and_period())
    out['node_rss_mb'] = node_rss_mb()
    if demo:
        out['demo'] = demo_episode()
    return out


def format_graph_bench(doc: dict) -> str:
    """Return the printed summary."""
    c, p, w = doc['control_cycle_ms'], doc['period_ms'], doc['wrench_to_command_ms']
    lines = [f'force-loop cycle compute: median {c["median"]:.3f} ms, p99 {c["p99"]:.3f} ms '
             f'({c["samples"]} cycles; target median <= 0.5, p99 <= 2)',
             f'force-loop node command period (500 Hz = 2 ms): median {p["median"]:.3f} ms, '
             f'p99 {p["p99"]:.3f} ms, std (jitter) {p["std"]:.3f} ms',
             f'wrench -> command across processes: median {w["median"]:.3f} ms, p99 '
             f'{w["p99"]:.3f} ms (target median <= 2)',
             'node peak RSS: ' + ', '.join(
                 f'{k} {v:.0f} MB' for k, v in doc['node_rss_mb'].items() if v is not None)
             + ' (goal <= 250 MB each)']
    demo = doc.get('demo')
    if demo:
        lines.append(f'demo (flat, seed 0): success {demo.get("success")}, wall '
                     f'{demo.get("wall_s", float("nan")):.1f} s, E {demo.get("cost", 0.0):.1f}, '
                     f'steps {demo.get("steps")} at tip speed <= '
                     f'{demo["tip_speed_limits"]["velocity_m_s"]} m/s')
    return '\n'.join(lines)
