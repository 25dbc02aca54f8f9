# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The tautness force loop node: serves ExecutePrimitive and commands joint positions.

Subscribes ``/force_torque_sensor_broadcaster/wrench`` and ``/joint_states``
(sensor QoS), publishes ``/forward_position_controller/commands``
(Float64MultiArray in ``joints`` order, as ros2_control's forward command
controller takes them) and ``/velcro/wrench_bias`` (the tare, transient
local), and serves ``/velcro/execute_primitive``.  A timer at
``control_rate`` steps :class:`velcro_controller.force_loop.ForceLoop` with the
newest samples; everything else is message conversion.  With
``tare_service`` set (the UR driver's ``/io_and_status_controller/zero_ftsensor``)
a PRETENSION tares through the driver instead of averaging.
"""

import threading
import time

from geometry_msgs.msg import WrenchStamped
import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import (
    qos_profile_sensor_data, QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy)
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from velcro_controller.force_loop import (
    ForceLoop, ForceLoopConfig, Goal, JointSample, PRETENSION, Result, WrenchSample)
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig
from velcro_estimator.ros_params import declare_config
from velcro_msgs.action import ExecutePrimitive

LATCHED = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
FEEDBACK_PERIOD = 0.1   # s
TARE_TIMEOUT = 5.0      # s: the driver's tare service must answer within this


def goal_from_msg(msg) -> Goal:
    """Return the core goal of an ``ExecutePrimitive`` goal message."""
    p = msg.primitive
    return Goal(type=int(p.type), alpha=float(p.alpha), distance=float(p.distance),
                delta_phi=float(p.delta_phi), hinge=(float(msg.hinge_x), float(msg.hinge_y)),
                max_force=float(msg.max_force))


class ForceLoopNode(Node):
    """Thin adapter around :class:`ForceLoop` (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__('velcro_force_loop')
        self.geometry = declare_config(self, GeometryConfig)
        self.config = declare_config(self, ForceLoopConfig, self._config_changed)
        self.arm = ArmModel(self.geometry)
        self.loop = ForceLoop(self.config, self.arm)
        self.lock = threading.Lock()
        self.wrench = None
        self.joints = None
        self.done = None              # (threading.Event, [Result]) of the running goal
        self.feedback = None
        self.bias_published = False
        self.reported = {}
        control = MutuallyExclusiveCallbackGroup()
        actions = ReentrantCallbackGroup()
        self.command_pub = self.create_publisher(
            Float64MultiArray, '/forward_position_controller/commands', RELIABLE)
        self.bias_pub = self.create_publisher(WrenchStamped, '/velcro/wrench_bias', LATCHED)
        self.create_subscription(WrenchStamped, '/force_torque_sensor_broadcaster/wrench',
                                 self._on_wrench, qos_profile_sensor_data, callback_group=control)
        self.create_subscription(JointState, '/joint_states', self._on_joints,
                                 qos_profile_sensor_data, callback_group=control)
        self.tare_client = (self.create_client(Trigger, self.config.tare_service,
                                               callback_group=actions)
                            if self.config.tare_service else None)
        self.create_timer(1.0 / self.config.control_rate, self._cycle, callback_group=control)
        self.server = ActionServer(
            self, ExecutePrimitive, '/velcro/execute_primitive',
            execute_callback=self._execute, goal_callback=self._accept,
            cancel_callback=lambda _: CancelResponse.ACCEPT, callback_group=actions)
        self.get_logger().info(f'force loop at {self.config.control_rate:.0f} Hz; tare: '
                               f'{self.config.tare_service or "averaging while slack"}')

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _config_changed(self, config: ForceLoopConfig) -> None:
        with self.lock:
            if self.loop.busy:
                raise ValueError('parameters cannot change while a primitive runs')
            self.config = config
            bias = (self.loop.bias_force, self.loop.bias_torque, self.loop.bias_frame,
                    self.loop.bias_ready)
            self.loop = ForceLoop(config, self.arm)
            if bias[3]:
                self.loop.set_bias(*bias[:3])

    # -- inputs and the control cycle ------------------------------------------------------
    def _on_wrench(self, msg: WrenchStamped) -> None:
        f, t = msg.wrench.force, msg.wrench.torque
        self.wrench = WrenchSample(self._now(), msg.header.frame_id, (f.x, f.y, f.z),
                                   (t.x, t.y, t.z))

    def _on_joints(self, msg: JointState) -> None:
        self.joints = JointSample(self._now(), list(msg.name), list(msg.position))

    def _cycle(self) -> None:
        wrench, self.wrench = self.wrench, None
        joints, self.joints = self.joints, None
        with self.lock:
            out = self.loop.cycle(self._now(), wrench, joints)
            busy = self.loop.busy
            dropped = dict(self.loop.dropped)
            bias_ready = self.loop.bias_ready
        if out.q_command is not None and (busy or out.result is not None):
            self.command_pub.publish(Float64MultiArray(data=[float(v) for v in out.q_command]))
        if out.feedback is not None:
            self.feedback = out.feedback
        if bias_ready and not self.bias_published:
            self._publish_bias()
        if out.result is not None and self.done is not None:
            event, box = self.done
            box.append(out.result)
            event.set()
        if dropped != self.reported:
            self.get_logger().warn(f'dropped invalid samples so far: {dropped}')
            self.reported = dropped

    def _publish_bias(self) -> None:
        msg = WrenchStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.loop.bias_frame or self.geometry.tool_frame
        f, t = self.loop.bias_force, self.loop.bias_torque
        msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in f)
        msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = (float(v) for v in t)
        self.bias_pub.publish(msg)
        self.bias_published = True

    # -- the action server -----------------------------------------------------------------
    def _accept(self, msg) -> GoalResponse:
        why = goal_from_msg(msg).validate()
        if why is None and (self.loop.busy or self.done is not None):
            why = 'busy'
        if why is not None:
            self.get_logger().error(f'ExecutePrimitive goal rejected: {why}')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _tare_with_driver(self) -> bool:
        if not self.tare_client.wait_for_service(timeout_sec=TARE_TIMEOUT):
            return False
        event = threading.Event()
        future = self.tare_client.call_async(Trigger.Request())
        future.add_done_callback(lambda _: event.set())
        return event.wait(TARE_TIMEOUT) and bool(future.result().success)

    def _execute(self, goal_handle) -> ExecutePrimitive.Result:
        goal = goal_from_msg(goal_handle.request)
        event, box = threading.Event(), []
        self.done = (event, box)
        try:
            tare = goal.type == PRETENSION and self.tare_client is None
            if goal.type == PRETENSION and self.tare_client is not None:
                if not self._tare_with_driver():
                    return self._finish(goal_handle, Result(False, 'tare_failed'))
                with self.lock:
                    self.loop.set_bias((0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                       self.geometry.tool_frame)
                self.bias_published = False
            if goal.type == PRETENSION:
                self.bias_published = False
            with self.lock:
                early = self.loop.start(goal, self._now(), tare=tare)
            if early is not None:
                return self._finish(goal_handle, early)
            last_feedback = 0.0
            while not event.wait(0.01):
                if goal_handle.is_cancel_requested:
                    with self.lock:
                        result = self.loop.cancel()
                    return self._finish(goal_handle, result or Result(False, 'canceled'))
                if time.monotonic() - last_feedback > FEEDBACK_PERIOD and self.feedback:
                    last_feedback = time.monotonic()
                    self._send_feedback(goal_handle)
            return self._finish(goal_handle, box[0])
        finally:
            self.done = None

    def _send_feedback(self, goal_handle) -> None:
        fb = self.feedback
        msg = ExecutePrimitive.Feedback()
        msg.tip.header.frame_id = self.geometry.plane_frame
        msg.tip.header.stamp = self.get_clock().now().to_msg()
        msg.tip.point.x, msg.tip.point.y = float(fb.tip[0]), float(fb.tip[1])
        msg.tension, msg.progress = float(fb.tension), float(fb.progress)
        goal_handle.publish_feedback(msg)

    def _finish(self, goal_handle, result: Result) -> ExecutePrimitive.Result:
        msg = ExecutePrimitive.Result()
        msg.success, msg.reason, msg.detached = result.success, result.reason, result.detached
        stamp = self.get_clock().now().to_msg()
        for header in (msg.tip.header, msg.wrench.header):
            header.stamp, header.frame_id = stamp, self.geometry.plane_frame
        msg.tip.point.x, msg.tip.point.y = float(result.tip[0]), float(result.tip[1])
        force, torque = msg.wrench.wrench.force, msg.wrench.wrench.torque
        force.x, force.y, force.z = (float(v) for v in result.force)
        torque.x, torque.y, torque.z = (float(v) for v in result.torque)
        msg.beta, msg.tension, msg.taut = float(result.beta), float(result.tension), result.taut
        msg.max_tension = float(result.max_tension)
        msg.taut_fraction = float(result.taut_fraction)
        if result.reason == 'canceled':
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
            self.get_logger().warn(f'primitive ended: {result.reason}')
        return msg


def main(args=None) -> None:
    """Run the force loop node."""
    rclpy.init(args=args)
    node = None
    try:
        node = ForceLoopNode()
        executor = MultiThreadedExecutor(num_threads=3)
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
