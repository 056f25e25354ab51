"""
trajectory_planner: loads a trajectory, publishes the planned path and its poses ahead.

Topics: /planned_path and /planned_vertices (nav_msgs/Path, transient_local),
/ee_trajectory (trajectory_msgs/JointTrajectory ``x, y, phi, motion_time``: the committed
poses from ``lead_time`` to ``preview_horizon`` ahead, every ``sample_period``, published at
``publish_rate_hz`` and at once after every command, which replaces the future from its
splice on), /ee_pose_setpoint (PoseStamped, the pose in effect at ``monitor_rate_hz``),
/trajectory_planner/state (std_msgs/String, transient_local), /diagnostics. Subscribes
/redundancy_manager/state:
with the vertex handshake, a silent manager (manager_timeout) or one in fault holds the
motion. Services: ~/start (Trigger), ~/hold
(SetBool), ~/continue (Trigger: grant the vertex waited at), ~/pass_next_vertex (Trigger:
grant the next vertex in advance while running).
The logic is :class:`rrr_redundancy.runtime.planner.PlannerCore`.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import numpy as np
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from .common import (LATCHED_QOS, MAX_CHUNK_SAMPLES, ParamNode, PATH_QOS, run, STREAM_QOS,
                     TRAJECTORY_QOS)
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.messages import FRAME, path_msg, pose_bytes, trajectory_bytes, vertices_msg
from ..runtime.planner import DONE, IDLE, PlannerCore, sample_path, unreachable
from ..runtime.watchdog import Watchdog
from ..trajectories import load_trajectories

#: the joints of /ee_trajectory
EE_NAMES = ('x', 'y', 'phi', 'motion_time')
TIMING = ('sample_period', 'lead_time', 'preview_horizon', 'publish_rate_hz',
          'monitor_rate_hz')
RELOAD = ('trajectories_file', 'trajectory', 'phi', 'duration')


class TrajectoryPlanner(ParamNode):
    """Stream a polygonal trajectory with a vertex handshake and hold/resume."""

    def __init__(self, **kwargs):
        super().__init__('trajectory_planner', **kwargs)
        mech_path = self.param('mechanism_file', '', 'mechanism YAML ("" = the installed '
                               'config/mechanism.yaml): a trajectory must be reachable',
                               read_only=True) or config_file('mechanism.yaml')
        self.mech = Mechanism.from_yaml(mech_path)
        self.param('trajectories_file', '', 'trajectories YAML ("" = the installed '
                   'config/trajectories.yaml)')
        self.param('trajectory', 't_I', 'name of the trajectory in the file')
        self.param('phi', 0.0, 'end-effector orientation (rad) for every segment',
                   -math.pi, math.pi)
        self.param('duration', 1.5, 'total motion time (s), reconfigurations excluded',
                   0.05, 600.0)
        self.param('sample_period', 0.001, 'time (s) between the samples of /ee_trajectory',
                   1e-4, 0.1)
        self.param('lead_time', 0.045, 'a command changes the motion from this long after '
                   'now (s): its replacement must reach every node before', 1e-3, 1.0)
        self.param('preview_horizon', 0.6, 'how far ahead (s) the motion is committed and '
                   'published', 0.01, 10.0)
        self.param('publish_rate_hz', 5.0, 'rate (Hz) of /ee_trajectory without commands (at '
                   'most half the 50 a second the nodes downstream take: the commands and '
                   "the manager's replacements come besides)", 0.1, 25.0)
        self.param('monitor_rate_hz', 100.0, 'rate (Hz) of /ee_pose_setpoint', 1.0, 1000.0)
        self.param('vertex_handshake', True, 'wait at every vertex until granted through '
                   '~/continue (the redundancy manager does it)')
        self.param('hold_ramp_time', 0.2, 'time (s) of the hold/resume ramp of the motion '
                   'clock', 0.0, 10.0)
        self.param('path_dt', 0.01, 'sampling step (s) of /planned_path', 1e-3, 1.0)
        self.frame_id = self.param('frame_id', FRAME, 'frame of /planned_path, '
                                   '/planned_vertices and /ee_pose_setpoint', read_only=True)
        self.manager_dog = Watchdog(self.param(
            'manager_timeout', 0.5, 'with vertex_handshake: hold when /redundancy_manager/'
            'state (a 10 Hz heartbeat) is silent this long or shows a fault (s)',
            0.25, 60.0, tighten='down'))
        self.pose_pub = self.create_publisher(PoseStamped, 'ee_pose_setpoint', STREAM_QOS)
        self.traj_pub = self.create_publisher(JointTrajectory, 'ee_trajectory',
                                              TRAJECTORY_QOS)
        self.state_pub = self.create_publisher(String, '~/state', LATCHED_QOS)
        self.path_pub = self.create_publisher(Path, 'planned_path', PATH_QOS)
        self.vertices_pub = self.create_publisher(Path, 'planned_vertices', PATH_QOS)
        self.create_service(Trigger, '~/start', self.on_start)
        self.create_service(SetBool, '~/hold', self.on_hold)
        self.create_service(Trigger, '~/continue', self.on_continue)
        self.create_service(Trigger, '~/pass_next_vertex', self.on_pass_next)
        self.core = None
        self.timer = None
        self.monitor_ns = 0
        self.last_state = None
        self.last_monitor = None
        self.next_publish = 0
        self.published = 0
        self.samples = 0
        self.load(self.values())
        self.start_timer(self.get_parameter('monitor_rate_hz').value)
        self.create_subscription(String, 'redundancy_manager/state', self.on_manager_state,
                                 LATCHED_QOS)
        self.manager_state = ''
        self.manager_hold = ''        # the reason of the current episode ('' = none)
        self.manager_held = False     # this node held the motion for it
        self.create_steady_timer(0.1, self.check_manager)
        self.create_timer(1.0, self.publish_diagnostics)
        self.ready = True

    def values(self, changes=None):
        """Return the current parameter values, with ``changes`` (a list) applied."""
        v = {n: self.get_parameter(n).value for n in
             RELOAD + TIMING + ('vertex_handshake', 'hold_ramp_time', 'path_dt')}
        for p in changes or ():
            v[p.name] = p.value
        return v

    def load(self, v):
        """Load the trajectory, make a new core and publish the path (raises ValueError)."""
        path = v['trajectories_file'] or config_file('trajectories.yaml')
        trajs = load_trajectories(path, phi=v['phi'], duration=v['duration'],
                                  names=[v['trajectory']])
        traj = trajs[v['trajectory']]
        why = unreachable(self.mech, traj, v['path_dt'])
        if why:
            raise ValueError(f'{path}: trajectory {traj.name!r} {why}')
        dt_ns = int(round(v['sample_period'] * 1e9))
        if v['preview_horizon'] / v['sample_period'] > MAX_CHUNK_SAMPLES:
            raise ValueError(f"preview_horizon {v['preview_horizon']:g} s over sample_period "
                             f"{v['sample_period']:g} s makes chunks of more than "
                             f'{MAX_CHUNK_SAMPLES} samples, more than the nodes downstream '
                             f'read (max_message_bytes)')
        core = PlannerCore(traj, dt_ns, v['vertex_handshake'], v['hold_ramp_time'],
                           int(round(v['lead_time'] * 1e9)),
                           int(round(v['preview_horizon'] * 1e9)))
        self.core = core
        now = self.now_ns()
        t, poses = sample_path(traj, v['path_dt'])
        self.path_pub.publish(path_msg(t, poses, now, self.frame_id))
        self.vertices_pub.publish(vertices_msg(traj, now, self.frame_id))
        self.get_logger().info(f'loaded {traj!r} from {path}: segments of '
                               f'{traj.durations.tolist()} s; /planned_path published')
        self.publish_state(force=True)

    def start_timer(self, rate_hz):
        """(Re)create the tick timer; :meth:`schedule` sets when it fires next."""
        if self.timer is not None:
            self.destroy_timer(self.timer)
        self.monitor_ns = int(round(1e9 / rate_hz))
        self.timer = self.create_timer(1.0 / rate_hz, self.on_tick)

    def apply_parameters(self, params):
        """Refuse changes during a run; reload the trajectory or the timer when idle."""
        for p in params:
            if p.name == 'manager_timeout':
                self.manager_dog.timeout = float(p.value)
        if all(p.name == 'manager_timeout' for p in params):
            return None
        now = self.now_ns()
        if self.core.phase_ahead(now) not in (IDLE, DONE):
            return f'cannot change {[p.name for p in params]} while the planner is ' \
                   f'{self.core.state_at(now)}'
        v = self.values(params)
        if v['preview_horizon'] <= v['lead_time']:
            return f'preview_horizon ({v["preview_horizon"]} s) must be longer than ' \
                   f'lead_time ({v["lead_time"]} s)'
        try:
            self.load(v)
        except (ValueError, OSError) as exc:
            return str(exc)
        if any(p.name == 'monitor_rate_hz' for p in params):
            self.start_timer(v['monitor_rate_hz'])
        return None

    def publish_state(self, force=False):
        """Publish the state string (of the sample in effect) when it changed."""
        state = self.core.state_at(self.now_ns())
        if force or state != self.last_state:
            self.last_state = state
            self.state_pub.publish(String(data=state))

    def publish_trajectory(self, now=None):
        """Publish the committed future from the lead time on (a replacement downstream)."""
        now = self.now_ns() if now is None else now
        c = self.core.chunk(now)
        if len(c.t_ns) == 0:
            return
        self.traj_pub.publish(trajectory_bytes(EE_NAMES, c.t_ns,
                                               np.column_stack([c.pose, c.tau])))
        self.published += 1
        self.samples += len(c.t_ns)
        period = 1e9 / self.get_parameter('publish_rate_hz').value
        self.next_publish = now + int(period)

    def on_tick(self):
        """Publish /ee_trajectory when due, the state when it changed, and the pose watched."""
        now = self.now_ns()
        if now >= self.next_publish:
            self.publish_trajectory(now)
        if self.pose_pub.get_subscription_count():        # a stream for people and tests
            t, pose, _, _ = self.core.sample_at(now)
            if t != self.last_monitor:
                self.last_monitor = t
                self.pose_pub.publish(pose_bytes(pose, t, self.frame_id))
        self.publish_state()
        self.schedule(now)

    def schedule(self, now: int):
        """
        Set the tick to the next thing due: a publication, a change of state, a pose.

        The pose in effect goes out at ``monitor_rate_hz`` only while /ee_pose_setpoint has
        a subscriber (checked at every tick, so within a publication period of one
        coming); otherwise the node sleeps until the next change of its state in the
        committed future, or the next publication. A timer at 100 Hz that does nothing
        costs a process about 2 % of a core here (benchmarks/bench_rclpy.py).
        """
        wake = self.next_publish
        change = self.core.next_state_change(now)
        if change is not None:
            wake = min(wake, change)
        if self.pose_pub.get_subscription_count():
            wake = min(wake, now + self.monitor_ns)
        period = max(int(wake - now), 1_000_000)
        if period != self.timer.timer_period_ns:
            self.timer.timer_period_ns = period
        self.timer.reset()

    def command(self, result):
        """Publish the replacement after an accepted command; return ``result``."""
        if result[0]:
            now = self.now_ns()
            self.publish_trajectory(now)
            self.publish_state()
            self.schedule(now)
        return result

    def on_manager_state(self, msg: String):
        """Feed the manager watchdog."""
        self.manager_dog.feed(self.steady_ns())      # (a watchdog ages on the steady clock)
        self.manager_state = msg.data

    def check_manager(self):
        """
        Hold when the manager falls silent or into a fault while the trajectory runs.

        Edge-triggered: once per episode, so that an explicit resume (the manager's reset,
        or an operator's ~/hold false) is not overridden while the fault state still shows.
        A hold for a silent manager is resumed when its heartbeat comes back executing the
        run (approaching, planning, moving, reconfiguring, settling); while it comes back
        showing idle or done (it was busy and has not seen the run yet) the hold waits for
        that. If it comes
        back in a fault (a restarted manager faults when it finds the planner in a run), the
        episode becomes the fault's: only its reset resumes. Phase and hold are read at the
        end of the committed future: what the commands already sent will make them.
        """
        core = self.core
        now = self.now_ns()
        why = ''
        steady = self.steady_ns()
        if self.manager_dog.expired(steady):
            why = f'no /redundancy_manager/state for {self.manager_dog.age(steady):.3f} s'
        elif self.manager_state.startswith('fault'):
            why = f'the redundancy manager is in {self.manager_state.split(" |")[0]}'
        silent = self.manager_hold.startswith('no /redundancy')
        if not why:
            running = self.manager_state.split(' ')[0] in (
                'approaching', 'planning', 'moving', 'reconfiguring', 'settling')
            if self.manager_held and silent and core.held_ahead(now):
                if not running:
                    return                   # back, but not executing the run yet: wait
                _, text = self.command(core.hold(False, now))   # only late, not in fault
                self.get_logger().warning(f'the redundancy manager is back ('
                                          f'{self.manager_state.split(" strategy=")[0]}): '
                                          f'resume ({text})')
            self.manager_hold, self.manager_held = '', False
            return
        if silent and not why.startswith('no /redundancy'):
            self.manager_hold = why           # back in a fault: its reset resumes, not us
        if self.manager_hold:
            return                    # this episode is handled (held, or already held)
        self.manager_hold = why
        if not core.handshake or core.phase_ahead(now) in (IDLE, DONE) or core.held_ahead(now):
            return
        _, text = self.command(core.hold(True, now))
        self.manager_held = True
        self.get_logger().error(f'{why}: hold ({text})')
        self.publish_status(DiagnosticStatus.ERROR[0], f'{why}: held',
                            {'state': core.state_at(now)})

    def on_start(self, request, response):
        """
        Start the loaded trajectory.

        A manager episode that began before the start, with nothing to hold then, is
        judged again for the run: a start while the manager is silent or in a fault holds.
        """
        response.success, response.message = self.command(self.core.start(self.now_ns()))
        if response.success and not self.manager_held:
            self.manager_hold = ''
        self.get_logger().info(f'start: {response.message}')
        return response

    def on_hold(self, request, response):
        """Hold (true) or resume (false)."""
        response.success, response.message = self.command(
            self.core.hold(bool(request.data), self.now_ns()))
        self.get_logger().info(f'hold {request.data}: {response.message}')
        return response

    def on_continue(self, request, response):
        """Grant the vertex waited at."""
        response.success, response.message = self.command(self.core.continue_(self.now_ns()))
        return response

    def on_pass_next(self, request, response):
        """Grant the next vertex in advance."""
        response.success, response.message = self.command(self.core.pass_next(self.now_ns()))
        return response

    def publish_diagnostics(self):
        """Publish the planner's diagnostics: ERROR while a manager episode lasts, else OK."""
        now = self.now_ns()
        _, _, tau, state = self.core.sample_at(now)
        traj = self.core.trajectory
        level, message = DiagnosticStatus.OK[0], state
        if self.manager_hold:       # until the manager is back executing (or its reset)
            level = DiagnosticStatus.ERROR[0]
            message = f'{self.manager_hold}: held' if self.manager_held else self.manager_hold
        self.publish_status(level, message, {
            'state': state, 'trajectory': traj.name, 'duration_s': traj.duration,
            'motion_time_s': tau, 'trajectories_published': self.published,
            'samples_published': self.samples,
            'committed_until_ns': int(self.core.fut.t_ns[-1]),
            'vertex_handshake': self.core.handshake})


def main(args=None):
    """Run the trajectory_planner node."""
    return run(TrajectoryPlanner, args)


if __name__ == '__main__':
    raise SystemExit(main())
