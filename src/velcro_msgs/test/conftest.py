"""Fixtures of the interface tests: a peer program in a separate process."""

import importlib.util
import os
from pathlib import Path
import signal
import subprocess
import sys

import pytest

PEER = Path(__file__).with_name('interface_peer.py')


@pytest.fixture(scope='session')
def peer_module():
    spec = importlib.util.spec_from_file_location('interface_peer', PEER)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def start_peer():
    procs = []

    def start(mode: str) -> subprocess.Popen:
        proc = subprocess.Popen([sys.executable, str(PEER), mode], env=dict(os.environ),
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        procs.append(proc)
        return proc

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@pytest.fixture
def ros_node():
    import rclpy
    rclpy.init()
    node = rclpy.create_node('interface_test_client')
    yield node
    node.destroy_node()
    rclpy.shutdown()
