"""
Simulated actuators of the mock driver and the geometry of the RViz markers (pure logic).

Four actuators (theta_1..3 in rad, delta in m) with position and velocity limits, delta also
with an acceleration limit, read back quantized at the resolution (0.025 deg, 40 um).

Model: an ideal servo for feasible commands (:class:`MockActuators`), fed at every tick of
the update loop with what the trajectory controller commands (:mod:`.jtc`). Fault: ``stuck``
(one actuator frozen); the driver adds dropped and delayed trajectories.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence

import numpy as np

from .trajectory_gate import JOINT_NAMES

RESOLUTION = (math.radians(0.025),) * 3 + (40e-6,)
#: bandwidth (rad/s) of delta's servo while a command is beyond the limits
SERVO_BANDWIDTH = 100.0


class PathSteps(NamedTuple):
    """
    A path of positions on an update grid and which of its steps the ideal servo takes.

    ``path`` (n, 4) rad or m; ``vel`` (n, 4): each row's step from the row before over the
    tick (row 0: 0); ``ok`` (n,) bool: row i is an exact step from row i - 1 (never rows 0
    and 1). From :meth:`MockActuators.path_steps`.
    """

    path: np.ndarray
    vel: np.ndarray
    ok: np.ndarray


class MockActuators:
    """
    The four simulated actuators, advanced in batches of ticks.

    :meth:`advance` takes the desired positions at the next k ticks (what the trajectory
    controller commands, ``dt`` apart) and moves the actuators: exactly to them when every
    step is within the position limits, within ``v_max dt`` and, for delta, the change of
    velocity within ``a_max dt`` (an ideal servo for a feasible command); otherwise,
    tick by tick, the thetas slew at ``v_max`` and delta follows a critically damped servo on
    the command (its velocity as feed-forward) within ``v_max`` and ``a_max``, so that it
    lags a slightly infeasible command by little and catches up; the tick counts as a limit
    event. Delta stays on the servo until it has converged onto the command (1 nm, 1 um/s),
    and only then follows it exactly again (``on_command``).
    """

    def __init__(self, initial, lower, upper, v_max, a_max_delta=15.0,
                 resolution: Sequence[float] = RESOLUTION):
        self.pos = np.array(initial, dtype=float)
        self.vel = np.zeros(4)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.v_max = np.asarray(v_max, dtype=float)
        self.a_max = float(a_max_delta)
        self.resolution = np.asarray(resolution, dtype=float)
        self.stuck: Optional[int] = None
        self.limit_events = 0
        self.last_desired = self.pos.copy()    # the last position commanded
        self.on_command = True                 # delta follows its command exactly

    def reset(self, q):
        """Put the actuators at ``q`` (at rest), as if they had been moved there."""
        self.pos = np.array(q, dtype=float)
        self.vel = np.zeros(4)
        self.last_desired = self.pos.copy()
        self.on_command = True

    def set_stuck(self, name: str):
        """Freeze the actuator called ``name`` ('' for none)."""
        if name in ('', None):
            self.stuck = None
            return
        if name not in JOINT_NAMES:
            raise ValueError(f'unknown actuator {name!r}; known: {list(JOINT_NAMES)}')
        self.stuck = JOINT_NAMES.index(name)

    def advance(self, dt: float, desired, desired_vel=None) -> np.ndarray:
        """
        Move through the desired positions (k, 4) of k ticks ``dt`` s apart; return (k, 4).

        ``desired_vel`` (k, 4): the command's velocities, used only where the command is
        beyond the limits; default: the differences of the commanded positions, from the
        last one commanded (a position-controlled actuator). Not the JTC's velocities: past
        the end of a trajectory that ends in motion, the JTC holds the last point with its
        velocity, and a servo fed that velocity forward stands ``2 v / SERVO_BANDWIDTH``
        off the held position (1 cm at 0.5 m/s), counting limit events at every tick.
        """
        desired = np.asarray(desired, dtype=float).reshape(-1, 4)
        k = len(desired)
        if k == 0:
            return np.zeros((0, 4))
        vel = (desired - np.concatenate((self.pos[None, :], desired[:-1]))) / dt
        last_desired, self.last_desired = self.last_desired, desired[-1].copy()
        tol = 1.0 + 1e-6
        ok = self.stuck is None and self.on_command and \
            bool((np.abs(vel) <= self.v_max * tol).all()) and \
            bool(((desired >= self.lower) & (desired <= self.upper)).all())
        if ok:                              # delta's change of velocity, tick by tick
            dv = np.diff(vel[:, 3], prepend=self.vel[3]) / dt
            ok = bool((np.abs(dv) <= self.a_max * tol).all())
        if ok:
            out = desired.copy()
            self.vel = vel[-1].copy()
        else:
            if desired_vel is None:
                desired_vel = np.diff(np.vstack([last_desired, desired]), axis=0) / dt
            dv_cmd = np.asarray(desired_vel, dtype=float).reshape(-1, 4)
            dv_cmd = np.where(np.isfinite(dv_cmd), dv_cmd, 0.0)
            out = np.empty((k, 4))
            for i in range(k):
                out[i] = self._track(np.clip(desired[i], self.lower, self.upper), dv_cmd[i],
                                     dt)
        self.pos = out[-1].copy()
        return out

    def path_steps(self, dt: float, path) -> 'PathSteps':
        """
        Return which steps of ``path`` (n, 4), positions ``dt`` s apart, advance takes exactly.

        Row i from row i - 1, with delta's velocity from the step before; rows 0 and 1 are
        never such steps (they depend on where the actuators are). For :meth:`follow`: a
        controller's trajectory sampled once on its update grid.
        """
        path = np.asarray(path, dtype=float)
        vel = np.zeros_like(path)
        vel[1:] = (path[1:] - path[:-1]) / dt
        tol = 1.0 + 1e-6
        ok = np.all(np.abs(vel) <= self.v_max * tol, axis=1) & \
            np.all((path >= self.lower) & (path <= self.upper), axis=1)
        ok[1:] &= np.abs(np.diff(vel[:, 3]) / dt) <= self.a_max * tol
        ok[:2] = False
        return PathSteps(path, vel, ok)

    def follow(self, steps: 'PathSteps', i0: int, k: int) -> bool:
        """
        Take rows ``i0 .. i0 + k - 1`` of ``steps`` as :meth:`advance` would; True if done.

        Only when advance would take them exactly: the actuators stand on row ``i0 - 1``
        with its velocity of delta, and every step is one advance takes. Else nothing moves
        (False): call :meth:`advance`.
        """
        if self.stuck is not None or not self.on_command or i0 < 2 or \
                i0 + k > len(steps.ok) or self.vel[3] != steps.vel[i0 - 1, 3] or \
                not (self.pos == steps.path[i0 - 1]).all() or \
                not steps.ok[i0:i0 + k].all():
            return False
        last = i0 + k - 1
        self.pos = steps.path[last].copy()
        self.vel = steps.vel[last].copy()
        self.last_desired = self.pos.copy()
        return True

    def _track(self, q, q_vel, dt):
        old = self.pos.copy()
        step = q - self.pos
        tol = 1.0 + 1e-6
        lim = self.v_max[:3] * dt
        within = np.abs(step[:3]) <= lim * tol
        self.pos[:3] = np.where(within, q[:3], old[:3] + np.clip(step[:3], -lim, lim))
        vd = step[3] / dt
        on = self.on_command and abs(step[3]) <= self.v_max[3] * dt * tol and \
            abs(vd - self.vel[3]) <= self.a_max * dt * tol
        if on:
            self.pos[3] = q[3]
        else:
            # delta: a PD servo on the command (100 rad/s, critically damped) with the
            # command's velocity as feed-forward, its acceleration saturated at a_max; it
            # stays on the servo until it has converged (a jump onto the command as soon
            # as one tick allows it would leave a velocity no next tick can brake within
            # a_max: a limit cycle of a few encoder counts)
            x, v = old[3], self.vel[3]
            w = SERVO_BANDWIDTH
            # (the error at this tick, x + v dt, not at the last: else it settles a tick
            # ahead of a moving command, never back on it)
            acc = w * w * (q[3] - x - v * dt) + 2.0 * w * (q_vel[3] - v)
            acc = max(-self.a_max, min(self.a_max, acc))
            v1 = max(-self.v_max[3], min(self.v_max[3], v + acc * dt))
            x1 = x + v1 * dt
            self.on_command = abs(q[3] - x1) <= 1e-9 and abs(q_vel[3] - v1) <= 1e-6
            self.pos[3] = q[3] if self.on_command else x1
        if not (on and within.all()):
            self.limit_events += 1
        if self.stuck is not None:
            self.pos[self.stuck] = old[self.stuck]
            if self.stuck == 3:
                self.on_command = False
        self.vel = (self.pos - old) / dt
        return self.pos.copy()

    def measured(self, q=None) -> np.ndarray:
        """Return positions (default: the current ones) quantized at the resolution."""
        q = self.pos if q is None else np.asarray(q, dtype=float)
        r = self.resolution
        return np.where(r > 0, np.round(q / np.where(r > 0, r, 1.0)) * r, q)


def follow_pose(mech, q_prev, q, pose_prev, max_step=0.02):
    """
    Return the pose of actuator positions ``q`` reached continuously from ``q_prev``.

    Forward kinematics by continuation: Newton from ``pose_prev`` (the pose of ``q_prev``) at
    sub-steps of at most ``max_step`` (rad or m) of the actuator motion, keeping the sign of
    det A: a physical robot cannot jump to another assembly mode between two samples, while
    plain Newton from the last pose can when the actuators moved far. None if the motion
    leaves the workspace or crosses a type-2 singularity.
    """
    q_prev = np.asarray(q_prev, dtype=float)
    q = np.asarray(q, dtype=float)
    det0 = mech.det_a(pose_prev, float(q_prev[3]))
    if not math.isfinite(det0) or det0 == 0.0:
        return None
    n = max(1, int(math.ceil(float(np.max(np.abs(q - q_prev))) / max_step)))
    pose = tuple(pose_prev)
    for i in range(1, n + 1):
        qi = q_prev + (q - q_prev) * (i / n)
        new = mech.forward_kinematics(qi[:3], float(qi[3]), guess=pose)
        if not np.all(np.isfinite(new)):
            return None
        det = mech.det_a(new, float(qi[3]))
        if not math.isfinite(det) or det * det0 <= 0.0:
            return None
        pose = tuple(float(v) for v in new)
    return pose


def nearest_assembly(mech, q, pose, accept=None):
    """
    Return the assembly mode of actuator positions ``q`` nearest ``pose``, or None.

    All assembly modes come from the all-modes forward kinematics; ``accept(mode)`` may
    exclude some. The distance is |dx, dy| + |dphi| (phi wrapped).
    """
    try:
        modes = mech.forward_kinematics(q[:3], float(q[3]))
    except ValueError:
        return None
    best, dist = None, math.inf
    for m in modes:
        if accept is not None and not accept(m):
            continue
        d = math.hypot(m[0] - pose[0], m[1] - pose[1]) + \
            abs(math.remainder(m[2] - pose[2], 2 * math.pi))
        if d < dist:
            best, dist = tuple(float(v) for v in m), d
    return best


def mechanism_points(mech, theta, delta, pose):
    """
    Return base joints G (3, 2), elbows M (3, 2), platform points P (3, 2) for the markers.

    ``theta`` and ``delta`` are the (measured) actuator positions, ``pose`` the platform pose.
    """
    m = mech.elbows(np.asarray(theta, dtype=float), delta)
    g = np.array(mech.base_joints, dtype=float)
    for pa in mech.prismatic:
        ux, uy = pa.direction
        g[pa.chain - 1] += float(delta) * np.array([ux, uy])
    c, s = math.cos(pose[2]), math.sin(pose[2])
    pp = np.asarray(mech.platform_points, dtype=float)
    p = np.column_stack([pose[0] + c * pp[:, 0] - s * pp[:, 1],
                         pose[1] + s * pp[:, 0] + c * pp[:, 1]])
    return g, m, p


def singularity_colour(abs_det_a: float, good: float = 0.1):
    """Return (r, g, b): green at ``|det A| >= good``, red at 0 (NaN: red)."""
    if not math.isfinite(abs_det_a):
        return (1.0, 0.0, 0.0)
    f = min(max(abs_det_a / good, 0.0), 1.0)
    return (1.0 - f, f, 0.0)


class MeasuredPose:
    """
    The platform pose of measured actuator positions, followed from one reading to the next.

    The pose of the mock and of the bed's visualizer: :func:`follow_pose` from the pose of
    the previous positions; when the continuation fails (a motion that left the workspace
    between two readings), the assembly mode nearest the previous pose on the side of the
    type-2 loci where the robot was (``failures`` counts the readings with neither).
    """

    def __init__(self, mech, q0, pose0):
        self.mech = mech
        self.q = np.asarray(q0, dtype=float).copy()     # (4,) of ``pose``
        self.pose = tuple(float(v) for v in pose0)
        self.failures = 0

    def update(self, q) -> Optional[tuple]:
        """Return the pose (x, y, phi) of positions ``q`` (4,), or None (kept as it was)."""
        q = np.asarray(q, dtype=float)
        if not np.any(q != self.q):
            return self.pose
        pose = follow_pose(self.mech, self.q, q, self.pose)
        if pose is None:
            sign = math.copysign(1.0, self.mech.det_a(self.pose, float(self.q[3])))
            pose = nearest_assembly(self.mech, q, self.pose,
                                    lambda m: self.mech.det_a(m, float(q[3])) * sign > 0.0)
        if pose is None:
            self.failures += 1               # no assembly (inconsistent while slewing)
            return None
        self.pose = tuple(float(v) for v in pose)
        self.q = q.copy()
        return self.pose
