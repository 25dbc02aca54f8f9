# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
A minimal arm-and-strap publisher, independent of velcro_sim (a sim-swap stand-in).

Run as a separate process by ``test_graph.py``: it speaks the UR driver's
topics -- follows ``/forward_position_controller/commands`` within joint
velocity limits, publishes ``/joint_states`` and a ``tool0`` wrench at 250 Hz
-- for a straight strap of length ``--length`` along the x axis of its strap
plane (the geometry parameter file given with ``--params``).  Its physics is
written here on purpose: an elastic strap (tension EA * stretch / r) that
peels where the tension reaches G*w / (1 + cos psi), with 0.1 N force noise.
It runs until interrupted and prints one line when the strap comes off.
"""

import argparse
import math
import sys
import time

from geometry_msgs.msg import WrenchStamped
import numpy as np
import rclpy
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from velcro_controller.ik import seed_configuration
from velcro_estimator import params
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig

RATE = 250.0
EA = 300.0          # N: axial stiffness (the params file's velcro_force_loop.strap_ea wins)
PEEL = 3.0          # N: peel force at psi = 90 deg
NOISE = 0.1         # N per axis


class FlatStrap:
    """A straight strap on y = 0 from x = 0 to ``length``; hinge at x = s (peeled length)."""

    def __init__(self, length: float, peeled: float) -> None:
        self.length, self.s, self.off = length, peeled, False

    def tension(self, tip, s=None) -> float:
        s = self.s if s is None else s
        return EA * max(0.0, math.hypot(tip[0] - s, tip[1]) - s) / s

    def peel_force(self, tip, s=None) -> float:
        s = self.s if s is None else s
        psi = math.atan2(tip[1], tip[0] - s)          # phi - theta with theta = 0
        return PEEL / max(1.0 + math.cos(psi), 1e-3)

    def update(self, tip) -> np.ndarray:
        """Advance the hinge for the tip; return the force on the tip (2,)."""
        if self.off:
            return np.zeros(2)
        if self.tension(tip) > self.peel_force(tip):
            low, high = self.s, self.length
            if self.tension(tip, high) > self.peel_force(tip, high):
                self.off, self.s = True, self.length
                return np.zeros(2)
            for _ in range(50):
                mid = 0.5 * (low + high)
                if self.tension(tip, mid) > self.peel_force(tip, mid):
                    low = mid
                else:
                    high = mid
            self.s = high
        direction = np.array([self.s - tip[0], -tip[1]])
        return self.tension(tip) * direction / max(np.linalg.norm(direction), 1e-12)


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument('--params', required=True)
    parser.add_argument('--length', type=float, default=0.3)
    parser.add_argument('--slack', type=float, default=0.003)
    args = parser.parse_args()
    geometry = params.load(GeometryConfig, args.params, ['fake_arm'])
    global EA
    EA = float(params.read_params_file(args.params, ['velcro_force_loop']).get('strap_ea', EA))
    arm = ArmModel(geometry)
    r0 = geometry.initial_peeled
    strap = FlatStrap(args.length, r0)
    q = seed_configuration(arm, (r0, r0 - args.slack))
    target = q.copy()
    limit = 0.5 * arm.velocity_limit
    rng = np.random.default_rng(11)

    rclpy.init()
    node = rclpy.create_node('fake_arm')
    reliable = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
    joints_pub = node.create_publisher(JointState, '/joint_states', reliable)
    wrench_pub = node.create_publisher(WrenchStamped, '/force_torque_sensor_broadcaster/wrench',
                                       reliable)

    def on_command(msg: Float64MultiArray) -> None:
        values = np.asarray(msg.data, dtype=float)
        if values.shape == target.shape and np.all(np.isfinite(values)):
            target[:] = values

    node.create_subscription(Float64MultiArray, '/forward_position_controller/commands',
                             on_command, reliable)
    period = 1.0 / RATE
    reported = False
    try:
        while rclpy.ok():
            t0 = time.monotonic()
            rclpy.spin_once(node, timeout_sec=0.0)
            q += np.clip(target - q, -limit * period, limit * period)
            tip = arm.tip_plane(q)
            force_plane = strap.update(tip)
            rotation, _ = arm.frame_pose(q)
            force_tool = rotation.T @ arm.plane.vector_to_base(force_plane) * geometry.force_sign
            force_tool = force_tool + NOISE * rng.standard_normal(3)
            stamp = node.get_clock().now().to_msg()
            js = JointState(name=list(geometry.joints), position=[float(v) for v in q])
            js.header.stamp = stamp
            joints_pub.publish(js)
            wrench = WrenchStamped()
            wrench.header.stamp, wrench.header.frame_id = stamp, 'tool0'
            wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = (
                float(v) for v in force_tool)
            wrench_pub.publish(wrench)
            if strap.off and not reported:
                reported = True
                print(f'strap off at s = {strap.s:.3f} m', flush=True)
            time.sleep(max(0.0, period - (time.monotonic() - t0)))
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
