"""
trajectory_planner: loads a trajectory, publishes the planned path, streams pose setpoints.

Topics: /planned_path and /planned_vertices (nav_msgs/Path, transient_local),
/ee_pose_setpoint (PoseStamped at rate_hz), /trajectory_planner/clock (sensor_msgs/
TimeReference: the motion clock of every setpoint, same stamp), /trajectory_planner/state
(std_msgs/String, transient_local), /diagnostics. Subscribes /redundancy_manager/state:
with the vertex handshake, a silent manager (manager_timeout) or one in fault holds the
motion. Services: ~/start (Trigger), ~/hold
(SetBool), ~/continue (Trigger: grant the vertex waited at), ~/pass_next_vertex (Trigger:
grant the next vertex in advance while running).
The logic is :class:`rrr_redundancy.runtime.planner.PlannerCore`.
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import TimeReference
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger

from .common import LATCHED_QOS, ParamNode, PATH_QOS, run, STREAM_QOS
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.gates import Watchdog
from ..runtime.messages import from_ns, path_msg, pose_stamped, vertices_msg
from ..runtime.planner import DONE, IDLE, PlannerCore, sample_path, unreachable
from ..trajectories import load_trajectories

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
        self.param('rate_hz', 500.0, 'setpoint rate (Hz); should divide the 10 ms time '
                   'quantum of the segment durations', 1.0, 2000.0)
        self.param('vertex_handshake', True, 'wait at every vertex until granted through '
                   '~/continue (the redundancy manager does it)')
        self.param('hold_ramp_time', 0.2, 'time (s) of the hold/resume ramp of the motion '
                   'clock', 0.0, 10.0)
        self.param('path_dt', 0.01, 'sampling step (s) of /planned_path', 1e-3, 1.0)
        self.manager_dog = Watchdog(self.param(
            'manager_timeout', 0.5, 'with vertex_handshake: hold when /redundancy_manager/'
            'state (a 20 Hz heartbeat) is silent this long or shows a fault (s)',
            1e-3, 60.0))
        self.pose_pub = self.create_publisher(PoseStamped, '/ee_pose_setpoint', STREAM_QOS)
        self.clock_pub = self.create_publisher(TimeReference, '~/clock', STREAM_QOS)
        self.state_pub = self.create_publisher(String, '~/state', LATCHED_QOS)
        self.path_pub = self.create_publisher(Path, '/planned_path', PATH_QOS)
        self.vertices_pub = self.create_publisher(Path, '/planned_vertices', PATH_QOS)
        self.create_service(Trigger, '~/start', self.on_start)
        self.create_service(SetBool, '~/hold', self.on_hold)
        self.create_service(Trigger, '~/continue', self.on_continue)
        self.create_service(Trigger, '~/pass_next_vertex', self.on_pass_next)
        self.core = None
        self.timer = None
        self.last_state = None
        self.last_tick = None
        self.ticks = 0
        self.last_stamp = 0      # of the last setpoint (ns)
        self.tick_times = []
        self.load(self.values())
        self.start_timer(self.get_parameter('rate_hz').value)
        self.create_subscription(String, '/redundancy_manager/state', self.on_manager_state,
                                 LATCHED_QOS)
        self.manager_state = ''
        self.manager_hold = ''        # the reason of the current episode ('' = none)
        self.manager_held = False     # this node held the motion for it
        self.create_timer(0.05, self.check_manager)
        self.create_timer(1.0, self.publish_diagnostics)
        self.ready = True

    def values(self, changes=None):
        """Return the current parameter values, with ``changes`` (a list) applied."""
        v = {n: self.get_parameter(n).value for n in
             RELOAD + ('rate_hz', 'vertex_handshake', 'hold_ramp_time', 'path_dt')}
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
        core = PlannerCore(traj, 1.0 / v['rate_hz'], v['vertex_handshake'],
                           v['hold_ramp_time'])
        self.core = core
        now = self.now_ns()
        t, poses = sample_path(traj, v['path_dt'])
        self.path_pub.publish(path_msg(t, poses, now))
        self.vertices_pub.publish(vertices_msg(traj, now))
        self.get_logger().info(f'loaded {traj!r} from {path}: segments of '
                               f'{traj.durations.tolist()} s; /planned_path published')
        self.publish_state(force=True)

    def start_timer(self, rate_hz):
        """(Re)create the stream timer."""
        if self.timer is not None:
            self.destroy_timer(self.timer)
        self.timer = self.create_timer(1.0 / rate_hz, self.on_tick)

    def apply_parameters(self, params):
        """Refuse changes during a run; reload the trajectory or the timer when idle."""
        for p in params:
            if p.name == 'manager_timeout':
                self.manager_dog.timeout = float(p.value)
        if all(p.name == 'manager_timeout' for p in params):
            return None
        idle = self.core.phase in (IDLE, DONE)
        if not idle:
            return f'cannot change {[p.name for p in params]} while the planner is ' \
                   f'{self.core.state}'
        v = self.values(params)
        if any(p.name in RELOAD + ('vertex_handshake', 'hold_ramp_time', 'rate_hz', 'path_dt')
               for p in params):
            try:
                self.load(v)
            except (ValueError, OSError) as exc:
                return str(exc)
        if any(p.name == 'rate_hz' for p in params):
            self.start_timer(v['rate_hz'])
        return None

    def publish_state(self, force=False):
        """Publish the state string when it changed."""
        state = self.core.state
        if force or state != self.last_state:
            self.last_state = state
            self.state_pub.publish(String(data=state))

    def on_tick(self):
        """Stream one setpoint and its motion clock."""
        now = self.now_ns()
        dt = None if self.last_tick is None else (now - self.last_tick) * 1e-9
        self.last_tick = now
        tick = self.core.tick(dt)
        self.ticks += 1
        self.last_stamp = now
        self.tick_times.append(time.monotonic())
        if len(self.tick_times) > 2000:
            del self.tick_times[:1000]
        clock = TimeReference()
        clock.header.stamp = from_ns(now)
        clock.header.frame_id = 'base'
        clock.time_ref = from_ns(int(round(tick.t_motion * 1e9)))
        clock.source = f'{tick.state} segment={tick.segment} rate={tick.rate!r}'
        self.clock_pub.publish(clock)
        self.pose_pub.publish(pose_stamped(tick.pose, now))
        self.publish_state()

    def on_manager_state(self, msg: String):
        """Feed the manager watchdog."""
        self.manager_dog.feed(self.now_ns())
        self.manager_state = msg.data

    def check_manager(self):
        """
        Hold when the manager falls silent or into a fault while the trajectory runs.

        Edge-triggered: once per episode, so that an explicit resume (the manager's reset,
        or an operator's ~/hold false) is not overridden while the fault state still shows.
        A hold for a silent manager is resumed when its heartbeat comes back executing the
        run (moving, reconfiguring, settling); while it comes back showing idle or done (it
        was busy, e.g. planning the start, and has not seen the run yet) the hold waits for
        that. If it comes back in a fault (a restarted manager faults when it finds the
        planner in a run), the episode becomes the fault's: only its reset resumes.
        """
        core = self.core
        now = self.now_ns()
        why = ''
        if self.manager_dog.expired(now):
            why = f'no /redundancy_manager/state for {self.manager_dog.age(now):.3f} s'
        elif self.manager_state.startswith('fault'):
            why = f'the redundancy manager is in {self.manager_state.split(" |")[0]}'
        silent = self.manager_hold.startswith('no /redundancy')
        if not why:
            running = self.manager_state.split(' ')[0] in ('moving', 'reconfiguring',
                                                           'settling')
            if self.manager_held and silent and core.held:
                if not running:
                    return                   # back, but not executing the run yet: wait
                _, text = core.hold(False)       # it was only late, not in fault: go on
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
        if not core.handshake or core.phase in (IDLE, DONE) or core.held:
            return
        _, text = core.hold(True)
        self.manager_held = True
        self.get_logger().error(f'{why}: hold ({text})')
        self.publish_status(DiagnosticStatus.ERROR[0], f'{why}: held', {'state': core.state})

    def on_start(self, request, response):
        """Start the loaded trajectory."""
        response.success, response.message = self.core.start()
        self.get_logger().info(f'start: {response.message}')
        self.publish_state()
        return response

    def on_hold(self, request, response):
        """Hold (true) or resume (false)."""
        response.success, response.message = self.core.hold(bool(request.data))
        self.get_logger().info(f'hold {request.data}: {response.message}')
        return response

    def on_continue(self, request, response):
        """Grant the vertex waited at."""
        response.success, response.message = self.core.continue_()
        self.publish_state()
        return response

    def on_pass_next(self, request, response):
        """Grant the next vertex in advance."""
        response.success, response.message = self.core.pass_next()
        return response

    def publish_diagnostics(self):
        """Publish the planner's diagnostics."""
        tt = self.tick_times[-501:]
        rate = (len(tt) - 1) / (tt[-1] - tt[0]) if len(tt) > 2 and tt[-1] > tt[0] else 0.0
        traj = self.core.trajectory
        self.publish_status(DiagnosticStatus.OK[0], self.core.state, {
            'state': self.core.state, 'trajectory': traj.name,
            'duration_s': traj.duration, 'motion_time_s': self.core.t_motion,
            'rate_hz_set': self.get_parameter('rate_hz').value, 'rate_hz_achieved': rate,
            'ticks': self.ticks, 'last_stamp_ns': self.last_stamp,
            'vertex_handshake': self.core.handshake})


def main(args=None):
    """Run the trajectory_planner node."""
    return run(TrajectoryPlanner, args)


if __name__ == '__main__':
    raise SystemExit(main())
