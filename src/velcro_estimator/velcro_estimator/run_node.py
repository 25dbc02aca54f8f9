# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The ``main()`` of every node: the ros2/examples idiom, written once."""

from __future__ import annotations

from typing import Callable, Optional

import rclpy
import rclpy.executors
from rclpy.executors import ExternalShutdownException

SPIN_TIMEOUT = 0.1    # s: how often a node on the EventsExecutor checks its context


def events_executor() -> 'rclpy.executors.Executor':
    """
    Return rclpy's EventsExecutor, or a SingleThreadedExecutor where it is missing.

    For the estimator, which takes the arm's two 500 Hz sensor streams and uses
    few of their samples: on it the estimator took 0.23 of a core instead of
    0.51 (listening to the sim), CPU the force loop shares.  It is experimental
    in Jazzy: :func:`run_node` drives it by ``spin_once`` (its ``spin()`` ran a
    500 Hz timer 4 times in 14 s), and the timed nodes keep the wait-set
    executor (with the sim on it too, and in two of them the force loop, 2 of 4
    demo episodes had rotations under 99 % taut, against none of 6 without).
    """
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        return rclpy.executors.SingleThreadedExecutor()
    return EventsExecutor()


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
            if isinstance(executor, rclpy.executors.Executor):
                executor.spin()
            else:
                while node.context.ok():      # the EventsExecutor (see events_executor)
                    executor.spin_once(timeout_sec=SPIN_TIMEOUT)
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
