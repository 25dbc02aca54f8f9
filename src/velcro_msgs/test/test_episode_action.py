"""
The PeelEpisode action round-trips between a server and a client process.

Goal, feedback, result and cancel go over real DDS; the server is the peer
program in a separate process. Integration test (``./velcro test``).
"""

import time

import pytest

pytestmark = pytest.mark.integration


def _wait(node, future, timeout):
    import rclpy
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    assert future.done(), 'timed out'
    return future.result()


@pytest.fixture
def client(start_peer, ros_node):
    from rclpy.action import ActionClient
    from velcro_msgs.action import PeelEpisode
    start_peer('episode_server')
    action_client = ActionClient(ros_node, PeelEpisode, 'peel_episode')
    assert action_client.wait_for_server(timeout_sec=60.0), 'no episode server'
    yield action_client
    action_client.destroy()


def _goal(**fields):
    from velcro_msgs.action import PeelEpisode
    goal = PeelEpisode.Goal()
    for key, value in fields.items():
        setattr(goal, key, value)
    return goal


def test_goal_feedback_result(client, ros_node):
    feedback = []
    send = client.send_goal_async(_goal(method='pf_heuristic', step_length=0.01, max_steps=5),
                                  feedback_callback=lambda fb: feedback.append(fb.feedback))
    handle = _wait(ros_node, send, 30.0)
    assert handle.accepted
    response = _wait(ros_node, handle.get_result_async(), 30.0)
    from action_msgs.msg import GoalStatus
    assert response.status == GoalStatus.STATUS_SUCCEEDED
    result = response.result
    assert result.success and result.steps == 5 and result.total_cost == pytest.approx(50.0)
    assert result.peeled_length == pytest.approx(0.05)
    steps = [fb.step for fb in feedback]
    assert steps == sorted(steps) and steps and steps[-1] == 5
    assert feedback[-1].cost_so_far == pytest.approx(50.0)
    assert feedback[-1].estimate.health_index == pytest.approx(1.0)


def test_rejected_goal(client, ros_node):
    handle = _wait(ros_node, client.send_goal_async(_goal(method='no_such_method')), 30.0)
    assert not handle.accepted


def test_cancel(client, ros_node):
    feedback = []
    send = client.send_goal_async(_goal(step_length=0.01, max_steps=1000),
                                  feedback_callback=lambda fb: feedback.append(fb.feedback))
    handle = _wait(ros_node, send, 30.0)
    assert handle.accepted
    import rclpy
    deadline = time.monotonic() + 30.0
    while not feedback and time.monotonic() < deadline:
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert feedback, 'no feedback before cancel'
    cancel = _wait(ros_node, handle.cancel_goal_async(), 30.0)
    assert len(cancel.goals_canceling) == 1
    response = _wait(ros_node, handle.get_result_async(), 30.0)
    from action_msgs.msg import GoalStatus
    assert response.status == GoalStatus.STATUS_CANCELED
    assert not response.result.success
    assert response.result.failure_reason == 'canceled'
    assert 0 < response.result.steps < 1000
