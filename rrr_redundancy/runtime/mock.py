"""
Simulated actuators of the mock driver and the geometry of the RViz markers (pure logic).

Four actuators (theta_1..3 in rad, delta in m) with position and velocity limits, delta also
with an acceleration limit, read back quantized at the resolution (0.025 deg, 40 um).

Model: an ideal servo for feasible command streams. At each tick the latest command is
applied exactly when it is within the position limits, within one tick's travel at v_max of
the current positions (so the positions never jump, whatever the commands did, e.g. after
dropped commands), within the :class:`~.gates.StepGate` rules (per-actuator velocity limit
over the commands' stamps, plus slack) and, for delta, the
change of its commanded velocity is within ``a_max (dt + slack)``; otherwise the actuators
slew toward it, thetas at v_max, delta with a braking-curve tracker at v_max and a_max.
``at_command`` says whether the positions are those of a command (the measured pose is then
stamped with the command's stamp, see docs/nodes.md).

Faults: ``drop`` (commands ignored), ``delay`` (commands applied ``delay`` s late), ``stuck``
(one actuator frozen).
"""

from __future__ import annotations

import collections
import math
from typing import Optional, Sequence

import numpy as np

from .gates import JOINT_NAMES, StepGate

RESOLUTION = (math.radians(0.025),) * 3 + (40e-6,)


class MockActuators:
    """The four simulated actuators."""

    def __init__(self, initial, lower, upper, v_max, a_max_delta=15.0,
                 resolution: Sequence[float] = RESOLUTION, slack: float = 5e-3):
        self.pos = np.array(initial, dtype=float)
        self.vel = np.zeros(4)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.v_max = np.asarray(v_max, dtype=float)
        self.a_max = float(a_max_delta)
        self.resolution = np.asarray(resolution, dtype=float)
        self.slack = float(slack)
        self.steps = StepGate(self.v_max, slack)
        self.steps.accept(0, self.pos)
        self.command = None            # (stamp_ns, q (4,), delta velocity)
        self.applied_stamp: Optional[int] = None
        self.applied_vel = 0.0
        self.at_command = False
        self.queue = collections.deque()
        self.drop = False
        self.delay = 0.0
        self.stuck: Optional[int] = None
        self.limit_events = 0
        self.received = 0

    def reset(self, q):
        """Put the actuators at ``q`` (at rest), as if they had been moved there."""
        self.pos = np.array(q, dtype=float)
        self.vel = np.zeros(4)
        self.steps.reset()
        self.steps.accept(0, self.pos)
        self.command = None
        self.applied_stamp = None
        self.applied_vel = 0.0
        self.at_command = False

    def set_stuck(self, name: str):
        """Freeze the actuator called ``name`` ('' for none)."""
        if name in ('', None):
            self.stuck = None
            return
        if name not in JOINT_NAMES:
            raise ValueError(f'unknown actuator {name!r}; known: {list(JOINT_NAMES)}')
        self.stuck = JOINT_NAMES.index(name)

    def on_command(self, stamp_ns: int, q, delta_velocity: float, now_ns: int):
        """Queue a command (positions ordered as JOINT_NAMES)."""
        self.received += 1
        if self.drop:
            return
        self.queue.append((now_ns, (int(stamp_ns), np.array(q, dtype=float),
                                    float(delta_velocity))))

    def step(self, dt: float, now_ns: int):
        """Advance the simulation by ``dt`` seconds."""
        while self.queue and (now_ns - self.queue[0][0]) * 1e-9 >= self.delay:
            self.command = self.queue.popleft()[1]
        old = self.pos.copy()
        if self.command is not None:
            stamp, q, vd = self.command
            if self.applied_stamp != stamp or not np.array_equal(q, self.pos):
                self._track(stamp, np.clip(q, self.lower, self.upper), vd, dt)
        if self.stuck is not None:
            self.pos[self.stuck] = old[self.stuck]
            if self.at_command and self.command is not None and \
                    self.command[1][self.stuck] != old[self.stuck]:
                self.at_command = False
        self.vel = (self.pos - old) / dt if dt > 0 else np.zeros(4)

    def _track(self, stamp, q, vd, dt):
        feasible = False
        in_reach = bool(np.all(np.abs(q - self.pos) <= self.v_max * dt * (1.0 + 1e-9)))
        if self.at_command and in_reach and self.steps.check(stamp, q) is None:
            feasible = True
            if self.applied_stamp is not None:
                dts = max((stamp - self.applied_stamp) * 1e-9, 0.0)
                feasible = abs(vd - self.applied_vel) <= \
                    self.a_max * (dts + self.slack) * 1.001
        elif not self.at_command:
            feasible = in_reach          # catching up after a slew: within one tick's travel
        if feasible:
            self.pos = q.copy()
            self.steps.accept(stamp, q)
            self.applied_stamp, self.applied_vel = stamp, vd
            self.at_command = True
            return
        self.limit_events += 1
        self.at_command = False
        lim = self.v_max[:3] * dt
        self.pos[:3] += np.clip(q[:3] - self.pos[:3], -lim, lim)
        # delta: braking curve plus feed-forward, within v_max and a_max
        x, v = self.pos[3], self.applied_vel
        e = q[3] - x
        v_des = vd + math.copysign(min(abs(e) / dt, math.sqrt(1.6 * self.a_max * abs(e))), e)
        v_des = max(-self.v_max[3], min(self.v_max[3], v_des))
        acc = max(-self.a_max, min(self.a_max, (v_des - v) / dt))
        v1 = v + acc * dt
        self.pos[3] = x + 0.5 * (v + v1) * dt
        self.applied_vel = v1

    def measured(self) -> np.ndarray:
        """Return the positions quantized at the resolution."""
        r = self.resolution
        return np.where(r > 0, np.round(self.pos / np.where(r > 0, r, 1.0)) * r, self.pos)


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
