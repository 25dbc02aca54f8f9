# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
ROS 2 node ``velcro_sim``: the simulated arm, strap and F/T sensor (a thin adapter).

Parameters: ``SimNodeConfig`` (``config/sim.yaml``) and ``GeometryConfig``
(``/**``). A wall-clock timer at ``rate`` calls ``SimWorld.tick`` with the
measured elapsed time, bounded by ``max_dt``, and publishes
``/joint_states`` and ``/force_torque_sensor_broadcaster/wrench`` (frame
``tool_frame``) every tick, ``/velcro/strap_state`` (ground truth) at
``state_rate`` and ``/velcro/markers`` (in ``base_frame``) at
``marker_rate``. It subscribes ``/forward_position_controller/commands``
(joint order = ``joints``); bad commands are ignored, logged and counted.
The compute time of every tick is measured and logged every 10 s.
"""

from __future__ import annotations

import time
from typing import List

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
from geometry_msgs.msg import Point, WrenchStamped
import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from velcro_estimator.geometry import GeometryConfig
from velcro_estimator.ros_params import declare_config
from velcro_estimator.run_node import run_node
from velcro_msgs.msg import StrapState
from velcro_sim.sim_world import select_scenario, SimNodeConfig, SimWorld
from visualization_msgs.msg import Marker, MarkerArray

STATS_PERIOD = 10.0     # s between tick-time log lines


class SimNode(Node):
    """The ``velcro_sim`` node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__('velcro_sim')
        self.config = declare_config(self, SimNodeConfig)
        self.geometry = declare_config(self, GeometryConfig)
        try:
            share = get_package_share_directory('velcro_sim')
        except PackageNotFoundError:
            share = None
        scenario = select_scenario(self.config, share)
        self.world = SimWorld(self.config, self.geometry, scenario)
        if abs(scenario.initial_peeled - self.geometry.initial_peeled) > 1e-9:
            self.get_logger().warning(
                f'scenario initial_peeled {scenario.initial_peeled} m differs from the '
                f'geometry prior initial_peeled {self.geometry.initial_peeled} m')
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.joint_pub = self.create_publisher(JointState, '/joint_states', reliable)
        self.wrench_pub = self.create_publisher(
            WrenchStamped, '/force_torque_sensor_broadcaster/wrench', reliable)
        self.state_pub = self.create_publisher(StrapState, '/velcro/strap_state', reliable)
        self.marker_pub = self.create_publisher(MarkerArray, '/velcro/markers', reliable)
        # The arm tracks the newest target (positions, not increments): no queue.
        newest = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.create_subscription(Float64MultiArray, '/forward_position_controller/commands',
                                 self._on_command, newest)
        self.period = 1.0 / self.config.rate
        self._state_every = max(1, round(self.config.rate / self.config.state_rate))
        self._marker_every = max(1, round(self.config.rate / self.config.marker_rate))
        self._surface = self.world.surface_points()
        self._last = time.monotonic()
        self._compute: List[float] = []
        self._stats_at = self._last + STATS_PERIOD
        self._last_tick = None
        self.timer = self.create_timer(self.period, self._on_timer)
        self.get_logger().info(
            f'scenario {scenario.name!r} ({scenario.description}), strength '
            f'{self.world.strap.strength:.3f}, {self.config.rate:g} Hz')

    # --- callbacks -------------------------------------------------------------------------

    def _on_command(self, msg: Float64MultiArray) -> None:
        reason = self.world.arm.command(list(msg.data))
        if reason is not None:
            self.get_logger().warning(
                f'ignored joint command ({self.world.arm.rejected} so far): {reason}',
                throttle_duration_sec=1.0)

    def _on_timer(self) -> None:
        start = time.monotonic()
        dt = min(max(start - self._last, 1e-6), self.config.max_dt)
        self._last = start
        out = self.world.tick(dt)
        stamp = self.get_clock().now().to_msg()
        self._publish_joints(out, stamp)
        self._publish_wrench(out, stamp)
        ticks = self.world.ticks
        if ticks % self._state_every == 0 or ticks == 1:
            self._publish_state(out, stamp)
        if ticks % self._marker_every == 0 or ticks == 1:
            self._publish_markers(stamp)
        end = time.monotonic()
        self._compute.append(end - start)
        if end >= self._stats_at:
            values = np.asarray(self._compute) * 1e3
            self.get_logger().info(
                f'tick compute over {values.size} ticks: median {np.median(values):.3f} ms, '
                f'p99 {np.percentile(values, 99):.3f} ms, max {values.max():.3f} ms; '
                f'rejected commands {self.world.arm.rejected}')
            self._compute.clear()
            self._stats_at = end + STATS_PERIOD

    # --- messages --------------------------------------------------------------------------

    def _publish_joints(self, out, stamp) -> None:
        msg = JointState()
        msg.header.stamp = stamp
        msg.header.frame_id = self.geometry.base_frame
        msg.name = list(self.geometry.joints)
        msg.position = out.q.tolist()
        msg.velocity = out.qd.tolist()
        self.joint_pub.publish(msg)

    def _publish_wrench(self, out, stamp) -> None:
        msg = WrenchStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self.geometry.tool_frame
        msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = out.force.tolist()
        msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = out.torque.tolist()
        self.wrench_pub.publish(msg)

    def _publish_state(self, out, stamp) -> None:
        strap = self.world.strap
        hx, hy, theta, phi, r = strap.true_state().tolist()
        msg = StrapState()
        msg.header.stamp = stamp
        msg.header.frame_id = 'strap_plane'
        msg.hinge_x, msg.hinge_y, msg.theta, msg.phi, msg.peeled_length = hx, hy, theta, phi, r
        msg.strap_length = strap.strap_length
        msg.tip_x, msg.tip_y = (float(v) for v in strap.tip)
        msg.tension = out.strap.tension
        msg.peel_force = out.strap.peel_force
        msg.taut = out.strap.taut
        msg.finished = out.strap.finished
        msg.forbidden = strap.forbidden
        msg.cost = strap.cost
        self.state_pub.publish(msg)

    def _line(self, marker_id: int, ns: str, points: np.ndarray, rgb, stamp) -> Marker:
        marker = Marker()
        marker.header.frame_id = self.geometry.base_frame
        marker.header.stamp = stamp
        marker.ns, marker.id = ns, marker_id
        marker.type, marker.action = Marker.LINE_STRIP, Marker.ADD
        marker.scale.x = 0.004
        marker.color.r, marker.color.g, marker.color.b = rgb
        marker.color.a = 1.0
        marker.pose.orientation.w = 1.0
        marker.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points]
        return marker

    def _publish_markers(self, stamp) -> None:
        world = self.world
        markers = [
            self._line(0, 'surface', self._surface, (0.5, 0.5, 0.5), stamp),
            self._line(1, 'attached', world.attached_points(), (0.1, 0.4, 0.9), stamp),
            self._line(2, 'peeled', world.peeled_points(), (0.9, 0.5, 0.1), stamp),
        ]
        hinge = Marker()
        hinge.header.frame_id = self.geometry.base_frame
        hinge.header.stamp = stamp
        hinge.ns, hinge.id = 'hinge', 3
        hinge.type, hinge.action = Marker.SPHERE, Marker.ADD
        hinge.scale.x = hinge.scale.y = hinge.scale.z = 0.012
        hinge.color.r, hinge.color.a = 1.0, 1.0
        x, y, z = world.peeled_points()[0].tolist()
        hinge.pose.position = Point(x=x, y=y, z=z)
        hinge.pose.orientation.w = 1.0
        markers.append(hinge)
        self.marker_pub.publish(MarkerArray(markers=markers))


def main(args=None) -> None:
    """Run the ``velcro_sim`` node."""
    run_node(SimNode, args)


if __name__ == '__main__':
    main()
