"""
Every velcro_msgs message type crosses real DDS between two processes.

A peer process publishes one deterministic sample per type (all fields set,
nested messages and arrays included) and this process must receive each one
unchanged. Integration test: needs the built workspace (``./velcro test``).
"""

import time

import numpy as np
import pytest

pytestmark = pytest.mark.integration

TIMEOUT_S = 60.0


def _assert_same(received, expected, path='msg'):
    fields = expected.get_fields_and_field_types()
    for field in fields:
        a, b = getattr(received, field), getattr(expected, field)
        where = f'{path}.{field}'
        if hasattr(b, 'get_fields_and_field_types'):
            _assert_same(a, b, where)
        elif isinstance(b, (list, tuple)) and b and hasattr(b[0], 'get_fields_and_field_types'):
            assert len(a) == len(b), where
            for i, (x, y) in enumerate(zip(a, b)):
                _assert_same(x, y, f'{where}[{i}]')
        elif isinstance(b, np.ndarray) or isinstance(a, np.ndarray):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=where)
        else:
            assert a == b, f'{where}: {a!r} != {b!r}'


def test_every_message_type_round_trips(peer_module, start_peer, ros_node):
    import rclpy
    received = {}
    subscriptions = [
        ros_node.create_subscription(
            msg_type, 'roundtrip/' + topic,
            lambda msg, topic=topic: received.setdefault(topic, msg), peer_module.QOS)
        for topic, msg_type in peer_module.MESSAGE_TYPES.items()]
    assert subscriptions
    peer = start_peer('publish')
    deadline = time.monotonic() + TIMEOUT_S
    while len(received) < len(peer_module.MESSAGE_TYPES) and time.monotonic() < deadline:
        assert peer.poll() is None, peer.stdout.read().decode()
        rclpy.spin_once(ros_node, timeout_sec=0.1)
    missing = set(peer_module.MESSAGE_TYPES) - set(received)
    assert not missing, f'never received: {sorted(missing)}'
    for topic in peer_module.MESSAGE_TYPES:
        expected = peer_module.sample(topic)
        _assert_same(received[topic], expected, topic)
        assert received[topic] == expected, topic


def test_samples_set_every_field(peer_module):
    # The comparison above is only meaningful if no field keeps its default.
    for topic, msg_type in peer_module.MESSAGE_TYPES.items():
        default, filled = msg_type(), peer_module.sample(topic)
        for field in default.get_fields_and_field_types():
            a, b = getattr(default, field), getattr(filled, field)
            same = np.array_equal(np.asarray(a), np.asarray(b)) \
                if isinstance(a, np.ndarray) else a == b
            assert not same, f'{topic}.{field} was left at its default'
