"""
Peer process for the interface round-trip tests (run as a separate program).

``interface_peer.py publish`` publishes one deterministic sample of every
velcro_msgs message type (and geometry_msgs/WrenchStamped) on its own topic,
over and over, until it is terminated. ``interface_peer.py episode_server``
serves the PeelEpisode action with a scripted episode. The test process
receives and compares; :func:`sample` builds the same values on both sides.
"""

import sys
import time
import zlib

from geometry_msgs.msg import WrenchStamped
import numpy as np
import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.executors import MultiThreadedExecutor
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from velcro_msgs.action import ExecutePrimitive, PeelEpisode
from velcro_msgs.msg import (
    FilterStep, MotionPrimitive, ParticleCloud, PeelingEstimate, StrapState)

#: Every message type that crosses the wire, by topic name.
MESSAGE_TYPES = {
    'peeling_estimate': PeelingEstimate,
    'particle_cloud': ParticleCloud,
    'motion_primitive': MotionPrimitive,
    'filter_step': FilterStep,
    'strap_state': StrapState,
    'execute_primitive_goal': ExecutePrimitive.Goal,
    'execute_primitive_result': ExecutePrimitive.Result,
    'execute_primitive_feedback': ExecutePrimitive.Feedback,
    'peel_episode_goal': PeelEpisode.Goal,
    'peel_episode_result': PeelEpisode.Result,
    'peel_episode_feedback': PeelEpisode.Feedback,
    'wrench_stamped': WrenchStamped,
}

QOS = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)

_SCALARS = {
    'double': lambda rng: float(rng.normal() * 10.0),
    'float': lambda rng: float(np.float32(rng.normal())),
    'boolean': lambda rng: True,  # the default is False: True proves the transport
    'string': lambda rng: 'v%d' % rng.integers(1 << 30),
    'uint8': lambda rng: int(rng.integers(1, 255)),
    'int8': lambda rng: int(rng.integers(-100, 100)),
    'uint32': lambda rng: int(rng.integers(1, 1 << 31)),
    'int32': lambda rng: int(rng.integers(-(1 << 30), 1 << 30)),
    'uint64': lambda rng: int(rng.integers(1, 1 << 62)),
    'int64': lambda rng: int(rng.integers(-(1 << 62), 1 << 62)),
}


def _import_type(name: str):
    package, type_name = name.split('/')
    module = __import__(package + '.msg', fromlist=[type_name])
    return getattr(module, type_name)


def _value(type_str: str, rng: np.random.Generator):
    if type_str.startswith('sequence<'):
        inner = type_str[len('sequence<'):-1].split(',')[0]
        return [_value(inner, rng) for _ in range(3)]
    if type_str.endswith(']'):
        inner, size = type_str[:-1].split('[')
        values = [_value(inner, rng) for _ in range(int(size))]
        return np.array(values) if inner == 'double' else values
    if type_str in _SCALARS:
        return _SCALARS[type_str](rng)
    return fill(_import_type(type_str)(), rng)


def fill(msg, rng: np.random.Generator):
    """Set every field of ``msg`` (recursively) to a value drawn from ``rng``."""
    for field, type_str in msg.get_fields_and_field_types().items():
        if field == 'sec':
            value = int(rng.integers(0, 1 << 30))
        elif field == 'nanosec':
            value = int(rng.integers(0, 10 ** 9))
        else:
            value = _value(type_str, rng)
        setattr(msg, field, value)
    return msg


def sample(topic: str):
    """Return the deterministic sample of the type published on ``topic``."""
    rng = np.random.default_rng(zlib.crc32(topic.encode()))
    return fill(MESSAGE_TYPES[topic](), rng)


def publish_forever() -> None:
    rclpy.init()
    node = rclpy.create_node('interface_peer_publisher')
    publishers = {t: node.create_publisher(m, 'roundtrip/' + t, QOS)
                  for t, m in MESSAGE_TYPES.items()}
    samples = {t: sample(t) for t in MESSAGE_TYPES}
    try:
        while rclpy.ok():
            for topic, publisher in publishers.items():
                publisher.publish(samples[topic])
            rclpy.spin_once(node, timeout_sec=0.2)
    except KeyboardInterrupt:
        pass


def serve_episodes() -> None:
    """Serve PeelEpisode: one feedback per step, cost = 10 * steps, cancelable."""
    rclpy.init()
    node = rclpy.create_node('interface_peer_episode_server')

    def execute(goal_handle):
        goal = goal_handle.request
        result = PeelEpisode.Result()
        for step in range(1, goal.max_steps + 1):
            if goal_handle.is_cancel_requested:
                goal_handle.canceled()
                result.failure_reason = 'canceled'
                result.steps = step - 1
                return result
            feedback = PeelEpisode.Feedback()
            feedback.step = step
            feedback.peeled_length = step * goal.step_length
            feedback.cost_so_far = 10.0 * step
            feedback.estimate.health_index = step / goal.max_steps
            goal_handle.publish_feedback(feedback)
            time.sleep(0.05)
        goal_handle.succeed()
        result.success = True
        result.steps = goal.max_steps
        result.peeling_steps = goal.max_steps
        result.total_cost = 10.0 * goal.max_steps
        result.peeled_length = goal.max_steps * goal.step_length
        return result

    ActionServer(
        node, PeelEpisode, 'peel_episode', execute_callback=execute,
        goal_callback=lambda goal: (GoalResponse.ACCEPT if goal.method in ('', 'pf_heuristic')
                                    else GoalResponse.REJECT),
        cancel_callback=lambda handle: CancelResponse.ACCEPT)
    executor = MultiThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except KeyboardInterrupt:
        pass


if __name__ == '__main__':
    {'publish': publish_forever, 'episode_server': serve_episodes}[sys.argv[1]]()
