"""
mock_driver: a stand-in for controller_manager with a JTC and a joint_state_broadcaster.

It simulates four actuators.
Subscribes ``/<controller>/joint_trajectory`` (trajectory_msgs/JointTrajectory), validated
and taken over as the JTC does (:mod:`rrr_redundancy.runtime.jtc`: a new trajectory
replaces the current one; from its arrival to its first point it is interpolated from the
last commanded state, ``interpolate_from_desired_state``), sampled at ``update_rate_hz``
(default 1 kHz, in batches of one /joint_states period) and followed by the actuators within
their limits (:class:`rrr_redundancy.runtime.mock.MockActuators`). Publishes /joint_states
(measured, quantized positions and velocities) at ``joint_states_rate_hz`` (100 Hz, the
broadcaster at the controller_manager's default update rate) in the shapes of a real
``joint_state_broadcaster`` when asked: the bed's names (``joint_names``, which its JTC
takes too), in any order and with extra joints at 0 (``broadcast_joints``), NaN velocities
(``velocity_interface: false``) and NaN efforts; /ee_pose_measured (local FK of
the measured positions from the previous pose, computed only while something subscribes),
/mechanism_markers and /diagnostics, with
the count of trajectories that arrived after their first point ("late") and their lead
times. Faults by parameters: fault_drop_commands, fault_command_delay, fault_stuck_joint, and
of the encoders: fault_frozen_encoder, fault_nan_position, fault_missing_joint.
"""

from __future__ import annotations

import collections
import math

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from .common import finite_list, ParamNode, run, STREAM_QOS, TRAJECTORY_QOS
from .markers import mechanism_markers
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.joint_map import check_joint_names
from ..runtime.jtc import ActiveTrajectory, GridSamples, to_controller_order, validate
from ..runtime.messages import as_arrays, FRAME, joint_state_bytes, pose_bytes
from ..runtime.mock import MeasuredPose, MockActuators, RESOLUTION
from ..runtime.trajectory_gate import JOINT_NAMES

#: how often (in updates) the driver asks whether /ee_pose_measured has a subscriber: the
#: forward kinematics of the measured positions runs only while one does (10 Hz at 100 Hz)
WATCH_PERIOD_UPDATES = 10


class MockDriver(ParamNode):
    """Simulated controller_manager + JTC + broadcaster with limits, quantization, faults."""

    def __init__(self, **kwargs):
        super().__init__('mock_driver', **kwargs)
        path = self.param('mechanism_file', '', 'mechanism YAML ("" = installed default)',
                          read_only=True) or config_file('mechanism.yaml')
        controller = self.param('controller', 'joint_trajectory_controller', 'name of the '
                                'simulated JTC: the trajectories come on /<controller>/'
                                'joint_trajectory', read_only=True)
        update = self.param('update_rate_hz', 1000.0, 'update rate (Hz) of the simulated '
                            'controller_manager: the trajectory is sampled at every update',
                            1.0, 10000.0, read_only=True)
        js_rate = self.param('joint_states_rate_hz', 100.0, '/joint_states rate (Hz); the '
                             'updates run in batches of one period', 1.0, 1000.0,
                             read_only=True)
        self.allow_moving_end = self.param(
            'allow_nonzero_velocity_at_trajectory_end', True, 'JTC parameter (its default is '
            'false; the suite sends chunks that end in motion)', read_only=True)
        self.from_desired = self.param(
            'interpolate_from_desired_state', True, 'JTC parameter: a new trajectory starts '
            'from the last command (true) or the measured state', read_only=True)
        pose0 = self.param('initial_pose', [0.39345, 0.66923, 0.0], 'pose (x m, y m, '
                           'phi rad) the actuators start at (IK): where the robot stands, '
                           'whatever it is commanded', validator=finite_list(3),
                           read_only=True)
        delta0 = self.param('initial_delta', 0.0, 'delta (m) at start', -1.0, 1.0,
                            read_only=True)
        turns = self.param('initial_theta', [0.0], 'theta_1..3 (rad) at start when they are '
                           'not the IK of initial_pose in (-pi, pi] but differ from it by '
                           'whole turns (multi-turn encoders; [0.0] = the IK)',
                           validator=lambda v: None if list(v) == [0.0] or (
                               len(v) == 3 and all(math.isfinite(x) for x in v)) else
                           'needs 3 finite angles, or [0.0]', read_only=True)
        v_max = self.param('v_max', [20.0, 20.0, 20.0, 3.0], 'velocity limits (rad/s, m/s)',
                           validator=finite_list(4), read_only=True)
        a_max = self.param('a_max_delta', 20.0, 'acceleration limit of delta (m/s^2): the '
                           "hardware's, above the 15 the strategies plan at, like kinematics' "
                           'gate',
                           0.01, 1000.0, read_only=True)
        lower = self.param('lower', [-2 * math.pi] * 3 + [-0.5], 'position limits, lower',
                           validator=finite_list(4), read_only=True)
        upper = self.param('upper', [2 * math.pi] * 3 + [0.5], 'position limits, upper',
                           validator=finite_list(4), read_only=True)
        res = self.param('resolution', list(RESOLUTION), 'quantization of the measured '
                         'positions (rad, m)', validator=finite_list(4), read_only=True)
        self.frame_id = self.param('frame_id', FRAME, 'frame of /ee_pose_measured and the '
                                   'markers', read_only=True)
        self.markers_rate = self.param('markers_rate_hz', 10.0, '/mechanism_markers rate '
                                       '(Hz), 0 = off', 0.0, 100.0, read_only=True)
        self.names = tuple(self.param(
            'joint_names', list(JOINT_NAMES), 'the names of theta_1, theta_2, theta_3, delta '
            '(in this order) in its JTC and in /joint_states', validator=check_joint_names,
            read_only=True))
        shown = list(self.param(
            'broadcast_joints', [''], "joint_state_broadcaster's names in /joint_states, in "
            'its order: every one of joint_names, and extra joints published at 0 ([""] = '
            'joint_names)', read_only=True,
            validator=lambda v: None if list(v) == [''] or (
                set(self.names) <= set(v) and len(set(v)) == len(v) and all(v)) else
            f'must hold every one of joint_names {list(self.names)} once, got {list(v)}'))
        velocity = self.param('velocity_interface', True, 'the hardware exports velocity '
                              '(false: NaN velocities, as joint_state_broadcaster writes)',
                              read_only=True)
        self.param('fault_drop_commands', False, 'ignore every trajectory')
        self.param('fault_command_delay', 0.0, 'take trajectories over this late (s)', 0.0,
                   10.0)
        joint = (lambda v: None if v in ('',) + JOINT_NAMES else
                 f'must be "" or one of {list(JOINT_NAMES)}')
        self.param('fault_stuck_joint', '', 'freeze this actuator ("" = none)',
                   validator=joint)
        self.param('fault_frozen_encoder', '', 'freeze the reading of this actuator while it '
                   'moves ("" = none)', validator=joint)
        self.param('fault_nan_position', '', 'publish NaN as the position of this actuator '
                   '("" = none)', validator=joint)
        self.param('fault_missing_joint', '', 'leave this actuator out of /joint_states '
                   '("" = none)', validator=joint)
        self.mech = Mechanism.from_yaml(path)
        theta0, ok = self.mech.inverse_kinematics(pose0, delta0)
        if not ok.all():
            raise ValueError(f'initial_pose {pose0} is unreachable at delta {delta0}')
        if list(turns) != [0.0]:
            off = (np.asarray(turns) - theta0) / (2 * math.pi)
            if np.any(np.abs(off - np.round(off)) > 1e-6):
                raise ValueError(f'parameter initial_theta = {list(turns)}: not the IK of '
                                 f'initial_pose {list(theta0)} plus whole turns')
            theta0 = np.asarray(turns, dtype=float)
        self.act = MockActuators([*theta0, delta0], lower, upper, v_max, a_max, res)
        self.jtc = ActiveTrajectory(self.names)
        self.samples = None                    # the active trajectory at the coming ticks
        self.steps = None                      # and which of them the actuators take exactly
        self.shown = tuple(self.names if shown == [''] else shown)
        self.shown_index = np.array([self.names.index(n) if n in self.names else -1
                                     for n in self.shown])
        self.velocity = bool(velocity)
        self.period_ns = int(round(1e9 / update))
        self.dt = self.period_ns * 1e-9
        self.tick_ns = None                    # last update tick simulated
        self.command = np.array(self.act.pos)  # last commanded state (JTC desired)
        self.command_vel = np.zeros(4)
        self.command_acc = np.zeros(4)
        self.pending = collections.deque()     # (take-over time, TrajectoryArrays)
        self.drop = False
        self.delay_ns = 0
        self.encoder = {}                      # fault -> actuator index (the feedback faults)
        self.frozen_value = None               # the reading the frozen encoder keeps
        self.tracker = MeasuredPose(self.mech, self.act.measured(), pose0)   # FK follower
        self.updates = 0
        self.pose_watched = False              # /ee_pose_measured has a subscriber
        self.stats_reset()
        self.js_pub = self.create_publisher(JointState, 'joint_states', STREAM_QOS)
        self.pose_pub = self.create_publisher(PoseStamped, 'ee_pose_measured', STREAM_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, 'mechanism_markers', 1)
        self.create_subscription(JointTrajectory, f'{controller}/joint_trajectory',
                                 self.on_trajectory, TRAJECTORY_QOS, raw=True)
        self.create_timer(1.0 / js_rate, self.on_update)
        self.markers_timer = None              # while /mechanism_markers is watched
        self.create_timer(1.0, self.publish_diagnostics)
        self.create_service(Trigger, '~/reset_statistics', self.on_reset)
        self.apply_parameters([self.get_parameter(n) for n in (
            'fault_drop_commands', 'fault_command_delay', 'fault_stuck_joint',
            'fault_frozen_encoder', 'fault_nan_position', 'fault_missing_joint')])
        self.ready = True

    def joint_state(self, q, stamp_ns: int) -> bytes:
        """Return /joint_states of positions ``q`` (4,) in the broadcaster's shape."""
        q = self.read_encoders(q)
        i = self.shown_index
        pos = np.where(i >= 0, q[i], 0.0)
        vel = np.where(i >= 0, self.act.vel[i], 0.0) if self.velocity else \
            np.full(len(i), math.nan)
        names = self.shown
        if 'fault_missing_joint' in self.encoder:
            keep = i != self.encoder['fault_missing_joint']
            names = tuple(n for n, k in zip(names, keep) if k)
            pos, vel, i = pos[keep], vel[keep], i[keep]
        if names == self.names and self.velocity:
            return joint_state_bytes(self.names, pos, vel, stamp_ns)
        return joint_state_bytes(names, pos, vel, stamp_ns,
                                 efforts=np.full(len(i), math.nan))

    def read_encoders(self, q) -> np.ndarray:
        """Return the readings of positions ``q`` (4,) under the encoder faults."""
        if not self.encoder:
            return np.asarray(q)
        q = np.array(q, dtype=float)
        j = self.encoder.get('fault_frozen_encoder')
        if j is not None:
            if self.frozen_value is None:
                self.frozen_value = float(q[j])
            q[j] = self.frozen_value
        j = self.encoder.get('fault_nan_position')
        if j is not None:
            q[j] = math.nan
        return q

    def stats_reset(self):
        """Reset the counters and the lead-time statistics."""
        self.received = self.accepted = self.late = 0
        self.rejected = 0
        self.last_rejection = ''
        self.leads = collections.deque(maxlen=100000)     # ms, arrival to first point

    def apply_parameters(self, params):
        """Apply the fault parameters."""
        for p in params:
            if p.name == 'fault_drop_commands':
                self.drop = bool(p.value)
            elif p.name == 'fault_command_delay':
                self.delay_ns = int(float(p.value) * 1e9)
            elif p.name == 'fault_stuck_joint':
                self.act.set_stuck(p.value)
            elif p.name in ('fault_frozen_encoder', 'fault_nan_position',
                            'fault_missing_joint'):
                if p.value:                # (the suite's name: its index in joint_names)
                    self.encoder[p.name] = JOINT_NAMES.index(p.value)
                else:
                    self.encoder.pop(p.name, None)
                if p.name == 'fault_frozen_encoder':
                    self.frozen_value = None
        return None

    def on_reset(self, request, response):
        """Reset the statistics and counters."""
        self.stats_reset()
        self.act.limit_events = 0
        response.success, response.message = True, 'statistics reset'
        return response

    def on_trajectory(self, msg: JointTrajectory):
        """Validate a trajectory as the JTC does and queue its take-over."""
        now = self.now_ns()
        self.received += 1
        if self.drop:
            return
        try:
            traj = as_arrays(msg)
            why = validate(traj, self.names, now, self.allow_moving_end)
        except ValueError as exc:
            why = str(exc)
        if why:
            self.rejected += 1
            self.last_rejection = why
            self.get_logger().error(f'trajectory rejected: {why}', throttle_duration_sec=1.0)
            return
        traj = to_controller_order(traj, self.names)
        first = (traj.stamp_ns or now) + int(traj.time_from_start_ns[0])
        lead = (first - now) * 1e-6
        self.leads.append(lead)
        if lead < 0.0:
            self.late += 1
        self.accepted += 1
        self.pending.append((now + self.delay_ns, traj))

    def on_update(self):
        """Run the updates since the last batch, then publish the measurements."""
        now = self.now_ns()
        last = self.tick_ns if self.tick_ns is not None else \
            (now // self.period_ns - 1) * self.period_ns     # ticks on the period's grid
        ticks = np.arange(last + self.period_ns, now + 1, self.period_ns, dtype=np.int64)
        if len(ticks) > 1000:                       # stalled: no catching up beyond 1 s
            ticks = ticks[-1000:]
        out = []
        start = 0
        while start < len(ticks):
            end = len(ticks)
            if self.pending:
                take = max(int(np.searchsorted(ticks, self.pending[0][0], side='left')), start)
                if take == start:
                    self._take_over(int(ticks[start]))
                    continue
                end = min(end, take)
            out.append(self._follow(ticks[start:end]))
            start = end
        if len(ticks):
            self.tick_ns = int(ticks[-1])
        q = self.act.measured()
        stamp = self.tick_ns if self.tick_ns is not None else now   # the update measured
        self.js_pub.publish(self.joint_state(q, stamp))
        if self.updates % WATCH_PERIOD_UPDATES == 0:    # (a graph query: not at every update)
            self.pose_watched = self.pose_pub.get_subscription_count() > 0
            self.watch_markers()
        self.updates += 1
        if self.pose_watched:             # for people and tests: the FK only while watched
            pose = self.tracker.update(q)
            if pose is not None:
                self.pose_pub.publish(pose_bytes(pose, stamp, self.frame_id))

    def _take_over(self, tick_ns: int):
        _, traj = self.pending.popleft()
        prev = self.tick_ns if self.tick_ns is not None else tick_ns - self.period_ns
        if self.from_desired:
            state = (self.command, self.command_vel, self.command_acc)
        else:
            state = (self.act.pos, self.act.vel, np.zeros(4))
        self.jtc.replace(traj, tick_ns, *state, state_time_ns=prev)
        self.samples = GridSamples(self.jtc, tick_ns, self.period_ns)   # the coming ticks
        self.steps = self.act.path_steps(self.dt, self.samples.samples.positions)

    def _follow(self, ticks):
        """Command the active trajectory at ``ticks`` and move the actuators."""
        if not self.jtc.has_trajectory or len(ticks) == 0:
            self.act.advance(self.dt, np.repeat(self.command[None, :], len(ticks), axis=0))
            return
        i0 = self.samples.index(ticks)
        if i0 is not None and self.act.follow(self.steps, i0, len(ticks)):
            s, last = self.samples.samples, i0 + len(ticks) - 1      # (checked at take-over)
            self.command = s.positions[last].copy()
            v, a = s.velocities[last], s.accelerations[last]
        else:
            s = self.samples.take(ticks)
            pos = np.where(s.valid[:, None], s.positions, self.command)
            self.act.advance(self.dt, pos)          # (position-controlled: see advance)
            self.command = pos[-1].copy()
            v, a = s.velocities[-1], s.accelerations[-1]     # NaN: not in the trajectory
        self.command_vel = np.where(np.isfinite(v), v, 0.0)
        self.command_acc = np.where(np.isfinite(a), a, 0.0)
        self.tick_ns = int(ticks[-1])

    def watch_markers(self):
        """
        Run the markers' timer only while /mechanism_markers has a subscriber.

        A timer costs its wakes even when it builds nothing (benchmarks/bench_rclpy.py).
        """
        watched = self.markers_rate > 0.0 and self.marker_pub.get_subscription_count() > 0
        if watched and self.markers_timer is None:
            self.markers_timer = self.create_timer(1.0 / self.markers_rate,
                                                   self.publish_markers)
        elif not watched and self.markers_timer is not None:
            self.destroy_timer(self.markers_timer)
            self.markers_timer = None

    def publish_markers(self):
        """Publish links, platform, rail and carriage, coloured by closeness to type 2."""
        q = self.act.measured()
        self.tracker.update(q)            # (followed from where it was last watched)
        self.marker_pub.publish(mechanism_markers(self.mech, q, self.tracker.pose,
                                                  self.now_ns(), self.frame_id))

    def publish_diagnostics(self):
        """Publish the driver's diagnostics."""
        a = self.act
        level = DiagnosticStatus.OK[0]
        msg = 'ok'
        if a.stuck is not None or self.drop or self.delay_ns > 0:
            level, msg = DiagnosticStatus.WARN[0], 'fault injected'
        leads = np.sort(np.array(self.leads)) if self.leads else None

        def pct(q):
            return float(leads[min(int(q * len(leads)), len(leads) - 1)]) \
                if leads is not None else math.nan
        self.publish_status(level, msg, {
            'trajectories_received': self.received, 'trajectories_accepted': self.accepted,
            'trajectories_rejected': self.rejected, 'last_rejection': self.last_rejection,
            'late': self.late, 'lead_ms_p1': pct(0.01), 'lead_ms_p50': pct(0.5),
            'lead_ms_min': float(leads[0]) if leads is not None else math.nan,
            'limit_events': a.limit_events, 'fk_failures': self.tracker.failures,
            'fault_drop_commands': self.drop, 'fault_command_delay': self.delay_ns * 1e-9,
            'fault_stuck_joint': '' if a.stuck is None else JOINT_NAMES[a.stuck],
            'positions': [round(v, 9) for v in a.measured().tolist()]})


def main(args=None):
    """Run the mock_driver node."""
    return run(MockDriver, args)


if __name__ == '__main__':
    raise SystemExit(main())
