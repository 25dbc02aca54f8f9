# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The ``main()`` of every node: the ros2/examples idiom, written once."""

from __future__ import annotations

from typing import Callable, Optional

import rclpy
from rclpy.executors import ExternalShutdownException


def run_node(make_node: Callable[[], 'rclpy.node.Node'], args=None,
             make_executor: Optional[Callable[[], 'rclpy.executors.Executor']] = None) -> None:
    """Init, spin ``make_node()`` (on ``make_executor()`` if given) until shut down, clean up."""
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        if make_executor is None:
            rclpy.spin(node)
        else:
            executor = make_executor()
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # After Ctrl-C, what the executor raises as rclpy's signal handler shuts the
        # context down under it (a publish or a wait set on the invalid context).
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
