# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
planner_node's action client keeps responses that arrive before their future is filed.

A client and an ExecutePrimitive server in one process, over real DDS on a domain
of their own, spun by a multi-threaded executor on a background thread; the goal is
sent from the test's thread, as the planner sends from its episode thread.  A proxy
on the client's rcl handle sleeps between sending a request and returning, so the
executor takes the response first: the race of ros2/rclpy#1123, made certain.
"""

import os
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


def _dds_threads() -> list:
    """Name the Fast DDS threads of this process other than its SHM watchdog."""
    names = []
    for task in os.listdir('/proc/self/task'):
        try:
            with open(f'/proc/self/task/{task}/comm', encoding='utf-8') as stream:
                names.append(stream.read().strip())
        except OSError:
            pass        # the thread has just ended
    return sorted(n for n in names if n.startswith('dds.') and n != 'dds.shm.wdog')


@pytest.fixture
def slow_client(monkeypatch):
    """
    Yield a factory of slow-sending clients, spun with a server that succeeds at once.

    The teardown destroys every entity and the context and checks that no DDS
    thread is left: later tests fork (flake8's workers), and a fork while DDS
    threads hold locks can hang the child.
    """
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    before = _dds_threads()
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
    clients = []

    def make(cls):
        client = cls(client_node, ExecutePrimitive, 'execute_primitive')
        clients.append(client)
        assert client.wait_for_server(timeout_sec=30.0), 'no ExecutePrimitive server'
        client._client_handle = SlowSendHandle(client._client_handle)
        return client

    yield make
    executor.shutdown(timeout_sec=5.0)
    spinner.join(timeout=5.0)
    for client in clients:
        client.destroy()
    server.destroy()
    server_node.destroy_node()
    client_node.destroy_node()
    rclpy.shutdown(context=context)
    context.destroy()
    deadline = time.monotonic() + 5.0
    while _dds_threads() != before and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _dds_threads() == before, 'DDS threads outlived the test'


def _wait(future, timeout: float) -> bool:
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    return done.wait(timeout)


def test_goal_and_result_arrive_despite_a_slow_send(slow_client):
    client = slow_client(SerializedActionClient)
    for _ in range(3):
        send = client.send_goal_async(ExecutePrimitive.Goal())
        assert _wait(send, WAIT), 'the goal response was lost'
        handle = send.result()
        assert handle.accepted
        result = handle.get_result_async()
        assert _wait(result, WAIT), 'the result response was lost'
        assert result.result().result.success


def test_the_plain_client_loses_the_goal_response(slow_client):
    """The control: if this fails, rclpy has the upstream fix and the subclass can go."""
    client = slow_client(ActionClient)
    send = client.send_goal_async(ExecutePrimitive.Goal())
    assert not _wait(send, 2.0), 'rclpy no longer drops early goal responses'
