"""
The trajectory planner's state machine: motion clock, hold/resume ramp, vertex handshake.

The motion clock advances by ``rate * dt`` per tick, ``dt`` being the time since the previous
tick (the difference of the setpoints' stamps, at most ``MAX_STEP``), so that the stream is a
function of its stamps: velocities computed from the stamps are the path's, whatever the
timer's jitter. A step that would pass a vertex that is not granted ends exactly on it.

``rate`` is a time scaling in [0, 1]: 1 while moving, ramped smoothly to 0 by a hold and
back to 1 on resume (``rate = 3 u^2 - 2 u^3`` with ``u`` moving linearly over
``ramp_time``), so the pose stays continuous, the velocity is scaled continuously to zero and
the acceleration stays bounded; the resumed motion continues from the held motion time.

Vertex handshake: with ``handshake`` true the planner may pass vertex k (0 = the start) only
once it has been granted. :meth:`PlannerCore.continue_` grants the vertex at which the
planner waits; :meth:`PlannerCore.pass_next`, while it runs segment k, pre-grants vertex k + 1
(so that continuous strategies pass through without a pause). Each is refused in the other
situation, so a repeated or late call can never grant a vertex it was not meant for. While
waiting the exact vertex pose is streamed.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional, Tuple

import numpy as np

IDLE = 'idle'
WAITING = 'waiting_at_vertex'
RUNNING = 'running'
DONE = 'done'

#: a motion time within this of a vertex time is the vertex (s)
VERTEX_EPS = 1e-9
#: largest clock step of one tick (s): a stalled stream resumes without a large jump
MAX_STEP = 0.05


def smoothstep(u: float) -> float:
    """Return ``3 u^2 - 2 u^3`` for ``u`` clipped to [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


class TimeScaling:
    """
    Rate of the motion clock, ramped between 0 and 1 with a smoothstep over ``ramp_time``.

    Reversing during a ramp continues from the current rate, so the rate (and the path
    velocity) is always continuous.
    """

    def __init__(self, ramp_time: float):
        if not (math.isfinite(ramp_time) and ramp_time >= 0.0):
            raise ValueError(f'ramp_time must be >= 0 s, got {ramp_time!r}')
        self.ramp_time = float(ramp_time)
        self.u = 1.0
        self.target = 1.0

    @property
    def rate(self) -> float:
        """Return the current rate in [0, 1]."""
        return smoothstep(self.u)

    def step(self, dt: float) -> float:
        """Advance by ``dt`` (s); return the motion time elapsed (trapezoidal integral)."""
        r0 = self.rate
        if self.ramp_time == 0.0:
            self.u = self.target
        elif self.u < self.target:
            self.u = min(self.target, self.u + dt / self.ramp_time)
        elif self.u > self.target:
            self.u = max(self.target, self.u - dt / self.ramp_time)
        return 0.5 * (r0 + self.rate) * dt

    def reset(self, rate_one: bool = True):
        """Jump to rate 1 (or 0) and target it."""
        self.u = self.target = 1.0 if rate_one else 0.0


class Tick(NamedTuple):
    """One setpoint of the stream."""

    pose: Tuple[float, float, float]  #: x, y (m), phi (rad)
    t_motion: float                   #: motion time (s), reconfigurations excluded
    segment: int                      #: segment travelled (or about to start while waiting)
    rate: float                       #: time scaling in [0, 1]
    state: str                        #: planner state string, see PlannerCore.state


class PlannerCore:
    """
    Stream the poses of a :class:`~rrr_redundancy.trajectories.Trajectory`.

    States: ``idle`` (start pose streamed, waiting for start), ``waiting_at_vertex k``,
    ``running k``, ``holding k`` (ramping down), ``held k``, ``done`` (final pose streamed).
    """

    def __init__(self, trajectory, dt: float, handshake: bool = True, ramp_time: float = 0.2):
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'dt must be positive, got {dt!r}')
        self.trajectory = trajectory
        self.dt = float(dt)
        self.handshake = bool(handshake)
        self.scaling = TimeScaling(ramp_time)
        self.n = len(trajectory.segments)
        self.phase = IDLE
        self.segment = 0
        self.t_local = 0.0          # time within the current segment (s)
        self.granted = -1           # highest vertex granted
        self.held = False

    # ------------------------------------------------------------------ commands

    def start(self) -> Tuple[bool, str]:
        """Start the trajectory from its first vertex (from idle or done)."""
        if self.phase not in (IDLE, DONE):
            return False, f'cannot start: the planner is {self.state}'
        self.segment, self.t_local, self.granted, self.held = 0, 0.0, -1, False
        self.scaling.reset()
        if self.handshake:
            self.phase = WAITING
            return True, 'started: waiting at vertex 0 for continue'
        self.granted = self.n
        self.phase = RUNNING
        return True, 'started'

    def continue_(self) -> Tuple[bool, str]:
        """Grant the vertex waited at (refused unless waiting: a repeated call is harmless)."""
        if self.phase == WAITING:
            self.granted = max(self.granted, self.segment)
            self.phase = RUNNING
            return True, f'vertex {self.segment} granted: segment {self.segment} starts'
        return False, f'not waiting at a vertex: the planner is {self.state}'

    def pass_next(self) -> Tuple[bool, str]:
        """Grant the next vertex in advance while running (passed without a pause)."""
        if self.phase != RUNNING:
            return False, f'not running: the planner is {self.state}'
        nxt = self.segment + 1
        if nxt >= self.n:
            return False, f'segment {self.segment} is the last one: no vertex to grant'
        if self.granted >= nxt:
            return False, f'vertex {nxt} is already granted'
        self.granted = nxt
        return True, f'vertex {nxt} granted in advance'

    def hold(self, flag: bool) -> Tuple[bool, str]:
        """Hold (ramp the motion clock to rest) or resume (ramp it back)."""
        if self.phase in (IDLE, DONE):
            return False, f'cannot {"hold" if flag else "resume"}: the planner is {self.phase}'
        if flag == self.held:
            return False, 'already held' if flag else 'cannot resume: not held'
        self.held = bool(flag)
        self.scaling.target = 0.0 if flag else 1.0
        return True, ('holding: ramping to rest' if flag else 'resuming') + \
            f' over {self.scaling.ramp_time:g} s'

    # ------------------------------------------------------------------ stream

    @property
    def state(self) -> str:
        """Return the state string published on /trajectory_planner/state."""
        if self.phase in (IDLE, DONE):
            return self.phase
        if self.phase == WAITING:
            return f'{WAITING} {self.segment}'
        if self.held:
            return f'{"held" if self.scaling.rate == 0.0 else "holding"} {self.segment}'
        return f'{RUNNING} {self.segment}'

    @property
    def t_motion(self) -> float:
        """Return the motion time (s)."""
        if self.phase == DONE:
            return self.trajectory.duration
        return self.trajectory.segments[self.segment].t0 + self.t_local

    def pose(self) -> Tuple[float, float, float]:
        """Return the current pose setpoint."""
        traj = self.trajectory
        if self.phase == DONE:
            seg = traj.segments[-1]
            v = traj.vertices[-1]
            return (float(v[0]), float(v[1]), seg.phi)
        seg = traj.segments[self.segment]
        if self.t_local <= 0.0:
            v = traj.vertices[self.segment]
            return (float(v[0]), float(v[1]), seg.phi)
        return seg.pose_at(self.t_local)

    def tick(self, dt: Optional[float] = None) -> Tick:
        """Advance by ``dt`` (s; default: the nominal period) and return the setpoint."""
        dt = self.dt if dt is None else min(max(float(dt), 0.0), MAX_STEP)
        if self.phase == RUNNING:
            self.t_local += self.scaling.step(dt)
            while True:
                seg = self.trajectory.segments[self.segment]
                if self.t_local < seg.duration - VERTEX_EPS:
                    break
                nxt = self.segment + 1
                if nxt >= self.n:
                    self.phase, self.t_local = DONE, seg.duration
                    break
                if self.granted >= nxt:          # pass through, keep the leftover time
                    self.t_local = max(self.t_local - seg.duration, 0.0)
                    if self.t_local <= VERTEX_EPS:
                        self.t_local = 0.0
                    self.segment = nxt
                    continue
                self.segment, self.t_local, self.phase = nxt, 0.0, WAITING
                break
        elif self.phase == WAITING:
            self.scaling.step(dt)           # a hold or resume ramps on while waiting
        return Tick(self.pose(), self.t_motion, min(self.segment, self.n - 1),
                    self.scaling.rate if self.phase == RUNNING else 0.0, self.state)


def sample_path(trajectory, dt: float):
    """Return (t (n,), poses (n, 3)) of the whole path every ``dt`` s, vertices included."""
    s = trajectory.sample(dt)
    return s.t, np.asarray(s.pose)


def unreachable(mechanism, trajectory, dt: float = 0.01, n_delta: int = 41) -> str:
    """
    Return why the path leaves the workspace ('' if every pose is reachable).

    Every pose of the path sampled every ``dt`` s (vertices included) must be reachable at
    some delta of the stroke (``n_delta`` values); the strategies then check |det A|.
    """
    _, poses = sample_path(trajectory, dt)
    lo, hi = mechanism.prismatic[0].stroke if mechanism.prismatic else (0.0, 0.0)
    deltas = np.linspace(lo, hi, n_delta)
    _, ok = mechanism.inverse_kinematics(poses[:, None, :], deltas[None, :])
    bad = np.nonzero(~np.any(np.all(ok, axis=-1), axis=1))[0]
    if bad.size == 0:
        return ''
    p = np.round(poses[bad[0]], 4).tolist()
    return f'leaves the workspace: {bad.size} of {len(poses)} sampled poses are unreachable ' \
           f'at every delta of the stroke, the first at (x, y, phi) = {p}'
