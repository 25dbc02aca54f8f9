# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The planner node: Algorithm 1 on the estimate, one PeelEpisode at a time.

Serves ``/velcro/peel_episode`` (velcro_msgs/PeelEpisode: feedback after every
action, cancel works).  An episode is
:func:`velcro_controller.peeling_loop.run_loop` -- the same loop the core
evaluation runs -- with two ROS callables injected: *execute* sends the action
to the force loop as a ``/velcro/execute_primitive`` goal (rotations about the
estimated hinge) and waits for its result; *estimate* publishes a
``/velcro/filter_step`` request and waits for the ``/velcro/estimate`` (and,
for the look-ahead guard, the particle cloud) that reflect it.  An episode starts with a PRETENSION
primitive (tare, then pull along phi0 until taut) and an INITIALIZE request.
A tension lost away from the strap's end (``run_loop``'s rule) is searched for
by another PRETENSION primitive, a pull of at most ``lost_tension_search`` from
the estimated hinge through the tip, then a REINITIALIZE request.
``FullObsPlanner`` plans on the ground truth instead when the goal asks for
``full_obs`` and ``ground_truth_topic`` is set (benchmarking in simulation).
"""

from dataclasses import replace
import threading
import time
from typing import Optional

import numpy as np
from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from velcro_controller import conversions
from velcro_controller.peeling_loop import Belief, Outcome, run_loop, search_direction
from velcro_controller.planner import FullObsPlanner, HeuristicPlanner, PlannerConfig
from velcro_controller.planner_config import PlannerNodeConfig
from velcro_estimator.conversions import estimate_from_msg, particles_from_cloud
from velcro_estimator.ros_params import declare_config
from velcro_estimator.run_node import run_node
from velcro_estimator.strap_model import HX, HY, R
from velcro_msgs.action import ExecutePrimitive, PeelEpisode
from velcro_msgs.msg import (FilterStep, MotionPrimitive, ParticleCloud, PeelingEstimate,
                             StrapState)

LATCHED = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
BEST_EFFORT = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
METHODS = ('pf_heuristic', 'full_obs')
PRETENSION_RETRY_WAIT = 1.0      # [s] before the one retry of a pretension stopped on stale input
PRIMITIVE_NAMES = {MotionPrimitive.PEELING: 'peel', MotionPrimitive.NON_PEELING: 'rotate',
                   MotionPrimitive.PRETENSION: 'pretension'}


#: Why an episode ends when the node shuts down under it.
SHUTDOWN = 'shutdown'


class EpisodeAborted(RuntimeError):
    """An episode cannot go on (timeout, rejection, cancel); the message is the reason."""


class SerializedActionClient(ActionClient):
    """
    An ActionClient whose requests keep their responses when sent from another thread.

    rclpy 7.1.6 (Jazzy) files a request's future only after the request has gone out.  If
    an executor thread takes the response in between, it drops it ("Ignoring unexpected
    goal response") and the future never completes (ros2/rclpy#1123; fixed upstream by
    ros2/rclpy#1519).  The planner sends from its episode thread while other threads spin,
    so each send holds a lock until its future is filed, and :meth:`execute` passes the
    same lock before it matches responses to futures.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._request_lock = threading.Lock()

    def send_goal_async(self, *args, **kwargs):
        with self._request_lock:
            return super().send_goal_async(*args, **kwargs)

    def _cancel_goal_async(self, goal_handle):
        with self._request_lock:
            return super()._cancel_goal_async(goal_handle)

    def _get_result_async(self, goal_handle):
        with self._request_lock:
            return super()._get_result_async(goal_handle)

    async def execute(self, taken_data):
        with self._request_lock:
            pass    # a send in progress has filed its future once the lock is free
        return await super().execute(taken_data)


class PlannerNode(Node):
    """Thin adapter: PeelEpisode server, ExecutePrimitive client, FilterStep publisher."""

    def __init__(self) -> None:
        super().__init__('velcro_planner')
        self.planner_config = declare_config(self, PlannerConfig, self._planner_changed)
        self.settings = declare_config(self, PlannerNodeConfig, self._settings_changed)
        seed = None if self.settings.seed < 0 else self.settings.seed
        self.rng = np.random.default_rng(seed)
        group = ReentrantCallbackGroup()
        self.cond = threading.Condition()
        self.estimates = {}      # seq -> PeelingEstimate
        self.clouds = {}         # seq -> ParticleCloud
        self.truth: Optional[StrapState] = None
        self.truth_count = 0
        self.busy = False
        self.seq = 0
        self.primitive_end = None   # stamp (Time) of the last ExecutePrimitive result
        self.timing = {}         # where an episode's wall time went [s], logged at its end
        self.rotation_cycles = [0, 0]   # an episode's rotations: taut and all control cycles
        self.step_pub = self.create_publisher(FilterStep, '/velcro/filter_step', RELIABLE)
        self.create_subscription(PeelingEstimate, '/velcro/estimate', self._on_estimate, LATCHED,
                                 callback_group=group)
        self.create_subscription(ParticleCloud, '/velcro/particle_cloud', self._on_cloud,
                                 BEST_EFFORT, callback_group=group)
        if self.settings.ground_truth_topic:
            self.create_subscription(StrapState, self.settings.ground_truth_topic,
                                     self._on_truth, RELIABLE, callback_group=group)
        self.primitive_client = SerializedActionClient(
            self, ExecutePrimitive, '/velcro/execute_primitive', callback_group=group)
        self.server = ActionServer(
            self, PeelEpisode, '/velcro/peel_episode', execute_callback=self._execute,
            goal_callback=self._accept, cancel_callback=lambda _: CancelResponse.ACCEPT,
            callback_group=group)
        self.get_logger().info('ready: serving /velcro/peel_episode')

    # -- parameters ------------------------------------------------------------------------
    def _planner_changed(self, config: PlannerConfig) -> None:
        self.planner_config = config

    def _settings_changed(self, config: PlannerNodeConfig) -> None:
        self.settings = config

    # -- subscriptions ---------------------------------------------------------------------
    def _on_estimate(self, msg: PeelingEstimate) -> None:
        with self.cond:
            self.estimates[msg.primitive_seq] = msg
            self.estimates = {k: v for k, v in self.estimates.items() if k >= self.seq - 2}
            self.cond.notify_all()

    def _on_cloud(self, msg: ParticleCloud) -> None:
        with self.cond:
            self.clouds[msg.primitive_seq] = msg
            self.clouds = {k: v for k, v in self.clouds.items() if k >= self.seq - 2}
            self.cond.notify_all()

    def _on_truth(self, msg: StrapState) -> None:
        with self.cond:
            self.truth = msg
            self.truth_count += 1
            self.cond.notify_all()

    # -- the action server -----------------------------------------------------------------
    def _accept(self, goal) -> GoalResponse:
        method = goal.method or 'pf_heuristic'
        reason = ''
        if self.busy:
            reason = 'an episode is running'
        elif method not in METHODS:
            reason = f'unknown method {goal.method!r}; expected one of {METHODS}'
        elif method == 'full_obs' and not self.settings.ground_truth_topic:
            reason = 'full_obs needs the ground_truth_topic parameter (simulation only)'
        elif not (0.0 <= goal.step_length <= 0.1):
            reason = f'step_length {goal.step_length} m is outside [0, 0.1]'
        elif goal.lookahead_guard > PeelEpisode.Goal.GUARD_OFF:
            reason = f'lookahead_guard {goal.lookahead_guard} is not 0, 1 or 2'
        if reason:
            self.get_logger().error(f'PeelEpisode goal rejected: {reason}')
            return GoalResponse.REJECT
        self.busy = True
        return GoalResponse.ACCEPT

    def _execute(self, goal_handle) -> PeelEpisode.Result:
        goal = goal_handle.request
        result = PeelEpisode.Result()
        self.timing = {}
        self.rotation_cycles = [0, 0]
        start = time.monotonic()
        try:
            self._run(goal_handle, goal, result)
        except EpisodeAborted as err:
            result.success, result.failure_reason = False, str(err)
        finally:
            self.busy = False
        taut, cycles = self.rotation_cycles
        result.rotation_taut_fraction = taut / cycles if cycles else 1.0
        if not self.context.ok():
            return result                 # shutting down: no goal state to report to
        if result.failure_reason == 'canceled':
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        wall = time.monotonic() - start
        spent = ', '.join(f'{k} {v:.1f}' for k, v in sorted(self.timing.items()))
        self.get_logger().info(
            f'episode ended: success={result.success} reason={result.failure_reason!r} '
            f'E={result.total_cost:.1f} steps={result.steps} force-limit stops='
            f'{result.force_limit_stops} tension rises={result.tension_rises}; '
            f'wall {wall:.1f} s: {spent}, '
            f'planning and the rest {wall - sum(self.timing.values()):.1f}')
        return result

    def _spent(self, what: str, since: float) -> None:
        self.timing[what] = self.timing.get(what, 0.0) + time.monotonic() - since

    def _run(self, goal_handle, goal, result) -> None:
        settings = self.settings
        method = goal.method or 'pf_heuristic'
        config = self.planner_config
        if goal.step_length > 0.0:
            config = replace(config, step_length=float(goal.step_length),
                             guard_min_step=min(config.guard_min_step, float(goal.step_length)))
        if goal.lookahead_guard:
            config = replace(config,
                             guard_enabled=goal.lookahead_guard == PeelEpisode.Goal.GUARD_ON)
        loop = settings.loop_config(config.forbidden_margin_deg, goal.max_steps,
                                    goal.strap_length)
        full_obs = method == 'full_obs'
        state = {'belief': None}
        self.get_logger().info(f'episode: {method}, look-ahead guard '
                               f'{"on" if config.guard_enabled else "off"}, strap length '
                               + (f'{loop.strap_length:.3f} m' if loop.strap_length > 0.0
                                  else 'unknown'))

        def cancelled() -> str:
            if not self.context.ok():
                return SHUTDOWN
            return 'canceled' if goal_handle.is_cancel_requested else ''

        pretension = conversions.fill_pretension_goal(
            ExecutePrimitive.Goal(), settings.pretension_alpha, settings.pretension_travel)
        outcome = self._primitive(pretension, goal_handle)
        if outcome.failure == 'stale_input':
            # The arm stalled before anything moved far (a driver or sim starting up):
            # the force loop held; tare and pretension once more.
            self.get_logger().warn('pretension stopped on stale input: trying once more')
            time.sleep(PRETENSION_RETRY_WAIT)
            outcome = self._primitive(pretension, goal_handle)
        if outcome.failure:
            raise EpisodeAborted(outcome.failure)
        if outcome.slack:
            raise EpisodeAborted('slack')
        self._feedback(goal_handle, 0, 'pretension', None, 0.0)
        if full_obs:
            planner = FullObsPlanner(config)
            start = self._fresh_truth()
            estimate = None
        else:
            planner = HeuristicPlanner(config, self.rng)
            start = self._filter_step(None, config.guard_enabled)
            state['belief'] = start

            def estimate(plan, outcome: Outcome) -> Belief:
                belief = self._filter_step(plan, config.guard_enabled)
                state['belief'] = belief
                return belief

        def execute(plan) -> Outcome:
            if full_obs:
                hinge = conversions.truth_from_strap_state(self.truth)[[HX, HY]]
            else:
                hinge = np.asarray(state['belief'].estimate.mean)[[HX, HY]]
            goal_msg = conversions.fill_execute_goal(ExecutePrimitive.Goal(), plan.action, hinge)
            outcome = self._primitive(goal_msg, goal_handle)
            if full_obs and not outcome.failure:
                truth = conversions.truth_from_strap_state(self._fresh_truth())
                outcome = Outcome(finished=outcome.finished, slack=outcome.slack, truth=truth,
                                  info=outcome.info)
            return outcome

        def recover(belief, outcome: Outcome):
            # Search along the strap from where the force loop's pull-out gave up.
            known = conversions.truth_from_strap_state(self.truth) if full_obs \
                else np.asarray(belief.estimate.mean)
            tip = outcome.info.tip.point
            alpha = search_direction(known[[HX, HY]], (tip.x, tip.y))
            self.get_logger().warn(
                f"tension lost away from the strap's end (peeled {known[R]:.3f} m): "
                f'searching {settings.lost_tension_search:.3f} m along '
                f'{np.degrees(alpha):.1f} deg')
            found = self._primitive(conversions.fill_pretension_goal(
                ExecutePrimitive.Goal(), alpha, settings.lost_tension_search), goal_handle)
            if found.failure or found.slack:
                why = found.failure or 'slack'
                self.get_logger().error(f'the search found no tension ({why})')
                return None
            if full_obs:
                return conversions.truth_from_strap_state(self._fresh_truth())
            state['belief'] = self._filter_step(None, config.guard_enabled,
                                                FilterStep.REINITIALIZE)
            return state['belief']

        def on_step(record) -> None:
            # So far, for an episode that ends on an abort (a timeout, a lost force loop).
            result.steps = record.index
            result.total_cost += record.cost
            if int(record.plan.action.s) == 0:
                result.peeling_steps += 1
            else:
                result.non_peeling_steps += 1
            self._feedback(goal_handle, record.index, record.plan.phase, record.belief,
                           result.total_cost)

        out = run_loop(planner, execute, estimate, start, loop, on_step, cancelled, recover)
        result.success = out.success
        result.failure_reason = '' if out.success else out.reason
        result.total_cost = float(out.cost)
        result.steps = out.steps
        result.peeling_steps = out.peel_actions
        result.non_peeling_steps = out.nonpeel_actions
        result.force_limit_stops = out.force_limit_stops
        result.tension_rises = out.tension_rises
        result.lost_tension_events = out.lost_tension
        result.recoveries = out.recoveries
        final = out.final
        if final is not None:
            result.peeled_length = float(np.asarray(final.estimate.mean)[R])
        elif self.truth is not None:
            result.peeled_length = float(self.truth.peeled_length)

    def _feedback(self, goal_handle, step: int, phase: str, belief, cost: float) -> None:
        feedback = PeelEpisode.Feedback()
        feedback.step, feedback.phase, feedback.cost_so_far = int(step), phase, float(cost)
        with self.cond:
            latest = self.estimates.get(self.seq)
        if latest is not None:
            feedback.estimate = latest
            feedback.peeled_length = float(latest.peeled_length)
        elif self.truth is not None:
            feedback.peeled_length = float(self.truth.peeled_length)
        goal_handle.publish_feedback(feedback)

    # -- the injected callables ------------------------------------------------------------
    def _wait(self, future, timeout: float, what: str):
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        waited = 0.0
        while not done.wait(0.05):
            waited += 0.05
            if not self.context.ok():
                raise EpisodeAborted(SHUTDOWN)
            if waited > timeout:
                raise EpisodeAborted(f'{what}_timeout')
        return future.result()

    def _primitive(self, goal_msg, goal_handle) -> Outcome:
        """Send one ExecutePrimitive goal and wait for its result (cancel passes through)."""
        if not self.primitive_client.wait_for_server(timeout_sec=5.0):
            raise EpisodeAborted('force_loop_unavailable')
        since = time.monotonic()
        handle = self._wait(self.primitive_client.send_goal_async(goal_msg), 5.0,
                            'primitive_accept')
        if not handle.accepted:
            raise EpisodeAborted('primitive_rejected')
        result_future = handle.get_result_async()
        done = threading.Event()
        result_future.add_done_callback(lambda _: done.set())
        waited, canceled = 0.0, False
        while not done.wait(0.02):
            waited += 0.02
            if not self.context.ok():
                # Ctrl-C: end the episode thread now (the interpreter waits for it); the
                # force loop finishes or holds on its own.
                raise EpisodeAborted(SHUTDOWN)
            if goal_handle.is_cancel_requested and not canceled:
                handle.cancel_goal_async()
                canceled = True
            if waited > self.settings.primitive_timeout:
                handle.cancel_goal_async()
                raise EpisodeAborted('primitive_timeout')
        if canceled:
            raise EpisodeAborted('canceled')
        self._spent(PRIMITIVE_NAMES.get(goal_msg.primitive.type, 'primitive'), since)
        primitive = result_future.result().result
        # Its end: the estimator's dwell counts the samples from then on.
        self.primitive_end = primitive.tip.header.stamp
        if goal_msg.primitive.type == MotionPrimitive.NON_PEELING and not primitive.released:
            # (A rotation that found the strap off after a peel had none left to keep taut;
            # one that lost it counts.)
            self.rotation_cycles[0] += round(primitive.taut_fraction * primitive.cycles)
            self.rotation_cycles[1] += primitive.cycles
        return conversions.outcome_from_result(primitive)

    def _filter_step(self, plan, want_cloud: bool, mode: int = FilterStep.INITIALIZE) -> Belief:
        """
        Publish a FilterStep (UPDATE with ``plan``, else ``mode``) and wait for its estimate.

        With ``want_cloud`` (the look-ahead guard is on: the cloud's only reader)
        also wait up to ``cloud_wait`` for the matching particle cloud.
        """
        since = time.monotonic()
        with self.cond:
            self.seq += 1
            seq = self.seq
        mode = mode if plan is None else FilterStep.UPDATE
        msg = conversions.fill_filter_step(FilterStep(), seq, mode, plan)
        end, self.primitive_end = self.primitive_end, None
        msg.header.stamp = end if end is not None else self.get_clock().now().to_msg()
        self.step_pub.publish(msg)
        deadline = time.monotonic() + self.settings.estimate_timeout
        with self.cond:
            while seq not in self.estimates:
                left = deadline - time.monotonic()
                if not self.context.ok():
                    raise EpisodeAborted(SHUTDOWN)
                if left <= 0.0:
                    raise EpisodeAborted('estimate_timeout')
                self.cond.wait(min(left, 0.05))
            cloud = None
            if want_cloud:
                self.cond.wait_for(lambda: seq in self.clouds, self.settings.cloud_wait)
                cloud = self.clouds.get(seq)
            estimate = self.estimates[seq]
        self._spent('estimate', since)
        return Belief(estimate_from_msg(estimate),
                      self._particles(seq, cloud) if want_cloud else None)

    def _particles(self, seq: int, cloud) -> Optional[np.ndarray]:
        """Return the cloud's particles, or None (logged) when it is missing or malformed."""
        if cloud is None:
            self.get_logger().warn(f'no particle cloud for step {seq}: the guard plans on the '
                                   'estimate alone')
            return None
        try:
            return particles_from_cloud(cloud)
        except ValueError as err:
            self.get_logger().error(f'particle cloud of step {seq} refused ({err}): the '
                                    'guard plans on the estimate alone')
            return None

    def _fresh_truth(self) -> StrapState:
        """Return a ground-truth message received after this call (Full-Obs only)."""
        with self.cond:
            count = self.truth_count
            if not self.cond.wait_for(lambda: self.truth_count > count + 1,
                                      self.settings.estimate_timeout):
                raise EpisodeAborted('ground_truth_timeout')
            return self.truth


def main(args=None) -> None:
    """Run the planner node."""
    run_node(PlannerNode, args, lambda: MultiThreadedExecutor(num_threads=4))


if __name__ == '__main__':
    main()
