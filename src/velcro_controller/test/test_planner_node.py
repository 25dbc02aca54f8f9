# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
planner_node's action client keeps responses that arrive before their future is filed.

A client and an ExecutePrimitive server in one process, over real DDS on a domain
of their own, spun by a multi-threaded executor on a background thread; the goal is
sent from the test's thread, as the planner sends from its episode thread.  A proxy
on the client's rcl handle sleeps between sending a request and returning, so the
executor takes the response first: the race of ros2/rclpy#1123, made certain.
"""

import threading
import time

import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer
from rclpy.executors import MultiThreadedExecutor
from velcro_controller.planner_node import SerializedActionClient
from velcro_msgs.action import ExecutePrimitive

DOMAIN = 87
SEND_DELAY = 0.3     # [s] between a request going out and its send call returning
WAIT = 5.0           # [s] for a response that takes milliseconds


class SlowSendHandle:
    """Delegate to the rcl action client handle; return late from every send."""

    def __init__(self, handle) -> None:
        self._handle = handle

    def __getattr__(self, name):
        attribute = getattr(self._handle, name)
        if not name.startswith('send_'):
            return attribute

        def send(*args):
            sequence = attribute(*args)
            time.sleep(SEND_DELAY)
            return sequence
        return send

    def __enter__(self):
        return self._handle.__enter__()

    def __exit__(self, *exc):
        return self._handle.__exit__(*exc)


@pytest.fixture
def graph(monkeypatch):
    """Yield a client node, spun with an ExecutePrimitive server that succeeds at once."""
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    server_node = rclpy.create_node('primitive_server', context=context)
    client_node = rclpy.create_node('planner_client', context=context)

    def execute(goal_handle):
        goal_handle.succeed()
        return ExecutePrimitive.Result(success=True)

    server = ActionServer(server_node, ExecutePrimitive, 'execute_primitive', execute)
    executor = MultiThreadedExecutor(num_threads=2, context=context)
    executor.add_node(server_node)
    executor.add_node(client_node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    yield client_node
    executor.shutdown(timeout_sec=5.0)
    spinner.join(timeout=5.0)
    server.destroy()
    server_node.destroy_node()
    client_node.destroy_node()
    rclpy.shutdown(context=context)


def _wait(future, timeout: float) -> bool:
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    return done.wait(timeout)


def _slow_client(node, cls):
    client = cls(node, ExecutePrimitive, 'execute_primitive')
    assert client.wait_for_server(timeout_sec=30.0), 'no ExecutePrimitive server'
    client._client_handle = SlowSendHandle(client._client_handle)
    return client


def test_goal_and_result_arrive_despite_a_slow_send(graph):
    client = _slow_client(graph, SerializedActionClient)
    for _ in range(3):
        send = client.send_goal_async(ExecutePrimitive.Goal())
        assert _wait(send, WAIT), 'the goal response was lost'
        handle = send.result()
        assert handle.accepted
        result = handle.get_result_async()
        assert _wait(result, WAIT), 'the result response was lost'
        assert result.result().result.success


def test_the_plain_client_loses_the_goal_response(graph):
    """The control: if this fails, rclpy has the upstream fix and the subclass can go."""
    client = _slow_client(graph, ActionClient)
    send = client.send_goal_async(ExecutePrimitive.Goal())
    assert not _wait(send, 2.0), 'rclpy no longer drops early goal responses'
