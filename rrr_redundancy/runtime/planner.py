"""
The trajectory planner's motion schedule: the end-effector poses it publishes ahead of time.

The planner commits the future samples of its motion clock on a grid of absolute times
(``dt_ns`` apart, on multiples of ``dt_ns``), up to ``horizon_ns`` ahead of now, and
publishes them as a time-parameterized trajectory: the poses and their motion times (the time
along the :class:`~rrr_redundancy.trajectories.Trajectory`, reconfigurations excluded). A
command (start, grant, hold) never changes the past or the imminent future: it takes effect
at the *splice* time, the first grid time at least ``lead_ns`` after now, and replaces the
committed samples from there on; the replacement is published at once, starting at the
splice, so that it reaches every node before its first sample (the replacement rule of
ros2_control's joint_trajectory_controller, docs/nodes.md).

Motion clock: per sample the motion time advances by ``rate dt`` (trapezoidal), ``rate`` a
time scaling in [0, 1]: 1 while moving, ramped smoothly to 0 by a hold and back to 1 on
resume (``rate = 3 u^2 - 2 u^3`` with ``u`` moving linearly over ``ramp_time``), so the pose
stays continuous, the velocity is scaled continuously to zero and the acceleration stays
bounded; the resumed motion continues from the held motion time.

Vertex handshake: with ``handshake`` true the motion stops exactly at every vertex k that
is not granted (0 = the start) and waits there, the exact vertex pose repeated.
:meth:`PlannerCore.continue_` grants the vertex waited at (refused unless waiting, so a
repeated call is harmless); :meth:`PlannerCore.pass_next`, while running, grants the first
vertex not granted yet, in advance (a continuous strategy passes it without a pause), so
calls chain: a repeated one grants the next vertex too, and its caller must not retry it
blindly (the manager faults instead). Both are judged at the splice time.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional, Tuple

import numpy as np

IDLE = 'idle'
WAITING = 'waiting_at_vertex'
RUNNING = 'running'
DONE = 'done'
_PHASES = (IDLE, WAITING, RUNNING, DONE)
_IDLE, _WAITING, _RUNNING, _DONE = range(4)

#: a motion time within this of a vertex time is the vertex (s)
VERTEX_EPS = 1e-9


def smoothstep(u):
    """Return ``3 u^2 - 2 u^3`` for ``u`` clipped to [0, 1] (float or array)."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def grid_ceil(t_ns: int, dt_ns: int) -> int:
    """Return the first multiple of ``dt_ns`` at or after ``t_ns`` (both ns)."""
    return -(-int(t_ns) // int(dt_ns)) * int(dt_ns)


def ramp(u0: float, target: float, ramp_time: float, dt: float, n: int) -> np.ndarray:
    """
    Return ``u`` (n,) at the next ``n`` samples of a ramp from ``u0`` toward ``target``.

    ``u`` moves linearly by ``dt / ramp_time`` per sample (``dt``, ``ramp_time`` in s) and
    stops at ``target``; with ``ramp_time`` 0 it is ``target`` at once.
    """
    if ramp_time <= 0.0:
        return np.full(n, float(target))
    step = np.arange(1, n + 1) * (dt / ramp_time)
    if target >= u0:
        return np.minimum(u0 + step, target)
    return np.maximum(u0 - step, target)


class Samples(NamedTuple):
    """Committed samples of the motion clock, on the time grid (all arrays (n,))."""

    t_ns: np.ndarray      #: absolute times (ns, int64)
    tau: np.ndarray       #: motion time (s)
    u: np.ndarray         #: ramp variable of the time scaling, rate = smoothstep(u)
    held: np.ndarray      #: a hold is commanded (bool)
    granted: np.ndarray   #: highest vertex granted (int)
    phase: np.ndarray     #: index into (idle, waiting_at_vertex, running, done)
    pose: Optional[np.ndarray] = None   #: (n, 3) x, y (m), phi (rad), once computed

    def take(self, sel) -> 'Samples':
        """Return the samples selected by ``sel`` (slice or mask)."""
        return Samples(*(None if a is None else a[sel] for a in self))

    def join(self, other: 'Samples') -> 'Samples':
        """Return these samples followed by ``other``."""
        return Samples(*(None if a is None or b is None else np.concatenate([a, b])
                         for a, b in zip(self, other)))


class Chunk(NamedTuple):
    """A published piece of the motion: poses at absolute times."""

    t_ns: np.ndarray      #: (n,) absolute times (ns)
    pose: np.ndarray      #: (n, 3) x, y (m), phi (rad)
    tau: np.ndarray       #: (n,) motion time (s)


class PlannerCore:
    """
    The committed future of the planner's motion, and the commands that replace it.

    States (per sample, see :meth:`state_at`): ``idle`` (start pose, waiting for start),
    ``waiting_at_vertex k``, ``running k``, ``holding k`` (ramping down), ``held k``,
    ``done`` (final pose). Times are ns on the node's clock; ``dt_ns`` is the sample
    spacing, ``lead_ns`` the delay of a command's splice, ``horizon_ns`` how far ahead the
    motion is committed.
    """

    def __init__(self, trajectory, dt_ns: int = 1_000_000, handshake: bool = True,
                 ramp_time: float = 0.2, lead_ns: int = 45_000_000,
                 horizon_ns: int = 200_000_000):
        for name, v in (('dt_ns', dt_ns), ('lead_ns', lead_ns), ('horizon_ns', horizon_ns)):
            if int(v) != v or v <= 0:
                raise ValueError(f'{name} must be a positive integer (ns), got {v!r}')
        if not (math.isfinite(ramp_time) and ramp_time >= 0.0):
            raise ValueError(f'ramp_time must be >= 0 s, got {ramp_time!r}')
        if horizon_ns <= lead_ns:
            raise ValueError(f'horizon_ns ({horizon_ns}) must be longer than lead_ns '
                             f'({lead_ns})')
        self.trajectory = trajectory
        self.dt_ns = int(dt_ns)
        self.dt = self.dt_ns * 1e-9
        self.handshake = bool(handshake)
        self.ramp_time = float(ramp_time)
        self.lead_ns = int(lead_ns)
        self.horizon_ns = int(horizon_ns)
        self.n = len(trajectory.segments)
        self.vertex_times = trajectory.vertex_times
        self.fut: Optional[Samples] = None
        self.last_splice_ns = -1

    # ------------------------------------------------------------------ schedule

    def _begin(self, t_ns: int):
        self.fut = self._posed(Samples(np.array([t_ns], dtype=np.int64), np.zeros(1),
                                       np.ones(1), np.zeros(1, bool), np.full(1, -1),
                                       np.full(1, _IDLE, np.int8)))

    def _generate(self, last: Samples, m: int) -> Samples:
        """Return the ``m`` samples that follow the single sample ``last``."""
        t = last.t_ns[0] + self.dt_ns * np.arange(1, m + 1, dtype=np.int64)
        tau0, u0, held, granted, phase = (last.tau[0], last.u[0], bool(last.held[0]),
                                          int(last.granted[0]), int(last.phase[0]))
        tau = np.full(m, tau0)
        ph = np.full(m, phase, np.int8)
        u = np.full(m, u0)
        if phase in (_WAITING, _RUNNING):
            u = ramp(u0, 0.0 if held else 1.0, self.ramp_time, self.dt, m)
        if phase == _RUNNING:
            rate = smoothstep(u)
            prev = np.concatenate([[smoothstep(u0)], rate[:-1]])
            tau = tau0 + np.cumsum(0.5 * (prev + rate) * self.dt)
            stop = granted + 1 if granted + 1 < self.n else self.n
            cap = self.vertex_times[stop]
            hit = tau >= cap - VERTEX_EPS
            tau[hit] = cap
            ph[hit] = _WAITING if stop < self.n else _DONE
        return self._posed(Samples(t, tau, u, np.full(m, held), np.full(m, granted), ph))

    def _prune(self, now_ns: int):
        """Forget the samples before the one in effect at ``now_ns``."""
        i = max(int(np.searchsorted(self.fut.t_ns, now_ns, side='right')) - 1, 0)
        if i:
            self.fut = self.fut.take(slice(i, None))

    def extend(self, now_ns: int):
        """Commit the samples up to ``now_ns + horizon_ns`` (the first call starts idle)."""
        if self.fut is None:
            self._begin(grid_ceil(now_ns, self.dt_ns))
        self._prune(now_ns)
        m = (now_ns + self.horizon_ns - int(self.fut.t_ns[-1])) // self.dt_ns
        if m > 0:
            self.fut = self.fut.join(self._generate(self.fut.take(slice(-1, None)), int(m)))

    def splice_time(self, now_ns: int) -> int:
        """
        Return the first time (ns) a command at ``now_ns`` may change.

        At least ``lead_ns`` ahead, and after the previous command's splice: two commands
        within one sample apply in their order.
        """
        return max(grid_ceil(now_ns + self.lead_ns, self.dt_ns),
                   self.last_splice_ns + self.dt_ns)

    def _command(self, now_ns: int, change) -> Tuple[bool, str]:
        """Apply ``change(last) -> (ok, message, first new sample)`` at the splice time."""
        self.extend(now_ns)
        # (a clock that went back: the committed future may start after the splice)
        t_s = max(self.splice_time(now_ns), int(self.fut.t_ns[0]) + self.dt_ns)
        keep = self.fut.take(self.fut.t_ns < t_s)
        last = keep.take(slice(-1, None))
        ok, msg, new = change(last)
        if not ok:
            return False, msg
        new = new._replace(t_ns=np.array([t_s], dtype=np.int64))
        self.fut = keep.join(new)
        self.last_splice_ns = t_s
        self.extend(now_ns)
        return True, msg

    # ------------------------------------------------------------------ commands

    def start(self, now_ns: int) -> Tuple[bool, str]:
        """Start the trajectory from its first vertex (from idle or done)."""
        def change(last):
            if last.phase[0] not in (_IDLE, _DONE):
                return False, f'cannot start: the planner is {self._state(last, 0)}', None
            granted, phase = (-1, _WAITING) if self.handshake else (self.n, _RUNNING)
            new = self._posed(Samples(np.zeros(1, np.int64), np.zeros(1), np.ones(1),
                                      np.zeros(1, bool), np.array([granted]),
                                      np.array([phase], np.int8)))
            return True, ('started: waiting at vertex 0 for continue' if self.handshake
                          else 'started'), new
        return self._command(now_ns, change)

    def continue_(self, now_ns: int) -> Tuple[bool, str]:
        """Grant the vertex waited at (refused unless waiting: a repeated call is harmless)."""
        def change(last):
            if last.phase[0] != _WAITING:
                return False, f'not waiting at a vertex: the planner is ' \
                              f'{self._state(last, 0)}', None
            v = int(last.granted[0]) + 1
            new = last._replace(granted=np.array([v]), phase=np.array([_RUNNING], np.int8))
            new = self._generate(new, 1)
            return True, f'vertex {v} granted: segment {v} starts', new
        return self._command(now_ns, change)

    def pass_next(self, now_ns: int) -> Tuple[bool, str]:
        """Grant the first vertex not granted yet, while running (passed without a pause)."""
        def change(last):
            if last.phase[0] != _RUNNING:
                return False, f'not running: the planner is {self._state(last, 0)}', None
            nxt = int(last.granted[0]) + 1
            if nxt >= self.n:
                return False, 'every vertex up to the end is already granted', None
            new = self._generate(last._replace(granted=np.array([nxt])), 1)
            return True, f'vertex {nxt} granted in advance', new
        return self._command(now_ns, change)

    def hold(self, flag: bool, now_ns: int) -> Tuple[bool, str]:
        """Hold (ramp the motion clock to rest) or resume (ramp it back)."""
        def change(last):
            phase = int(last.phase[0])
            if phase in (_IDLE, _DONE):
                return False, f'cannot {"hold" if flag else "resume"}: the planner is ' \
                              f'{_PHASES[phase]}', None
            if bool(flag) == bool(last.held[0]):
                return False, 'already held' if flag else 'cannot resume: not held', None
            new = self._generate(last._replace(held=np.array([bool(flag)])), 1)
            return True, ('holding: ramping to rest' if flag else 'resuming') + \
                f' over {self.ramp_time:g} s', new
        return self._command(now_ns, change)

    # ------------------------------------------------------------------ reading

    def _segment(self, tau: float, phase: int) -> int:
        if phase == _IDLE:
            return 0
        if phase == _DONE:
            return self.n - 1
        k = int(np.searchsorted(self.vertex_times, tau + VERTEX_EPS, side='right')) - 1
        return min(max(k, 0), self.n - 1)

    def _state(self, s: Samples, i: int) -> str:
        phase = int(s.phase[i])
        if phase in (_IDLE, _DONE):
            return _PHASES[phase]
        if phase == _WAITING:
            return f'{WAITING} {int(s.granted[i]) + 1}'
        k = self._segment(s.tau[i], phase)
        if s.held[i]:
            return f'{"held" if smoothstep(s.u[i]) == 0.0 else "holding"} {k}'
        return f'{RUNNING} {k}'

    def _index(self, now_ns: int) -> int:
        return max(int(np.searchsorted(self.fut.t_ns, now_ns, side='right')) - 1, 0)

    def _covered(self, now_ns: int):
        """
        Make sure a sample is committed at ``now_ns``, extending only when none is.

        What is in effect now was committed a horizon ago; the queries of the 100 Hz monitor
        stream need no extension (the publications and the commands extend), which would
        otherwise cost a small generation at every tick.
        """
        if self.fut is None or int(self.fut.t_ns[-1]) < now_ns:
            self.extend(now_ns)

    def state_at(self, now_ns: int) -> str:
        """Return the state string of the sample in effect at ``now_ns``."""
        self._covered(now_ns)
        return self._state(self.fut, self._index(now_ns))

    def next_state_change(self, now_ns: int) -> Optional[int]:
        """
        Return the time (ns) of the first committed sample whose state differs from now's.

        None when the state stays the same to the end of the committed future. The state
        strings of :meth:`state_at` are compared through what makes them: the phase, the
        vertex waited at, the segment, the hold, and whether a hold is at rest. Vectorized
        over the committed samples, so that a node can sleep until the next change instead
        of asking at every sample.
        """
        self._covered(now_ns)
        s = self.fut.take(slice(self._index(now_ns), None))
        phase = s.phase.astype(np.int64)
        moving = phase == _RUNNING
        seg = np.searchsorted(self.vertex_times, s.tau + VERTEX_EPS, side='right') - 1
        seg = np.clip(seg, 0, self.n - 1)
        key = np.column_stack([
            phase,
            np.where(phase == _WAITING, s.granted, -1),
            np.where(moving, seg, -1),
            moving & s.held,
            moving & s.held & (smoothstep(s.u) == 0.0)])
        diff = np.any(key[1:] != key[0], axis=1)
        if not diff.any():
            return None
        return int(s.t_ns[1 + int(np.argmax(diff))])

    def phase_at(self, now_ns: int) -> str:
        """Return the phase (idle, waiting_at_vertex, running, done) at ``now_ns``."""
        self._covered(now_ns)
        return _PHASES[int(self.fut.phase[self._index(now_ns)])]

    def phase_ahead(self, now_ns: int) -> str:
        """Return the phase at the end of the committed future (after the pending commands)."""
        self.extend(now_ns)
        return _PHASES[int(self.fut.phase[-1])]

    def held_ahead(self, now_ns: int) -> bool:
        """Return whether a hold is commanded (in effect at the end of the committed future)."""
        self.extend(now_ns)
        return bool(self.fut.held[-1])

    def held_at(self, now_ns: int) -> bool:
        """Return whether a hold is commanded at ``now_ns``."""
        self._covered(now_ns)
        return bool(self.fut.held[self._index(now_ns)])

    def _posed(self, s: Samples) -> Samples:
        """Return the samples with their poses, computed once when they are committed."""
        return s._replace(pose=self._poses_of(s))

    def poses(self, s: Samples) -> np.ndarray:
        """Return the (n, 3) poses of the committed samples ``s``."""
        return s.pose if s.pose is not None else self._poses_of(s)

    def _poses_of(self, s: Samples) -> np.ndarray:
        """Return the poses (n, 3) of samples ``s``: exact vertex poses while at rest."""
        traj = self.trajectory
        pose = traj.at(s.tau).pose
        rest = (s.phase == _IDLE) | (s.phase == _WAITING)
        if np.any(rest):
            v = np.where(s.phase == _IDLE, 0, s.granted + 1)[rest]
            pose[rest] = np.column_stack([traj.vertices[v], traj.phi[np.minimum(v, self.n - 1)]])
        done = s.phase == _DONE
        if np.any(done):
            pose[done] = traj.vertex_pose(self.n, 'before')
        return pose

    def sample_at(self, now_ns: int) -> Tuple[int, np.ndarray, float, str]:
        """Return the time, pose (3,), motion time and state of the sample in effect at now."""
        self._covered(now_ns)
        i = self._index(now_ns)
        s = self.fut.take(slice(i, i + 1))
        return int(s.t_ns[0]), self.poses(s)[0], float(s.tau[0]), self._state(self.fut, i)

    def chunk(self, now_ns: int) -> Chunk:
        """
        Return the committed samples to publish at ``now_ns``.

        From a lead after now, or from the last command's splice if that is still ahead:
        every publication after a command carries the whole change, even when it is
        published a little later than the command.
        """
        self.extend(now_ns)
        start = grid_ceil(now_ns + self.lead_ns, self.dt_ns)
        if now_ns < self.last_splice_ns < start:
            start = self.last_splice_ns
        s = self.fut.take(self.fut.t_ns >= start)
        return Chunk(s.t_ns.copy(), self.poses(s), s.tau.copy())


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
