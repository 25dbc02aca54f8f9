# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The tautness force loop node: serves ExecutePrimitive and commands joint positions.

Subscribes ``/force_torque_sensor_broadcaster/wrench`` and ``/joint_states``
(best effort, the newest sample only), publishes ``/forward_position_controller/commands``
(Float64MultiArray in ``joints`` order, as ros2_control's forward command
controller takes them), ``/velcro/wrench_bias`` (the tare, transient
local) and ``/velcro/strap_stiffness`` (std_msgs/Float64, transient local: the
strap's EA [N] once the loop has measured it, after each primitive that changed
it), and serves ``/velcro/execute_primitive``.  A timer at
``control_rate`` steps :class:`velcro_controller.force_loop.ForceLoop` with the
newest samples (and warns when the cycles come late: an overloaded CPU);
everything else is message conversion.  With
``tare_service`` set (the UR driver's ``/io_and_status_controller/zero_ftsensor``)
a PRETENSION tares through the driver instead of averaging.
"""

from typing import Optional

from geometry_msgs.msg import WrenchStamped
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger
from velcro_controller.force_loop import (
    ForceLoop, ForceLoopConfig, Goal, JointSample, PRETENSION, Result, WrenchSample)
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig
from velcro_estimator.ros_params import declare_config
from velcro_estimator.run_node import run_node
from velcro_msgs.action import ExecutePrimitive

STARVED = 0.9          # warn when a primitive's cycles come below this share of control_rate
LATCHED = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
# The cycle reads the newest sample only: a queue would cost a late loop a callback per
# stale sample just when it has the least time (best effort: reliable publishers match).
NEWEST = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.BEST_EFFORT)
FEEDBACK_PERIOD = 0.1   # s
INPUT_WAIT = 5.0        # s: a first goal waits this long for the arm's first samples


def goal_from_msg(msg) -> Goal:
    """Return the core goal of an ``ExecutePrimitive`` goal message."""
    p = msg.primitive
    return Goal(type=int(p.type), alpha=float(p.alpha), distance=float(p.distance),
                delta_phi=float(p.delta_phi), hinge=(float(msg.hinge_x), float(msg.hinge_y)),
                max_force=float(msg.max_force))


class ForceLoopNode(Node):
    """
    Thin adapter around :class:`ForceLoop` (see the module docstring).

    Everything runs in one thread (a single-threaded executor): the control
    timer, the inputs and the action server, whose execute callback is a
    coroutine awaiting the result the timer produces.
    """

    def __init__(self) -> None:
        super().__init__('velcro_force_loop')
        self.geometry = declare_config(self, GeometryConfig)
        self.config = declare_config(self, ForceLoopConfig, self._config_changed)
        self.arm = ArmModel(self.geometry)
        self.loop = ForceLoop(self.config, self.arm)
        self.reported = dict(self.loop.dropped)
        self.wrench = None
        self.joints = None
        self.active = None            # (goal_handle, Future of the Result) while running
        self._started = 0.0           # when the running goal arrived [s]
        self._busy_since = None       # the running primitive's first cycle [s]
        self._busy_cycles = 0
        self._busy_until = 0.0
        self.feedback_time = 0.0
        self.bias_published = False
        self.logged_noise = 0.0
        self.command_pub = self.create_publisher(
            Float64MultiArray, '/forward_position_controller/commands', RELIABLE)
        self.bias_pub = self.create_publisher(WrenchStamped, '/velcro/wrench_bias', LATCHED)
        self.stiffness_pub = self.create_publisher(Float64, '/velcro/strap_stiffness', LATCHED)
        self.published_ea = None
        self.create_subscription(WrenchStamped, '/force_torque_sensor_broadcaster/wrench',
                                 self._on_wrench, NEWEST)
        self.create_subscription(JointState, '/joint_states', self._on_joints, NEWEST)
        self.tare_client = (self.create_client(Trigger, self.config.tare_service)
                            if self.config.tare_service else None)
        self.create_timer(1.0 / self.config.control_rate, self._cycle)
        self.server = ActionServer(
            self, ExecutePrimitive, '/velcro/execute_primitive',
            execute_callback=self._execute, goal_callback=self._accept,
            cancel_callback=lambda _: CancelResponse.ACCEPT)
        self.get_logger().info(f'force loop at {self.config.control_rate:.0f} Hz; tare: '
                               f'{self.config.tare_service or "averaging while slack"}')

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _config_changed(self, config: ForceLoopConfig) -> None:
        if self.loop.busy or self.active is not None:
            raise ValueError('parameters cannot change while a primitive runs')
        if config.control_rate != self.config.control_rate:
            raise ValueError('control_rate applies at start-up only')
        bias = (self.loop.bias_force, self.loop.bias_torque, self.loop.bias_frame)
        ready = self.loop.bias_ready
        noise = self.loop.noise_std
        self.config = config
        self.loop = ForceLoop(config, self.arm)
        if ready:
            self.loop.set_bias(*bias)
        self.loop.set_noise(noise)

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
        now = self._now()
        if self.active is not None and self.active[0].is_cancel_requested and self.loop.busy:
            self._complete(self.loop.cancel())
        if self.loop.busy:
            if self._busy_since is None:
                self._busy_since = now
            self._busy_cycles += 1
            self._busy_until = now
        out = self.loop.cycle(now, wrench, joints)
        if out.q_command is not None and (self.loop.busy or out.result is not None):
            self.command_pub.publish(Float64MultiArray(data=[float(v) for v in out.q_command]))
        if self.loop.bias_ready and not self.bias_published:
            self._publish_bias()
        if self.loop.noise_std != self.logged_noise:
            self.logged_noise = self.loop.noise_std
            self.get_logger().info(f'tare: sensor noise {self.logged_noise:.3f} N per axis in '
                                   f'the plane, tautness threshold '
                                   f'{self.loop.taut_threshold:.2f} N')
        if out.feedback is not None and self.active is not None \
                and now - self.feedback_time > FEEDBACK_PERIOD:
            self.feedback_time = now
            self._send_feedback(self.active[0], out.feedback)
        if out.result is not None:
            self._complete(out.result)
        if self.loop.dropped != self.reported:
            self.reported = dict(self.loop.dropped)
            self.get_logger().warn(f'dropped invalid samples so far: {self.reported}')

    def _cycle_rate(self) -> Optional[float]:
        """Return the running primitive's achieved cycle rate [Hz] (None: too short)."""
        if self._busy_since is None or self._busy_cycles < 10:
            return None
        elapsed = self._busy_until - self._busy_since
        return (self._busy_cycles - 1) / elapsed if elapsed > 0.0 else None

    def _complete(self, result) -> None:
        if result is not None and self.active is not None and not self.active[1].done():
            self.active[1].set_result(result)

    def _publish_bias(self) -> None:
        msg = WrenchStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.loop.bias_frame or self.geometry.tool_frame
        f, t = self.loop.bias_force, self.loop.bias_torque
        msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in f)
        msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = (float(v) for v in t)
        self.bias_pub.publish(msg)
        self.bias_published = True
        self.get_logger().info(f'tare: bias force ({f[0]:.3f}, {f[1]:.3f}, {f[2]:.3f}) N in '
                               f"'{msg.header.frame_id}'")

    # -- the action server -----------------------------------------------------------------
    def _accept(self, msg) -> GoalResponse:
        why = goal_from_msg(msg).validate()
        if why is None and (self.loop.busy or self.active is not None):
            why = 'busy'
        if why is not None:
            self.get_logger().error(f'ExecutePrimitive goal rejected: {why}')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    async def _execute(self, goal_handle) -> ExecutePrimitive.Result:
        goal = goal_from_msg(goal_handle.request)
        self._started = self._now()
        self._busy_since, self._busy_cycles = None, 0
        done = Future()
        self.active = (goal_handle, done)
        try:
            tare = goal.type == PRETENSION and self.tare_client is None
            if goal.type == PRETENSION:
                self.bias_published = False
                if self.tare_client is not None:
                    if not await self._tare_with_driver():
                        return self._finish(goal_handle, Result(False, 'tare_failed'))
                    self.loop.set_bias((0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                       self.geometry.tool_frame)
            if not self.loop.has_fresh_input(self._now()):
                await self._first_input()
            early = self.loop.start(goal, self._now(), tare=tare)
            if early is not None:
                return self._finish(goal_handle, early)
            return self._finish(goal_handle, await done)
        finally:
            self.active = None

    async def _first_input(self) -> None:
        """Wait (at most INPUT_WAIT) for fresh samples: discovery or the arm may be starting."""
        ready = Future()
        deadline = self._now() + INPUT_WAIT

        def check() -> None:
            now = self._now()
            if not ready.done() and (self.loop.has_fresh_input(now) or now > deadline):
                ready.set_result(None)

        timer = self.create_timer(0.01, check)
        try:
            await ready
        finally:
            self.destroy_timer(timer)

    async def _tare_with_driver(self) -> bool:
        if not self.tare_client.service_is_ready():
            self.get_logger().error(f'tare service {self.config.tare_service} is not available')
            return False
        response = await self.tare_client.call_async(Trigger.Request())
        if not response.success:
            self.get_logger().error(f'tare service refused: {response.message}')
        return bool(response.success)

    def _send_feedback(self, goal_handle, fb) -> None:
        msg = ExecutePrimitive.Feedback()
        msg.tip.header.frame_id = self.geometry.plane_frame
        msg.tip.header.stamp = self.get_clock().now().to_msg()
        msg.tip.point.x, msg.tip.point.y = float(fb.tip[0]), float(fb.tip[1])
        msg.tension, msg.progress = float(fb.tension), float(fb.progress)
        goal_handle.publish_feedback(msg)

    def _finish(self, goal_handle, result: Result) -> ExecutePrimitive.Result:
        msg = ExecutePrimitive.Result()
        msg.success, msg.reason, msg.detached = result.success, result.reason, result.detached
        msg.released = result.released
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
        msg.cycles = int(result.cycles)
        msg.executed = float(result.executed)
        ea = self.loop.strap_ea
        if self.loop.stiffness.identified and ea != self.published_ea:
            self.stiffness_pub.publish(Float64(data=float(ea)))
            self.published_ea = ea
        if result.reason == 'canceled':
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        report = (f'primitive type {goal_handle.request.primitive.type} ended: '
                  f'{result.reason or ("detached" if result.detached else "ok")}, tension '
                  f'{result.tension:.2f} N (max {result.max_tension:.2f}), taut '
                  f'{100 * result.taut_fraction:.1f} % of {result.cycles} cycles in '
                  f'{self._now() - self._started:.3f} s')
        rate = self._cycle_rate()
        if rate is not None:
            report += f' at {rate:.0f} Hz'
            if rate < STARVED * self.config.control_rate:
                self.get_logger().warn(
                    f'control cycles came at {rate:.0f} Hz, not {self.config.control_rate:.0f}:'
                    ' the CPU is overloaded; motions slow down with the loop (every cycle '
                    'advances one control period)', throttle_duration_sec=30.0)
        if result.success:
            self.get_logger().info(report)
        else:
            p = goal_handle.request.primitive
            self.get_logger().warn(
                f'{report}; goal alpha {p.alpha:.3f} d {p.distance:.3f} dphi {p.delta_phi:.3f} '
                f'hinge ({goal_handle.request.hinge_x:.3f}, {goal_handle.request.hinge_y:.3f}),'
                f' tip ({result.tip[0]:.3f}, {result.tip[1]:.3f})')
        return msg


def main(args=None) -> None:
    """Run the force loop node."""
    run_node(ForceLoopNode, args)


if __name__ == '__main__':
    main()
