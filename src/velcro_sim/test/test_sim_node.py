# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The sim node over real DDS: ``sim_node`` runs as a subprocess (ROS_DOMAIN_ID 72).

Joint states and wrenches arrive at about ``rate`` (judged from their header
stamps), a joint command moves the arm within the velocity limits, and bad
commands (NaN, wrong length) are ignored. Integration test (``./velcro test``).
"""

import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytestmark = pytest.mark.integration

DOMAIN = '72'
WRIST_3 = 5


def _executable():
    prefix = Path(__file__).resolve().parents[3] / 'install' / 'velcro_sim'
    candidate = prefix / 'lib' / 'velcro_sim' / 'sim_node'
    if candidate.is_file():
        return [sys.executable, str(candidate)]
    found = shutil.which('sim_node')
    if found is None:
        pytest.skip('sim_node is not installed (./velcro setup)')
    return [sys.executable, found]


@pytest.fixture(scope='module')
def start_q():
    from sim_helpers import dls_ik
    from velcro_estimator.arm_kinematics import ArmModel
    from velcro_estimator.geometry import GeometryConfig
    from velcro_sim.elastic_strap import ElasticStrap
    from velcro_sim.sim_world import select_scenario, SimNodeConfig
    arm = ArmModel(GeometryConfig())
    scenario = select_scenario(SimNodeConfig())
    tip = ElasticStrap(scenario, None, np.random.default_rng(0)).tip
    return dls_ik(arm, tip), 0.5 * arm.velocity_limit


@pytest.fixture(scope='module')
def sim(start_q):
    os.environ['ROS_DOMAIN_ID'] = DOMAIN
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    q0 = '[' + ','.join(repr(float(v)) for v in start_q[0]) + ']'
    proc = subprocess.Popen(
        _executable() + ['--ros-args', '-p', 'use_initial_joints:=true',
                         '-p', f'initial_joints:={q0}'],
        env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    yield proc
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    output = proc.stdout.read().decode(errors='replace')
    print(output)


class Probe:
    """A test node recording joint states and wrenches."""

    def __init__(self):
        import rclpy
        from geometry_msgs.msg import WrenchStamped
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        rclpy.init()
        self.node = rclpy.create_node('sim_node_test_probe')
        self.joints, self.wrenches = [], []
        self.node.create_subscription(JointState, '/joint_states', self.joints.append,
                                      qos_profile_sensor_data)
        self.node.create_subscription(WrenchStamped, '/force_torque_sensor_broadcaster/wrench',
                                      self.wrenches.append, qos_profile_sensor_data)
        self.commands = self.node.create_publisher(
            Float64MultiArray, '/forward_position_controller/commands', 10)

    def spin_until(self, done, timeout):
        import rclpy
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.01)
        return done()

    def command(self, values):
        from std_msgs.msg import Float64MultiArray
        assert self.spin_until(lambda: self.commands.get_subscription_count() > 0, 30.0)
        self.commands.publish(Float64MultiArray(data=[float(v) for v in values]))

    def close(self):
        import rclpy
        self.node.destroy_node()
        rclpy.shutdown()


@pytest.fixture(scope='module')
def probe(sim):
    probe = Probe()
    assert probe.spin_until(lambda: len(probe.joints) > 0, 60.0), 'no joint states'
    yield probe
    probe.close()


def _stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def test_joint_states_and_wrench_arrive_at_about_the_rate(probe, start_q):
    from velcro_estimator.geometry import UR_JOINTS
    first_j, first_w = len(probe.joints), len(probe.wrenches)
    assert probe.spin_until(lambda: len(probe.joints) >= first_j + 1000, 30.0)
    joints = probe.joints[first_j:]
    wrenches = probe.wrenches[first_w:]
    assert len(wrenches) > 900
    for msgs in (joints, wrenches):
        stamps = np.array([_stamp(m) for m in msgs])
        rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
        print(f'\nrate {rate:.1f} Hz over {len(stamps)} messages')
        # About 500 Hz: a shared 2-core machine may lose some timer ticks.
        assert 300.0 < rate < 550.0
    assert list(joints[-1].name) == list(UR_JOINTS)
    np.testing.assert_allclose(joints[-1].position, start_q[0], atol=1e-6)
    assert wrenches[-1].header.frame_id == 'tool0'
    forces = np.array([[w.wrench.force.x, w.wrench.force.y, w.wrench.force.z]
                       for w in wrenches])
    # Slack at the start: the bias [0.3, -0.2, 0.4] N plus 0.2 N noise (mean to 0.03 N).
    np.testing.assert_allclose(forces.mean(axis=0), [0.3, -0.2, 0.4], atol=0.03)


def test_command_moves_within_velocity_limits_and_bad_commands_are_ignored(probe, start_q):
    q0, limit = start_q
    target = q0.copy()
    target[WRIST_3] += 0.5                        # rotates the tool about the tip: no pull
    start = len(probe.joints)
    probe.command(target)
    assert probe.spin_until(
        lambda: abs(probe.joints[-1].position[WRIST_3] - target[WRIST_3]) < 1e-6, 30.0)
    msgs = probe.joints[start:]
    positions = np.array([m.position for m in msgs])
    velocities = np.array([m.velocity for m in msgs])
    assert np.all(np.abs(velocities) <= limit * (1 + 1e-9))
    assert np.abs(velocities[:, WRIST_3]).max() == pytest.approx(limit[WRIST_3], rel=1e-9)
    # The best-effort probe (queue of 5) drops messages when it falls behind, so a step between
    # two received messages can span several ticks.  The ticks after the earlier stamp
    # integrate at most the stamps' interval plus one max_dt (10 ms, the first of them).
    steps = np.abs(np.diff(positions, axis=0))
    intervals = np.diff([_stamp(m) for m in msgs])
    assert np.all(steps <= limit * (intervals[:, None] + 0.01) * (1 + 1e-9))
    # The move took at least 0.5 rad / 1.6 rad/s of sim time (in stamps: wall time).
    moving = np.flatnonzero(np.abs(positions[:, WRIST_3] - q0[WRIST_3]) > 1e-9)
    assert _stamp(msgs[-1]) - _stamp(msgs[moving[0]]) >= 0.5 / limit[WRIST_3] * 0.99
    for bad in ([math.nan] * 6, list(q0[:5]), list(q0) + [0.0]):
        probe.command(bad)
    count = len(probe.joints)
    assert probe.spin_until(lambda: len(probe.joints) >= count + 250, 30.0)
    np.testing.assert_allclose(probe.joints[-1].position, target, atol=1e-6)
