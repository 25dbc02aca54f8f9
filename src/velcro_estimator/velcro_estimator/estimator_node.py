# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The estimator node: the particle filter on the wrist wrench and the joint states.

Subscribes ``/force_torque_sensor_broadcaster/wrench`` (WrenchStamped) and
``/joint_states`` (sensor QoS: reliable and best-effort publishers both work),
``/velcro/wrench_bias`` (the force loop's tare), ``/velcro/strap_stiffness``
(the EA the force loop measured, for the stretch mapping) and ``/velcro/filter_step``
(the planner's request after each primitive).  Publishes
``/velcro/estimate`` (PeelingEstimate, reliable + transient local like
amcl_pose), ``/velcro/particle_cloud`` (best effort) and
``/velcro/particle_poses`` (PoseArray in base_frame, for stock RViz).
Service ``~/reinitialize`` (std_srvs/Trigger) re-initializes the filter from
a fresh dwell.  The logic is :class:`velcro_estimator.estimator_core.EstimatorCore`.

The sensors arrive at the arm's rate (500 Hz), and most samples are not used
(outside dwells, the rotation's path keeps 200 a second): a joint state is
kept serialized and decoded (and checked: an invalid one is dropped and
counted) only when a wrench sample is used, and a dwell is finished by the
sample that completes it (a slow timer only catches a sensor that stopped).
"""

from dataclasses import replace
import threading
from typing import Optional

from geometry_msgs.msg import Pose, PoseArray, WrenchStamped
import numpy as np
from rclpy.node import Node
from rclpy.qos import (
    qos_profile_sensor_data, QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy)
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
from velcro_estimator import conversions
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.estimator_core import (
    DwellTimeout, EstimatorCore, EstimatorNodeConfig, INITIALIZE, UPDATE)
from velcro_estimator.geometry import GeometryConfig
from velcro_estimator.particle_filter import FilterConfig, InvalidObservation, ParticleFilter
from velcro_estimator.ros_params import declare_config
from velcro_estimator.run_node import events_executor, run_node
from velcro_msgs.msg import FilterStep, ParticleCloud, PeelingEstimate

LATCHED = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
BEST_EFFORT = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
TIMEOUT_PERIOD = 0.05   # s: how often a dwell without samples is checked for its timeout


class EstimatorNode(Node):
    """Thin adapter around :class:`EstimatorCore` (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__('velcro_estimator')
        self.geometry = declare_config(self, GeometryConfig)
        self.settings = declare_config(self, EstimatorNodeConfig)
        filter_config = declare_config(self, FilterConfig, on_change=self._filter_changed)
        self.filter_config = replace(filter_config, prior_r_mean=self.geometry.initial_peeled)
        self.arm = ArmModel(self.geometry)
        seed = None if self.settings.seed < 0 else self.settings.seed
        self.core = EstimatorCore(
            self.arm, ParticleFilter(self.filter_config, np.random.default_rng(seed)),
            self.settings)
        self.lock = threading.Lock()
        self.estimate_pub = self.create_publisher(PeelingEstimate, '/velcro/estimate', LATCHED)
        self.cloud_pub = self.create_publisher(ParticleCloud, '/velcro/particle_cloud',
                                               BEST_EFFORT)
        self.poses_pub = self.create_publisher(PoseArray, '/velcro/particle_poses', LATCHED)
        self.create_subscription(WrenchStamped, '/force_torque_sensor_broadcaster/wrench',
                                 self._on_wrench, qos_profile_sensor_data)
        self.create_subscription(JointState, '/joint_states', self._on_joint_state,
                                 qos_profile_sensor_data, raw=True)
        self._joint_state: Optional[bytes] = None    # the newest, not decoded yet
        self.create_subscription(WrenchStamped, '/velcro/wrench_bias', self._on_bias, LATCHED)
        self.create_subscription(Float64, '/velcro/strap_stiffness', self._on_stiffness, LATCHED)
        self.create_subscription(FilterStep, '/velcro/filter_step', self._on_step, RELIABLE)
        self.create_service(Trigger, '~/reinitialize', self._on_reinitialize)
        self.create_timer(TIMEOUT_PERIOD, self._poll)
        self.reported = dict(self.core.dropped)
        self.get_logger().info(
            f'estimating with {self.filter_config.num_particles} particles; plane frame '
            f'{self.geometry.plane_frame!r}, arm {self.arm.urdf}')

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _stamp(self, header) -> float:
        """Return a header's stamp [s] (the clock's now when a publisher left it zero)."""
        stamp = header.stamp.sec + header.stamp.nanosec * 1e-9
        return stamp if stamp > 0.0 else self._now()

    def _filter_changed(self, config: FilterConfig) -> None:
        self.get_logger().warn('filter parameters changed: they apply from the next '
                               'INITIALIZE (~/reinitialize)')
        self.filter_config = replace(config, prior_r_mean=self.geometry.initial_peeled)

    def _on_wrench(self, msg: WrenchStamped) -> None:
        f = msg.wrench.force
        stamp = self._stamp(msg.header)
        with self.lock:
            if self._joint_state is not None and self.core.wants_sample(stamp):
                joints = deserialize_message(self._joint_state, JointState)
                self._joint_state = None
                self.core.on_joint_state(list(joints.name), list(joints.position))
            self.core.on_wrench(stamp, msg.header.frame_id, (f.x, f.y, f.z))
        self._poll()

    def _on_joint_state(self, data: bytes) -> None:
        self._joint_state = data

    def _on_bias(self, msg: WrenchStamped) -> None:
        f = msg.wrench.force
        with self.lock:
            self.core.on_bias(msg.header.frame_id, (f.x, f.y, f.z))

    def _on_stiffness(self, msg: Float64) -> None:
        with self.lock:
            self.core.on_strap_ea(msg.data)

    def _on_step(self, msg: FilterStep) -> None:
        try:
            action = (conversions.action_from_primitive(msg.primitive)
                      if msg.mode == UPDATE else None)
            with self.lock:
                if msg.mode == INITIALIZE:
                    self.core.pf = ParticleFilter(self.filter_config, self.core.pf.rng)
                self.core.request(self._stamp(msg.header), msg.seq, msg.mode, action,
                                  list(msg.updates), msg.run_theta_estimator)
        except ValueError as err:
            self.get_logger().error(f'filter step {msg.seq} refused: {err}')

    def _on_reinitialize(self, request, response):
        with self.lock:
            self.core.pf = ParticleFilter(self.filter_config, self.core.pf.rng)
            self.core.request(self._now(), self.core.last_seq, INITIALIZE, None)
        response.success = True
        response.message = 'the filter re-initializes from the next dwell'
        return response

    def _poll(self) -> None:
        with self.lock:
            try:
                done = self.core.poll(self._now())
            except DwellTimeout as err:
                self.get_logger().error(str(err))
                return
            except (InvalidObservation, ValueError) as err:
                self.get_logger().error(f'filter step failed: {err}')
                return
            # Now on every wrench sample: copy the counts only when they changed.
            dropped = dict(self.core.dropped) if self.core.dropped != self.reported else None
        if dropped is not None:
            self.get_logger().warn(f'dropped invalid samples so far: {dropped}')
            self.reported = dropped
        if done is None:
            return
        self._publish(done)

    def _publish(self, done) -> None:
        stamp = self.get_clock().now().to_msg()
        msg = conversions.fill_estimate(PeelingEstimate(), done.estimate, done.particles,
                                        done.seq, slack=not done.observation.taut)
        msg.header.stamp, msg.header.frame_id = stamp, self.geometry.plane_frame
        cloud = conversions.fill_cloud(ParticleCloud(), done.particles, done.seq)
        cloud.header = msg.header
        self.cloud_pub.publish(cloud)
        self.estimate_pub.publish(msg)
        poses = PoseArray()
        poses.header.stamp, poses.header.frame_id = stamp, self.geometry.base_frame
        stride = max(1, len(done.particles) // 200)
        for position, quat in conversions.particle_poses(self.arm.plane, done.particles, stride):
            pose = Pose()
            pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
            (pose.orientation.x, pose.orientation.y, pose.orientation.z,
             pose.orientation.w) = quat
            poses.poses.append(pose)
        self.poses_pub.publish(poses)


def main(args=None) -> None:
    """Run the estimator node."""
    run_node(EstimatorNode, args, events_executor)


if __name__ == '__main__':
    main()
