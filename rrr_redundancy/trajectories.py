"""
Polygonal end-effector trajectories travelled side by side, resting at every vertex.

A trajectory is a sequence of straight segments between vertices, one per polygon side. Each
segment has its own constant orientation phi and duration and follows a rest-to-rest time law
``s(tau)``, by default the quintic (minimum-jerk) ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``:
position, velocity and acceleration are continuous, and the end-effector is at rest at every
vertex (x' = 0, with the quintic also x'' = 0), where the discrete strategies reconfigure the
mechanism. The cubic law
``3 tau^2 - 2 tau^3`` and the trapezoidal velocity profile (a third of the time each to
accelerate, cruise and brake) are there to compare time laws at equal motion time
(:data:`TIME_LAWS`). The total motion time excludes any reconfiguration (1.5 s in the paper).

The total time is shared among the segments in proportion to their lengths (the same peak
speed on every side), rounded to whole multiples of ``time_quantum`` (default 10 ms) so that a
planner running at any rate that divides it lands exactly on every vertex. SI units: m, rad, s.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

__all__ = ['Segment', 'TIME_LAWS', 'Trajectory', 'TrajectorySamples', 'cubic',
           'load_trajectories', 'polygon', 'quintic', 'trapezoidal']


def _quintic_s(tau):
    """Return s(tau) of the quintic law; works on floats (cheap path) and arrays alike."""
    return tau ** 3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def quintic(tau):
    """Quintic rest-to-rest time law: ``(s, ds/dtau, d2s/dtau2)`` for ``tau`` in [0, 1]."""
    tau = np.asarray(tau, dtype=float)
    s = _quintic_s(tau)
    ds = 30.0 * tau ** 2 * (1.0 - tau) ** 2
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    return s, ds, dds


def cubic(tau):
    """Cubic rest-to-rest law ``3 tau^2 - 2 tau^3``: velocity continuous, acceleration not."""
    tau = np.asarray(tau, dtype=float)
    return tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau), 6.0 - 12.0 * tau


def trapezoidal(tau):
    """Trapezoidal velocity: constant acceleration, cruise, braking, a third of tau each."""
    tau = np.asarray(tau, dtype=float)
    rest = 1.0 - tau
    s = np.where(tau < 1.0 / 3.0, 2.25 * tau * tau,
                 np.where(tau <= 2.0 / 3.0, 0.25 + 1.5 * (tau - 1.0 / 3.0),
                          1.0 - 2.25 * rest * rest))
    ds = np.where(tau < 1.0 / 3.0, 4.5 * tau, np.where(tau <= 2.0 / 3.0, 1.5, 4.5 * rest))
    dds = np.where(tau < 1.0 / 3.0, 4.5, np.where(tau <= 2.0 / 3.0, 0.0, -4.5))
    return s, ds, dds


#: the rest-to-rest time laws by name: ``law(tau) -> (s, ds/dtau, d2s/dtau2)``, tau in [0, 1]
TIME_LAWS = {'quintic': quintic, 'cubic': cubic, 'trapezoidal': trapezoidal}
#: the peak of ds/dtau of each law (peak speed = this x length / duration)
_PEAK_RATE = {'quintic': 1.875, 'cubic': 1.5, 'trapezoidal': 1.5}


def _law_s(law: str, tau: float) -> float:
    """Return s(tau) of a law for one float (the quintic without numpy)."""
    return _quintic_s(tau) if law == 'quintic' else float(TIME_LAWS[law](tau)[0])


class Segment(NamedTuple):
    """One straight side of the polygon, travelled at constant orientation."""

    index: int
    start: np.ndarray   #: (2,) m
    end: np.ndarray     #: (2,) m
    phi: float          #: rad
    t0: float           #: start time in motion time (s, reconfigurations excluded)
    duration: float     #: s
    time_law: str = 'quintic'   #: a key of :data:`TIME_LAWS`

    @property
    def length(self) -> float:
        """Length of the side (m)."""
        return float(np.hypot(*(self.end - self.start)))

    def pose_at(self, t_local: float) -> Tuple[float, float, float]:
        """Return the pose (x, y, phi) at ``t_local`` s into the segment (floats, clamped)."""
        tau = min(max(float(t_local) / self.duration, 0.0), 1.0)
        s = _law_s(self.time_law, tau)
        return (float(self.start[0] + s * (self.end[0] - self.start[0])),
                float(self.start[1] + s * (self.end[1] - self.start[1])), self.phi)

    def poses(self, n: int) -> np.ndarray:
        """Return n samples, shape (n, 3), equally spaced in time over the segment (ends too)."""
        tau = np.linspace(0.0, 1.0, int(n))
        s, _, _ = TIME_LAWS[self.time_law](tau)
        xy = self.start + s[:, None] * (self.end - self.start)
        return np.column_stack([xy, np.full(len(tau), self.phi)])


class TrajectorySamples(NamedTuple):
    """A trajectory sampled in motion time."""

    t: np.ndarray         #: (n,) motion time (s)
    pose: np.ndarray      #: (n, 3) m, m, rad
    velocity: np.ndarray  #: (n, 3) m/s, m/s, rad/s
    segment: np.ndarray   #: (n,) int, segment index


class Trajectory:
    """A polygonal path with a time law; see :func:`polygon`."""

    def __init__(self, name, vertices, phi, durations, description='', time_law='quintic'):
        if time_law not in TIME_LAWS:
            raise ValueError(f'trajectory {name!r}: time_law must be one of '
                             f'{sorted(TIME_LAWS)}, got {time_law!r}')
        self.name = str(name)
        self.description = str(description)
        self.time_law = time_law
        self.vertices = np.asarray(vertices, dtype=float)
        self.phi = np.asarray(phi, dtype=float)
        self.durations = np.asarray(durations, dtype=float)
        n = len(self.vertices) - 1
        if self.phi.shape != (n,) or self.durations.shape != (n,):
            raise ValueError(f'trajectory {self.name!r}: phi and durations need {n} values')
        t0 = np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])
        self.segments = tuple(
            Segment(i, self.vertices[i], self.vertices[i + 1], float(self.phi[i]), float(t0[i]),
                    float(self.durations[i]), time_law) for i in range(n))

    def __repr__(self):
        return (f'Trajectory({self.name!r}, {len(self.segments)} segments, '
                f'{self.duration:.3f} s)')

    @property
    def duration(self) -> float:
        """Total motion time (s), reconfigurations excluded."""
        return float(self.durations.sum())

    @property
    def vertex_times(self) -> np.ndarray:
        """Motion times of the vertices (n_segments + 1,), s."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    def vertex_pose(self, k: int, side: str = 'after') -> np.ndarray:
        """Pose at vertex ``k``, with the orientation of the segment ``before`` or ``after`` it."""
        n = len(self.segments)
        if side not in ('before', 'after'):
            raise ValueError(f'side must be "before" or "after", got {side!r}')
        if not 0 <= k <= n:
            raise ValueError(f'vertex index k must be in 0..{n}, got {k!r}')
        seg = min(k, n - 1) if side == 'after' else max(k - 1, 0)
        return np.array([*self.vertices[k], self.phi[seg]])

    def at(self, t) -> TrajectorySamples:
        """Pose and velocity at motion times ``t`` (clamped to [0, duration])."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if not np.all(np.isfinite(t)):
            raise ValueError(f'trajectory time must be finite, got {t!r}')
        tv = self.vertex_times
        t = np.clip(t, 0.0, tv[-1])
        seg = np.clip(np.searchsorted(tv, t, side='right') - 1, 0, len(self.segments) - 1)
        d = self.durations[seg]
        tau = (t - tv[seg]) / d
        s, ds, _ = TIME_LAWS[self.time_law](tau)
        a = self.vertices[seg]
        b = self.vertices[seg + 1]
        xy = a + s[:, None] * (b - a)
        vxy = (ds / d)[:, None] * (b - a)
        pose = np.column_stack([xy, self.phi[seg]])
        vel = np.column_stack([vxy, np.zeros(len(t))])
        return TrajectorySamples(t, pose, vel, seg)

    def sample(self, dt: float) -> TrajectorySamples:
        """Sample every ``dt`` seconds, every vertex included exactly."""
        if not dt > 0.0:
            raise ValueError(f'dt must be positive, got {dt!r}')
        ts = []
        for seg in self.segments:
            n = max(int(math.ceil(seg.duration / dt - 1e-9)), 1)
            ts.append(seg.t0 + np.linspace(0.0, seg.duration, n + 1)[:-1])
        ts.append([self.duration])
        return self.at(np.concatenate(ts))

    def with_phi(self, phi) -> 'Trajectory':
        """Return the same path and timing at another orientation (one value or per segment)."""
        phi = np.broadcast_to(np.asarray(phi, dtype=float), self.phi.shape)
        return Trajectory(self.name, self.vertices, phi, self.durations, self.description,
                          self.time_law)

    def with_time_law(self, time_law: str) -> 'Trajectory':
        """Return the same path, orientations and segment durations under another time law."""
        return Trajectory(self.name, self.vertices, self.phi, self.durations, self.description,
                          time_law)

    def max_speed(self) -> float:
        """Peak end-effector speed (m/s): 15/8 L/T on every segment for the quintic law."""
        rate = _PEAK_RATE[self.time_law]
        return max(rate * s.length / s.duration for s in self.segments)

    def to_dict(self) -> dict:
        """Entry in the format of ``config/trajectories.yaml``."""
        return {'vertices': self.vertices[:-1].tolist() if self.closed else
                self.vertices.tolist(),
                'closed': self.closed, 'phi': self.phi.tolist(),
                'duration': self.duration, 'description': self.description,
                'time_law': self.time_law}

    @property
    def closed(self) -> bool:
        """Whether the path returns to its first vertex."""
        return bool(len(self.vertices) > 2 and np.all(self.vertices[0] == self.vertices[-1]))


def _split_time(lengths, duration, quantum):
    if quantum is None:
        return duration * lengths / lengths.sum()
    if isinstance(quantum, bool) or not isinstance(quantum, (int, float)) or not (
            math.isfinite(quantum) and quantum > 0.0):
        raise ValueError(f'time_quantum must be a positive number of s (or None for exact '
                         f'length shares), got {quantum!r}')
    ticks = duration / quantum
    if abs(ticks - round(ticks)) > 1e-6:
        raise ValueError(f'duration {duration!r} s is not a whole multiple of time_quantum '
                         f'{quantum!r} s')
    ticks = int(round(ticks))
    if ticks < len(lengths):
        raise ValueError(f'duration {duration!r} s is too short for {len(lengths)} segments '
                         f'at time_quantum {quantum!r} s')
    share = ticks * lengths / lengths.sum()
    n = np.maximum(np.floor(share).astype(int), 1)
    while n.sum() < ticks:          # largest remainder
        n[np.argmax(share - n)] += 1
    while n.sum() > ticks:
        n[np.argmax(n - share)] -= 1
    return n * quantum


def polygon(vertices, phi, duration, closed=True, name='polygon', time_quantum=0.01,
            description='') -> Trajectory:
    """
    Build a polygonal trajectory, one segment per side, resting at every vertex.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        Corner points (m) in the order travelled (clockwise for the paper's triangles).
    phi : float or array_like
        Orientation (rad): one for the whole path, or one per segment.
    duration : float
        Total motion time (s), reconfigurations excluded.
    closed : bool
        Return to the first vertex (a closed polygon has n segments, an open one n - 1).
    time_quantum : float or None
        Segment durations are whole multiples of it (s); None for exact length shares.
    name, description : str
        Name and free text, kept with the trajectory.

    """
    try:
        v = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{name}: vertices must be a list of [x, y] numbers (m), got '
                         f'{vertices!r}') from None
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 2:
        raise ValueError(f'{name}: vertices must have shape (n, 2) with n >= 2, got {v.shape}')
    if not np.all(np.isfinite(v)):
        raise ValueError(f'{name}: vertices must be finite, got {v.tolist()!r}')
    if closed:
        v = np.vstack([v, v[:1]])
    n = len(v) - 1
    lengths = np.hypot(*(np.diff(v, axis=0).T))
    if np.any(lengths <= 1e-9):
        k = int(np.argmin(lengths))
        raise ValueError(f'{name}: segment {k} has zero length (vertices {k} and {k + 1} '
                         f'coincide)')
    if closed and n >= 3 and _self_intersects(v):
        raise ValueError(f'{name}: the polygon crosses itself')
    phi_arr = np.asarray(phi, dtype=float)
    if phi_arr.ndim == 0:
        phi_arr = np.full(n, float(phi_arr))
    if phi_arr.shape != (n,) or not np.all(np.isfinite(phi_arr)):
        raise ValueError(f'{name}: phi must be one finite value or {n} (one per segment), got '
                         f'{np.asarray(phi).tolist()!r}')
    try:
        duration = float(duration)
    except (TypeError, ValueError):
        raise ValueError(f'{name}: duration must be a number (s), got {duration!r}') from None
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f'{name}: duration must be positive (s), got {duration!r}')
    durations = _split_time(lengths, duration, time_quantum)
    return Trajectory(name, v, phi_arr, durations, description)


def _self_intersects(v) -> bool:
    """Whether two non-adjacent sides of the closed polygon ``v`` (n + 1, 2) intersect."""
    n = len(v) - 1

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            a, b, c, d = v[i], v[i + 1], v[j], v[j + 1]
            if (cross(a, b, c) * cross(a, b, d) < 0) and (cross(c, d, a) * cross(c, d, b) < 0):
                return True
    return False


_TRAJ_KEYS = {'vertices', 'phi', 'duration', 'closed', 'description', 'time_quantum', 'time_law'}


def load_trajectories(path, phi: Optional[float] = None, duration: Optional[float] = None,
                      names: Optional[Sequence[str]] = None) -> dict:
    """
    Read ``config/trajectories.yaml``: a mapping name -> :class:`Trajectory`.

    Each entry has ``vertices`` (list of [x, y] in m), optionally ``phi`` (rad, one value or one
    per segment; default 0), ``duration`` (s; default 1.5), ``closed`` (default true),
    ``time_quantum`` (s), ``time_law`` (a key of :data:`TIME_LAWS`, default ``quintic``) and
    ``description``. ``phi`` and ``duration`` given here override the file (the study runs
    every trajectory at several orientations).
    """
    from .config import check_keys, read_yaml
    data = read_yaml(path)
    if not isinstance(data, dict) or not isinstance(data.get('trajectories'), dict):
        raise ValueError(f'{path}: expected a mapping "trajectories: {{name: {{...}}}}"')
    out = {}
    for name, entry in data['trajectories'].items():
        if names is not None and name not in names:
            continue
        check_keys(f'{path}: trajectory {name!r}', entry, _TRAJ_KEYS, ('vertices',))
        closed = entry.get('closed', True)
        if not isinstance(closed, bool):
            raise ValueError(f'{path}: trajectory {name!r}: closed must be true or false, got '
                             f'{closed!r}')
        try:
            out[name] = polygon(
                entry['vertices'], entry.get('phi', 0.0) if phi is None else phi,
                entry.get('duration', 1.5) if duration is None else duration,
                closed=closed, name=name,
                time_quantum=entry.get('time_quantum', 0.01),
                description=entry.get('description', '')).with_time_law(
                    entry.get('time_law', 'quintic'))
        except (ValueError, TypeError) as exc:
            raise ValueError(f'{path}: {exc}') from None
    if names is not None:
        missing = sorted(set(names) - set(out))
        if missing:
            raise ValueError(f'{path}: no trajectory named {missing}; known: '
                             f'{sorted(data["trajectories"])}')
    return out
