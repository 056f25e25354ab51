"""
redundancy_manager: runs the selected strategy's plan on the planned trajectory.

Subscribes /planned_vertices (the exact trajectory), /ee_trajectory (the planner's poses and
motion times ahead), /trajectory_planner/state, /joint_states (measured delta, and the
thetas for the approach moves), /kinematics/commanded_end (latched: where the controller
holds, where an approach starts; a run faults when it falls behind what was forwarded, see
``kinematics_timeout``) and /kinematics/fault (latched: kinematics holds on
implausible feedback, a fault here too until /kinematics/reset clears it); publishes
/task_trajectory (JointTrajectory ``x, y, phi, delta``: every /ee_trajectory forwarded with
the delta of each sample, and a replacement from ``lead_time`` ahead whenever delta's
schedule changes), /redundancy_manager/state (transient_local) and /diagnostics; calls
/trajectory_planner/continue (grant the vertex waited at) and
/trajectory_planner/pass_next_vertex (grant the next vertex not granted yet, in advance); a
refused grant is not asked again at once, an unanswered continue is sent again (the planner
refuses it unless waiting), an unanswered grant in advance is a fault (it is not
idempotent). While no kinematics node subscribes to /task_trajectory (state
``waiting_for_kinematics``) nothing is forwarded and a run does not start: what the manager
sent would go nowhere. On a fault
it holds the planner (/trajectory_planner/hold); ~/reset (Trigger) leaves the fault (see
PlanExecutor.reset) and resumes the planner. The state is republished at 10 Hz (a heartbeat
the planner watches). Parameter
``strategy`` (any name of rrr_redundancy.strategies.STRATEGIES except the offline-only
discrete_orientation) can be changed at any time: while idle at once, during a run at the
next vertex. The logic is
:class:`rrr_redundancy.runtime.executor.PlanExecutor`; its plans are computed in a worker
process (:mod:`rrr_redundancy.runtime.planning`), so that forwarding never waits for one.
Each /ee_trajectory and /joint_states is first judged by its size and its rate, unread
(:class:`rrr_redundancy.runtime.input_guard.InputGuard`, as kinematics does): one refused
there is not read, and an /ee_trajectory refused is a fault.
"""

from __future__ import annotations

import collections
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
import dataclasses
import math
import multiprocessing
import time

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Path
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from .common import (COMMANDED_END_QOS, FAULT_QOS, finite_list, LATCHED_QOS, ParamNode,
                     PATH_QOS, run, STREAM_QOS, TRAJECTORY_QOS)
from ..actuator import DeltaActuator
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.approach import ApproachLimits
from ..runtime.executor import check_strategy, compute, PlanExecutor, PlanResult
from ..runtime.joint_map import check_joint_names, JOINT_NAMES, JointReader
from ..runtime.messages import (joint_state_of, joint_values, to_ns, trajectory_bytes,
                                trajectory_from_vertices, trajectory_samples)
from ..runtime.planner import Chunk
from ..runtime.planning import worker_init
from ..strategies import StrategyOptions

#: a grant request unanswered after this long is sent again (s)
GRANT_TIMEOUT = 0.5
#: the node that takes /task_trajectory: no run starts without it
KINEMATICS = 'kinematics'
EE_NAMES = ('x', 'y', 'phi', 'motion_time')
#: the watchdogs', the retries' and the heartbeat's period (ns): 10 Hz; a tick that comes
#: two periods or more after the one before (after a long callback, or a stall) skips the
#: watchdogs once, so that what queued meanwhile is taken first
TIMER_PERIOD_NS = 100_000_000
TASK_NAMES = ('x', 'y', 'phi', 'delta')


class RedundancyManager(ParamNode):
    """Execute a redundancy strategy online, synchronized with the planner at the vertices."""

    def __init__(self, **kwargs):
        super().__init__('redundancy_manager', **kwargs)
        strategy = self.param('strategy', 'discrete', 'redundancy strategy (a name of '
                              'rrr_redundancy.strategies.STRATEGIES; discrete_orientation is '
                              'offline-only)', validator=check_strategy)
        path = self.param('mechanism_file', '', 'mechanism YAML ("" = installed default)',
                          read_only=True) or config_file('mechanism.yaml')
        v_max = self.param('v_max', 3.0, 'delta velocity limit (m/s)', 1e-3, 100.0,
                           read_only=True)
        a_max = self.param('a_max', 15.0, 'delta acceleration limit (m/s^2)', 1e-3, 1000.0,
                           read_only=True)
        det_hard = self.param('det_hard', 0.005, 'hard limit on |det A| for plans', 0.0, 1.0,
                              read_only=True)
        det_min = self.param('det_min', 0.01, 'discrete_on_demand: lambda_1,min on |det A|',
                             0.0, 1.0, read_only=True)
        gamma_max = self.param('gamma_max', 0.75e-3, 'discrete_on_demand: lambda_2,max on '
                               'gamma (m)', 0.0, 1.0, read_only=True)
        tol = self.param('settle_tolerance', 1e-4, 'delta settled when the measurement is '
                         'this close (m)', 1e-6, 0.1)
        vtol = self.param('settle_velocity_tolerance', 5e-3, '... and this slow (m/s)',
                          1e-6, 10.0)
        count = self.param('settle_count', 3, '... on this many measurements in a row',
                           1, 1000)
        timeout = self.param('settle_timeout', 5.0, 'fault if not settled after this (s)',
                             0.01, 600.0, tighten='down')
        state_timeout = self.param('state_timeout', 0.5, 'fault (and hold the planner) when '
                                   '/joint_states is silent this long during a run (s)',
                                   1e-3, 60.0, tighten='down')
        planner_timeout = self.param('planner_timeout', 0.5, 'fault when /ee_trajectory is '
                                     'silent this long during a run (s)', 1e-3, 60.0,
                                     tighten='down')
        kinematics_timeout = self.param(
            'kinematics_timeout', 0.25, 'fault when what kinematics sent to the controller '
            'ended this long before what was forwarded during a run (s): the robot stands',
            1e-3, 60.0, tighten='down')
        lead = self.param('lead_time', 0.045, "a change of delta's schedule starts this long "
                          'after now (s)', 1e-3, 1.0, read_only=True)
        self.joints = JointReader(self.param(
            'joint_names', list(JOINT_NAMES), "the test bed's names of theta_1, theta_2, theta_3, "
            'delta (in this order) in /joint_states', validator=check_joint_names,
            read_only=True))
        self.ee_guard, self.state_guard = self.input_guards(
            '/ee_trajectory', 'refused unread, a fault; the reset is refused while it lasts')
        approach = ApproachLimits(
            self.param('approach_speed', 0.05, 'the approach move to a start or a reset '
                       'pose: x, y and delta at most this fast (m/s)', 1e-4, 1.0,
                       tighten='down'),
            self.param('approach_angular_speed', 0.5, '... and phi (rad/s)', 1e-3, 10.0,
                       tighten='down'),
            self.param('approach_min_time', 0.5, 'the shortest approach (s)', 0.05, 60.0,
                       tighten='up'),
            tuple(self.param('approach_start_tolerance', list(ApproachLimits.start_tolerance),
                             'theta_1..3 (rad), delta (m): the measured positions this '
                             'close to the held ones; with nothing sent yet, no approach '
                             'this close to the start', validator=finite_list(4),
                             read_only=True)))
        self.mech = Mechanism.from_yaml(path)
        actuator = DeltaActuator.for_mechanism(self.mech, v_max=v_max, a_max=a_max)
        options = StrategyOptions(det_hard=det_hard, det_min=det_min, gamma_max=gamma_max)
        self.ex = PlanExecutor(self.mech, actuator, strategy, options, tol, vtol, count,
                               timeout, state_timeout, planner_timeout,
                               lead_ns=int(round(lead * 1e9)), clock=self.now_ns,
                               approach=approach, kinematics_timeout=kinematics_timeout)
        self.task_pub = self.create_publisher(JointTrajectory, 'task_trajectory',
                                              TRAJECTORY_QOS)
        self.ex.set_linked(False, self.now_ns())        # until kinematics is matched
        self.state_pub = self.create_publisher(String, '~/state', LATCHED_QOS)
        self.continue_client = self.create_client(Trigger, 'trajectory_planner/continue')
        self.pass_client = self.create_client(Trigger, 'trajectory_planner/pass_next_vertex')
        self.hold_client = self.create_client(SetBool, 'trajectory_planner/hold')
        self.create_service(Trigger, '~/reset', self.on_reset)
        self.hold_in_flight = None
        self.last_timer_ns = None
        self.create_subscription(Path, 'planned_vertices', self.on_vertices, PATH_QOS)
        self.create_subscription(JointTrajectory, 'ee_trajectory', self.on_ee_trajectory,
                                 TRAJECTORY_QOS, raw=True)
        self.create_subscription(String, 'trajectory_planner/state', self.on_planner_state,
                                 LATCHED_QOS)
        self.refused = self.received = self.published = 0
        self.create_subscription(JointState, 'joint_states', self.on_joints, STREAM_QOS,
                                 raw=True)
        self.create_subscription(JointState, 'kinematics/commanded_end',
                                 self.on_commanded_end, COMMANDED_END_QOS)
        self.create_subscription(String, 'kinematics/fault', self.on_kinematics_fault,
                                 FAULT_QOS)
        self.in_flight = None
        self.last_state = None
        self.logged = 0
        self.create_timer(TIMER_PERIOD_NS * 1e-9, self.on_timer)
        self.create_timer(1.0, self.publish_diagnostics)
        # planning runs in a worker process, off the data path (and off this process's GIL
        # and heap); the answers are polled by a timer that runs only while a plan is asked
        # for (the EventsExecutor has no guard conditions)
        self.planning = self.new_planning_pool()
        self.plans_out: collections.deque = collections.deque()
        self.asked_id = None
        self.plan_poll = self.create_timer(0.002, self.on_plan_poll)
        self.plan_poll.cancel()
        self.ready = True
        self.after_event()

    def on_plan_poll(self):
        """Hand the worker's answers to the executor."""
        while self.plans_out:
            self.ex.plan_done(self.plans_out.popleft(), self.now_ns())
        if self.ex.plan_request is None:
            self.plan_poll.cancel()
        self.after_event()

    def file_plan(self):
        """Give a new plan request of the executor to the worker."""
        req = self.ex.plan_request
        if req is not None and req.request_id != self.asked_id:
            self.asked_id = req.request_id
            cached = self.ex.cached_answer(req)
            if cached is not None:                 # answered at the next poll, as the worker
                self.plans_out.append(cached)
                self.plan_poll.reset()
                return
            try:
                future = self.planning.submit(compute, req)
            except BrokenProcessPool:              # the worker died: a new one
                self.planning = self.new_planning_pool()
                future = self.planning.submit(compute, req)
            future.add_done_callback(lambda f, i=req.request_id: self.plan_answered(f, i))
            self.plan_poll.reset()

    def plan_answered(self, future, request_id: int):
        """Keep the worker's answer for the poll (on the pool's thread: only a deque)."""
        try:
            self.plans_out.append(future.result())
        except Exception as exc:  # noqa: B902 - the worker process died or compute failed
            why = f'the planning worker failed: {exc!r}'
            self.plans_out.append(PlanResult(request_id, error=why))

    @staticmethod
    def new_planning_pool() -> ProcessPoolExecutor:
        """
        Return a pool of one spawned worker process (nothing of ROS is forked), started now.

        The worker's start (a Python with numpy, scipy and the strategies: about a second
        of CPU) happens here rather than at the first plan, where it would take a core
        from the node processes in the middle of a run.
        """
        pool = ProcessPoolExecutor(max_workers=1, initializer=worker_init,
                                   mp_context=multiprocessing.get_context('spawn'))
        pool.submit(int)
        return pool

    def destroy_node(self):
        """Stop the planning worker, then the node."""
        self.planning.shutdown(wait=False, cancel_futures=True)
        return super().destroy_node()

    def apply_parameters(self, params):
        """Switch the strategy (now if idle, at the next vertex during a run)."""
        for p in params:
            if p.name == 'strategy':
                ok, msg = self.ex.request_strategy(p.value)
                if not ok:
                    return msg
                self.after_event()
            elif p.name == 'settle_tolerance':
                self.ex.settle_tol = float(p.value)
            elif p.name == 'settle_velocity_tolerance':
                self.ex.settle_vel_tol = float(p.value)
            elif p.name == 'settle_count':
                self.ex.settle_count = int(p.value)
            elif p.name == 'settle_timeout':
                self.ex.settle_timeout = float(p.value)
            elif p.name == 'state_timeout':
                self.ex.state_timeout = float(p.value)
            elif p.name == 'planner_timeout':
                self.ex.planner_timeout = float(p.value)
            elif p.name == 'kinematics_timeout':
                self.ex.kinematics_timeout = float(p.value)
            elif p.name.startswith('approach_'):
                key = {'approach_speed': 'speed', 'approach_angular_speed': 'angular_speed',
                       'approach_min_time': 'min_time'}[p.name]
                self.ex.approach_limits = dataclasses.replace(self.ex.approach_limits,
                                                              **{key: float(p.value)})
        return None

    def on_vertices(self, msg: Path):
        """Rebuild the planned trajectory and plan on it."""
        try:
            traj = trajectory_from_vertices(msg)
        except ValueError as exc:
            self.get_logger().error(f'/planned_vertices refused: {exc}')
            return
        ok, text = self.ex.set_trajectory(traj)
        # one call site per severity: rclpy's logger refuses another severity at a call site
        if ok:
            self.get_logger().info(text)
        else:
            self.get_logger().warning(text)
        self.after_event()

    def on_ee_trajectory(self, msg: bytes):
        """Forward the planner's poses with their delta."""
        now = self.now_ns()
        self.received += 1
        why = self.ee_guard.admit(len(msg), self.steady_ns())
        try:
            if why:                               # (unread: too large, or a flood)
                raise ValueError(why)
            t, v = trajectory_samples(msg, EE_NAMES, now)
        except ValueError as exc:
            self.refused += 1
            self.get_logger().error(f'/ee_trajectory refused: {exc}',
                                    throttle_duration_sec=1.0)
            if why and self.ex.phase != 'fault':
                self.ex.on_input_fault(f'/ee_trajectory refused: {exc}', now)
                self.after_event()
            return
        self.publish_task(self.ex.on_chunk(Chunk(t, v[:, :3], v[:, 3]), now))
        self.after_event()

    def on_planner_state(self, msg: String):
        """Take the planner's state (a start, the end)."""
        self.ex.on_planner_state(msg.data, self.now_ns())
        self.after_event()

    def publish_task(self, task):
        """Publish a task trajectory (None: nothing)."""
        if task is None or len(task.t_ns) == 0:
            return
        self.published += 1
        self.task_pub.publish(trajectory_bytes(TASK_NAMES, task.t_ns,
                                               np.column_stack([task.pose, task.delta])))

    def on_joints(self, msg: bytes):
        """Take the measured delta, and the thetas (the JointState's bytes, by joint_names)."""
        now = self.now_ns()
        try:
            why = self.state_guard.admit(len(msg), self.steady_ns())
            if why:                               # (unread: too large, or a flood)
                raise ValueError(why)
            r = self.joints.read(joint_state_of(msg), now)
        except ValueError as exc:
            self.get_logger().error(f'/joint_states refused: {exc}', throttle_duration_sec=1.0)
            return
        # (a velocity the hardware does not give is derived, NaN until it can be: not settled)
        self.ex.on_measured(float(r.position[3]), float(r.velocity[3]), now,
                            positions=r.position)
        if self.ex.want_grant is not None or self.ex.want_resume or self.ex.dirty:
            self.after_event()      # (dirty: an approach ended, and a move was scheduled)

    def on_commanded_end(self, msg: JointState):
        """Take where the controller holds when its trajectory runs out (kinematics')."""
        if not msg.name and not msg.position:          # kinematics has sent nothing yet
            self.ex.on_commanded_end(None, to_ns(msg.header.stamp))
            return
        vals = joint_values(msg, JOINT_NAMES)
        if vals is not None:
            self.ex.on_commanded_end([vals[n][0] for n in JOINT_NAMES], to_ns(msg.header.stamp))

    def on_kinematics_fault(self, msg: String):
        """Fault (and hold) while kinematics holds on implausible feedback."""
        self.ex.on_kinematics_fault(msg.data)
        self.after_event()

    def on_timer(self):
        """Watchdogs; retry; heartbeat."""
        now = self.now_ns()
        if self.last_timer_ns is not None and now - self.last_timer_ns < 2 * TIMER_PERIOD_NS:
            self.ex.check_watchdogs(now)    # (after a long callback the queue drains first)
        self.last_timer_ns = now
        if not self.ex.linked or self.ex.phase in ('idle', 'done'):   # (a graph query)
            self.ex.set_linked(self.kinematics_subscribes(), now)
        self.after_event()
        self.state_pub.publish(String(data=self.ex.state))   # heartbeat for the planner

    def kinematics_subscribes(self) -> bool:
        """
        Return whether the kinematics node of this namespace takes /task_trajectory.

        By its name in the graph, and matched: a monitor or a recorder subscribed to the
        topic is not kinematics.
        """
        if self.task_pub.get_subscription_count() == 0:
            return False
        ns = self.get_namespace()
        return any(i.node_name == KINEMATICS and i.node_namespace == ns
                   for i in self.get_subscriptions_info_by_topic(self.task_pub.topic_name))

    def on_reset(self, request, response):
        """Leave a fault: the explicit restart (see PlanExecutor.reset), not in a flood."""
        flooded = self.ee_guard.flooding(self.steady_ns())
        response.success, response.message = (False, f'cannot reset: {flooded}') if flooded \
            else self.ex.reset(self.now_ns())
        if response.success:                 # (one call site per severity, as above)
            self.get_logger().info(f'reset: {response.message}')
        else:
            self.get_logger().warning(f'reset: {response.message}')
        self.after_event()
        return response

    def after_event(self):
        """Republish a changed schedule, publish the state, flush the log, send a grant."""
        if hasattr(self, 'planning'):
            self.file_plan()
        self.publish_task(self.ex.republish(self.now_ns()))
        while self.logged < len(self.ex.log):
            self.get_logger().info(self.ex.log[self.logged])
            self.logged += 1
        state = self.ex.state
        if state != self.last_state:
            self.last_state = state
            self.state_pub.publish(String(data=state))
        self.send_hold()
        v = self.ex.want_grant
        if self.in_flight is not None:
            client, future, sent, vertex, kind = self.in_flight
            if time.monotonic() - sent < GRANT_TIMEOUT:
                return
            client.remove_pending_request(future)
            self.in_flight = None
            if kind == 'pass':               # not idempotent: a retry could grant one more
                self.ex.grant_unanswered(vertex, GRANT_TIMEOUT)
                self.after_event()
                return
            self.get_logger().warning('continue unanswered; retrying')  # refused unless waiting
        kind = self.ex.grant_kind()
        if v is None:
            return
        client = self.continue_client if kind == 'continue' else self.pass_client
        if not client.service_is_ready():
            return
        future = client.call_async(Trigger.Request())
        self.in_flight = (client, future, time.monotonic(), v, kind)
        future.add_done_callback(lambda f, v=v: self.on_granted(f, v))

    def send_hold(self):
        """Ask the planner to hold (after a fault) or to resume (after a reset)."""
        if not (self.ex.want_hold or self.ex.want_resume):
            return
        if self.hold_in_flight is not None:
            future, sent = self.hold_in_flight
            if time.monotonic() - sent < GRANT_TIMEOUT:
                return
            self.hold_client.remove_pending_request(future)
            self.hold_in_flight = None
        if not self.hold_client.service_is_ready():
            return
        flag = bool(self.ex.want_hold)
        future = self.hold_client.call_async(SetBool.Request(data=flag))
        self.hold_in_flight = (future, time.monotonic())
        future.add_done_callback(lambda f, flag=flag: self.on_hold_answer(f, flag))

    def on_hold_answer(self, future, flag):
        """Handle the planner's answer to a hold or resume request."""
        if self.hold_in_flight is None or self.hold_in_flight[0] is not future:
            return
        self.hold_in_flight = None
        try:
            res = future.result()
        except Exception as exc:  # noqa: B902 - the service call failed
            self.get_logger().warning(f'hold {flag} failed: {exc}')
            return
        if flag and (res.success or 'cannot hold' in res.message or
                     'already held' in res.message):
            self.ex.planner_held(res.message)
        elif not flag and (res.success or 'not held' in res.message):
            self.ex.resumed()
        self.get_logger().info(f'planner hold {flag}: {res.message}')
        self.after_event()

    def on_granted(self, future, vertex):
        """Handle the planner's answer to a grant."""
        if self.in_flight is None or self.in_flight[1] is not future:
            return                                  # an abandoned request
        self.in_flight = None
        try:
            res = future.result()
        except Exception as exc:  # noqa: B902 - the service call failed
            self.ex.grant_failed(vertex, str(exc))
        else:
            if res.success:
                self.ex.granted_ok(vertex)
            else:
                self.ex.grant_failed(vertex, res.message)
        self.after_event()

    def publish_diagnostics(self):
        """Publish strategy, plan prediction, phase, measured delta."""
        ex = self.ex
        p = ex.prediction
        level = DiagnosticStatus.ERROR[0] if ex.phase == 'fault' else DiagnosticStatus.OK[0]
        self.publish_status(level, ex.state, {
            'strategy': ex.strategy, 'pending_strategy': ex.pending or '',
            'phase': ex.phase, 'delta_command_m': ex.delta_cmd,
            'delta_measured_m': ex.measured[0] if ex.measured else math.nan,
            'planned_switches': p.switches if p else '',
            'planned_reconfiguration_time_s': p.reconfiguration_time if p else '',
            'predicted_max_dxy_m': p.max_dxy if p else '',
            'predicted_max_dphi_rad': p.max_dphi if p else '',
            'predicted_min_abs_det_a': p.min_abs_det_a if p else '',
            'switches_done': ex.switches_done,
            'reconfiguration_time_done_s': ex.reconfiguration_time_done,
            'dropped_samples': ex.dropped_samples, 'refused_trajectories': self.refused,
            'refused_unread': f'{self.ee_guard.summary()} {self.state_guard.summary()}',
            'trajectories_received': self.received, 'trajectories_published': self.published,
            'task_subscribers': self.task_pub.get_subscription_count()})


def main(args=None):
    """Run the redundancy_manager node."""
    return run(RedundancyManager, args)


if __name__ == '__main__':
    raise SystemExit(main())
