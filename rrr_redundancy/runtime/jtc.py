"""
Trajectory handling of ros2_control's joint_trajectory_controller (JTC), in numpy (no ROS).

The mock driver uses it in place of controller_manager + JTC: it validates the
``trajectory_msgs/JointTrajectory`` messages (already converted to :class:`TrajectoryArrays`),
takes them over at an update tick and samples the active trajectory at its ticks.

Read from ros-controls/ros2_controllers, branch ``jazzy`` at commit
ed360c97d6e9e74cb884e3e39a949d987cd15c11: ``joint_trajectory_controller/src/trajectory.cpp``
(``Trajectory::sample``, ``interpolate_between_points``, ``set_point_before_trajectory_msg``),
``src/joint_trajectory_controller.cpp`` (``validate_trajectory_msg``, ``topic_callback``,
``update``, ``fill_partial_goal``, ``sort_to_local_joint_order``, ``set_hold_position``),
``include/joint_trajectory_controller/trajectory.hpp``, ``doc/trajectory.rst`` and
``src/joint_trajectory_controller_parameters.yaml``.

What the JTC does
-----------------
* **Reception.** ``topic_callback`` validates the message (:func:`validate`, with the node's
  clock at reception as ``now``) and stores it; an invalid one is dropped with an error log.
* **Take-over.** At the next ``update(time, period)`` the stored message, if new, has its
  missing joints filled (``fill_partial_goal``: the position on the joint's position command
  interface, i.e. the last commanded position, velocity and acceleration 0, see
  :func:`to_controller_order`), is sorted to the controller's joint order and **replaces the
  current trajectory entirely** ("the current implementation just forgets the old
  trajectory"). At the first sample of the new trajectory the JTC records the *state before
  the trajectory* (``set_point_before_trajectory_msg``):

  - ``interpolate_from_desired_state: false`` (default): the measured state read at this
    tick, at the time ``time`` of this tick;
  - ``true`` (or the deprecated ``open_loop_control``): the last commanded state
    ``last_commanded_state_``, at ``last_commanded_time_``, the time of the tick that wrote
    it (or ``time`` if nothing was commanded yet). Note that this command was sampled one
    period ahead (below), so the state is that of ``t_prev + period`` stamped ``t_prev``.

  The trajectory starts at ``header.stamp``, or, when the stamp is 0, at the time of that
  first sample (the take-over tick, not the reception). If the state lacks velocities or
  accelerations and the first point has them, they are taken as zero.
* **Sampling in update().** ``traj_time_`` starts at the take-over tick's ``time`` and then
  advances by ``period * speed_scaling`` (so it is the tick time at scaling 1). Each tick
  samples twice: ``state_desired_`` at ``traj_time_`` (published as the reference, used for
  the tolerances) and ``command_next_`` at ``traj_time_ + update_period`` -- **what is
  written to the command interfaces is the trajectory one period ahead**.
* **Spline** (``interpolation_method: splines``, the default), per segment, from the fields
  both ends have: positions only -> linear (velocity = slope, acceleration 0); positions and
  velocities -> cubic Hermite; positions, velocities and accelerations -> quintic Hermite.
  A segment is ``[t_i, t_{i+1})``: sampling exactly at a point evaluates the segment that
  starts there (for linear, the velocity is the outgoing slope).
* **Before the first point:** the same spline (same degree, the state padded with zeros) from
  the state before the trajectory, at its time, to the first point at ``start +
  time_from_start[0]``. So a stamp in the future does **not** wait: the motion towards the
  first point starts at the take-over. If the first point's time is not after the state's
  time (``time_from_start[0] == 0`` with stamp 0, or a stamp in the past), there is no
  such segment: the sample jumps straight into the trajectory (mid-way for a past stamp).
* **Before the state's time** ``Trajectory::sample`` returns false and nothing is sampled
  (the controller then writes no command; ``query_state`` answers "earlier than the current
  trajectory start time"). It cannot happen in ``update()``, whose times only grow.
* **At and after the last point** (``sample_time >= start + time_from_start[-1]``): the last
  point as given, with missing velocities/accelerations filled with 0. Positions hold, but a
  last point with non-zero velocities (``allow_nonzero_velocity_at_trajectory_end``) keeps
  *commanding that velocity* (and acceleration) while the position holds, until a new
  trajectory comes (or ``cmd_timeout``, counted from the last point, makes it hold position).
* ``interpolation_method: none``: before the first point the state before the trajectory, in
  ``[t_i, t_{i+1})`` point ``i + 1`` as given (no derivative computed), after the end as
  above.

This model
----------
:class:`ActiveTrajectory` samples with exactly these rules, for an array of times at once,
statelessly; the JTC searches segments from the previous sample on (equal results for
non-decreasing times, which is how ``update()`` samples at speed scaling 1). Fields the JTC
leaves empty (``none`` only) are NaN here. The caller runs the tick loop; per tick ``t`` of
period ``P``:

1. a message validated at reception (``validate(traj, joints, now_ns=reception)``) and not
   yet taken over: ``active.replace(to_controller_order(traj, joints, last_cmd_pos), t,
   measured_pos, measured_vel)``, or with interpolate_from_desired_state
   ``active.replace(..., t, *last_command, state_time_ns=t_prev)``;
2. ``active.sample([t, t + P])``: the reference, and the command to write.

Differences from the JTC: no goal/path tolerances, ``constraints``, ``goal_time`` or
``cmd_timeout`` (hence never "hold position" after a violation), no action interface (no
goal handles, no ``set_success_trajectory_point``, no decelerate on cancel), no
``angle_wraparound`` for continuous joints, no effort fields, no speed scaling, no
``allow_integration_in_goal_trajectories`` (positions are required), no PID adapter.
:func:`validate` is stricter than ``validate_trajectory_msg`` in four ways (each message says
so): repeated joint names, non-finite values, a negative stamp, and accelerations without
velocities (the JTC accepts the last one, but its spline then has no branch for it and
samples positions of 0).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

#: nanoseconds per second
NS_PER_S = 1_000_000_000
#: tolerance of the JTC's zero-final-velocity check: ``std::numeric_limits<float>::epsilon()``
FLOAT_EPSILON = 2.0 ** -23
#: the values of the ``interpolation_method`` parameter
INTERPOLATION_METHODS = ('splines', 'none')


def _fmt_s(ns: int) -> str:
    """Format a time or duration in ns as seconds, e.g. ``'0.004 s'``."""
    return f'{int(ns) / NS_PER_S:.9g} s'


def _as_float_array(value, field: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f'{field} is not a numeric array: {exc}') from None
    arr.setflags(write=False)
    return arr


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


@dataclass(frozen=True, eq=False)
class TrajectoryArrays:
    """
    A ``trajectory_msgs/JointTrajectory`` as arrays (n points, m joints, SI units).

    Fields:

    * ``joint_names``: tuple of m str, the order of the columns;
    * ``stamp_ns``: int, ``header.stamp`` in ns; 0 means "start now" (at the take-over);
    * ``time_from_start_ns``: int64 array (n,), each point's ``time_from_start`` in ns;
    * ``positions``: float array (n, m), rad or m;
    * ``velocities``: float array (n, m) in rad/s or m/s, or None (empty in every point);
    * ``accelerations``: float array (n, m) in rad/s^2 or m/s^2, or None.

    The arrays are read-only copies; an empty ``velocities``/``accelerations`` array becomes
    None. Construction only converts types (ValueError naming the field if it cannot); the
    shapes and values are checked by :func:`validate`.
    """

    joint_names: Tuple[str, ...]
    stamp_ns: int
    time_from_start_ns: np.ndarray
    positions: np.ndarray
    velocities: Optional[np.ndarray] = None
    accelerations: Optional[np.ndarray] = None

    def __post_init__(self):
        names = tuple(self.joint_names)
        for i, name in enumerate(names):
            if not isinstance(name, str):
                raise ValueError(f'joint_names[{i}] {name!r} is not a str')
        object.__setattr__(self, 'joint_names', names)
        if not _is_int(self.stamp_ns):
            raise ValueError(f'stamp_ns {self.stamp_ns!r} is not an int (ns)')
        object.__setattr__(self, 'stamp_ns', int(self.stamp_ns))
        try:
            tfs = np.array(self.time_from_start_ns)
        except (TypeError, ValueError) as exc:
            raise ValueError(f'time_from_start_ns is not an array: {exc}') from None
        if tfs.size == 0:
            tfs = tfs.astype(np.int64)
        if tfs.dtype.kind not in 'iu':
            raise ValueError(
                f'time_from_start_ns has dtype {tfs.dtype}, not integers (ns): {tfs!r}')
        tfs = tfs.astype(np.int64)
        tfs.setflags(write=False)
        object.__setattr__(self, 'time_from_start_ns', tfs)
        object.__setattr__(self, 'positions', _as_float_array(self.positions, 'positions'))
        for field in ('velocities', 'accelerations'):
            value = getattr(self, field)
            if value is not None:
                value = _as_float_array(value, field)
                if value.size == 0:
                    value = None
            object.__setattr__(self, field, value)

    @property
    def n_points(self) -> int:
        """Return the number of points n."""
        return int(self.time_from_start_ns.size)


def hold_position_trajectory(joints: Sequence[str], positions) -> TrajectoryArrays:
    """
    Return the JTC's hold-position trajectory at ``positions`` ((m,), rad or m).

    The JTC starts every activation with it (``set_hold_position``: stamp 0, one point at
    ``time_from_start`` 0 with the measured positions), so the first tick commands those
    positions at zero velocity and acceleration.
    """
    pos = np.asarray(positions, dtype=float).reshape(1, -1)
    return TrajectoryArrays(tuple(joints), 0, np.zeros(1, dtype=np.int64), pos)


def _first_nonfinite(arr: np.ndarray) -> Optional[Tuple[int, int]]:
    bad = np.argwhere(~np.isfinite(arr))
    return None if bad.size == 0 else (int(bad[0][0]), int(bad[0][1]))


def _structure_error(traj: TrajectoryArrays, joint_count: int,
                     interpolation_method: str) -> Optional[str]:
    """Check shapes, times and values (rules that do not depend on the controller)."""
    n = traj.n_points
    tfs = traj.time_from_start_ns
    if tfs.ndim != 1:
        return f'time_from_start_ns has shape {tfs.shape}, expected (n points,)'
    if n == 0:
        return 'points is empty: time_from_start_ns has 0 entries'
    for field in ('positions', 'velocities', 'accelerations'):
        arr = getattr(traj, field)
        if arr is None:
            continue
        if arr.ndim != 2 or arr.shape[0] != n:
            return (f'{field} has shape {arr.shape}, expected (n points, m joints) = '
                    f'({n}, {joint_count})')
        if arr.shape[1] != joint_count:
            return (f'points[0].{field} has {arr.shape[1]} values, joint_names has '
                    f'{joint_count} (every point must have one value per joint)')
    for i in range(1, n):
        if tfs[i] <= tfs[i - 1]:
            return (f'points[{i}].time_from_start {_fmt_s(tfs[i])} is not after '
                    f'points[{i - 1}] ({_fmt_s(tfs[i - 1])}): times must increase strictly')
    for field in ('positions', 'velocities', 'accelerations'):
        arr = getattr(traj, field)
        if arr is not None:
            bad = _first_nonfinite(arr)
            if bad is not None:
                i, j = bad
                return (f'points[{i}].{field}[{j}] (joint {traj.joint_names[j]!r}) is '
                        f'{arr[i, j]}, not finite (a check the JTC does not make)')
    if (interpolation_method == 'splines' and traj.accelerations is not None
            and traj.velocities is None):
        return ('accelerations are given without velocities: the JTC accepts this but its '
                'spline has no case for it and samples positions of 0; give velocities too')
    return None


def validate(traj: TrajectoryArrays, joints: Sequence[str], now_ns: int,
             allow_nonzero_velocity_at_trajectory_end: bool = False,
             allow_partial_joints_goal: bool = False,
             interpolation_method: str = 'splines') -> Optional[str]:
    """
    Return why the JTC would reject ``traj``, or None if it accepts it.

    ``joints`` are the controller's joints (parameter ``joints``), ``now_ns`` the node's clock
    (ns) when the message is received. The rules of ``validate_trajectory_msg``: joint names
    empty, unknown or (unless ``allow_partial_joints_goal``) missing; no points; a point whose
    positions (required) or velocities/accelerations (may be empty) do not have one value per
    joint; ``time_from_start`` not strictly increasing; a non-zero stamp whose last point
    ends before ``now_ns``; a last point with a velocity above float epsilon unless
    ``allow_nonzero_velocity_at_trajectory_end``. Stricter than the JTC: repeated joint
    names, a negative stamp, non-finite values, and (for ``splines``) accelerations without
    velocities. The message names the field and its value.
    """
    if interpolation_method not in INTERPOLATION_METHODS:
        raise ValueError(f'interpolation_method {interpolation_method!r} is not one of '
                         f'{INTERPOLATION_METHODS}')
    joints = tuple(joints)
    names = traj.joint_names
    if not names:
        return 'joint_names is empty'
    for i, name in enumerate(names):
        if name not in joints:
            return (f'joint_names[{i}] {name!r} is not a joint of the controller '
                    f'{list(joints)}')
    for i, name in enumerate(names):
        first = names.index(name)
        if first != i:
            return (f'joint_names[{i}] {name!r} repeats joint_names[{first}] (a check the JTC '
                    'does not make)')
    missing = [name for name in joints if name not in names]
    if missing and not allow_partial_joints_goal:
        return (f'joint_names {list(names)} lacks the controller joints {missing} and '
                'allow_partial_joints_goal is false')
    error = _structure_error(traj, len(names), interpolation_method)
    if error is not None:
        return error
    tfs = traj.time_from_start_ns
    if traj.stamp_ns < 0:
        return f'header.stamp {traj.stamp_ns} ns is negative (a check the JTC does not make)'
    if traj.stamp_ns != 0:
        end_ns = traj.stamp_ns + int(tfs[-1])
        if end_ns < now_ns:
            return (f'header.stamp {_fmt_s(traj.stamp_ns)} + points[{len(tfs) - 1}]'
                    f'.time_from_start {_fmt_s(tfs[-1])} ends at {_fmt_s(end_ns)}, before '
                    f'now ({_fmt_s(now_ns)})')
    if traj.velocities is not None and not allow_nonzero_velocity_at_trajectory_end:
        last = traj.velocities[-1]
        for j, v in enumerate(last):
            if abs(v) > FLOAT_EPSILON:
                return (f'points[{len(tfs) - 1}].velocities[{j}] (joint {names[j]!r}) of the '
                        f'last point is {float(v)!r}, not zero, and '
                        'allow_nonzero_velocity_at_trajectory_end is false')
    return None


def to_controller_order(traj: TrajectoryArrays, joints: Sequence[str],
                        hold_positions=None) -> TrajectoryArrays:
    """
    Return ``traj`` with its columns in the controller's joint order ``joints``.

    A controller joint missing from ``traj`` (a partial goal) is filled as by the JTC's
    ``fill_partial_goal``: at every point its position is ``hold_positions[j]`` ((len(joints),)
    in the controller's order, rad or m: the position on the joint's position command
    interface at the take-over, i.e. the last commanded position), its velocity and
    acceleration 0 (where the trajectory has them). ValueError for an unknown or repeated
    name, or a missing joint without ``hold_positions``.
    """
    joints = tuple(joints)
    names = traj.joint_names
    for i, name in enumerate(names):
        if name not in joints:
            raise ValueError(f'joint_names[{i}] {name!r} is not a joint of the controller '
                             f'{list(joints)}')
        if names.index(name) != i:
            raise ValueError(f'joint_names[{i}] {name!r} repeats '
                             f'joint_names[{names.index(name)}]')
    if names == joints:
        return traj
    missing = [j for j, name in enumerate(joints) if name not in names]
    hold = None
    if missing:
        if hold_positions is None:
            raise ValueError(f'joints {[joints[j] for j in missing]} are missing from '
                             'joint_names and no hold_positions were given')
        hold = np.asarray(hold_positions, dtype=float)
        if hold.shape != (len(joints),):
            raise ValueError(f'hold_positions has shape {hold.shape}, expected '
                             f'({len(joints)},) (one per controller joint)')
        bad = [j for j in missing if not math.isfinite(hold[j])]
        if bad:
            raise ValueError(f'hold_positions[{bad[0]}] (joint {joints[bad[0]]!r}) is '
                             f'{hold[bad[0]]}, not finite')
    columns = [names.index(name) if name in names else -1 for name in joints]

    def remap(arr: Optional[np.ndarray], fill) -> Optional[np.ndarray]:
        if arr is None:
            return None
        if arr.ndim != 2 or arr.shape[1] != len(names):
            raise ValueError(f'an array has shape {arr.shape}, expected (n points, '
                             f'{len(names)} joints)')
        out = np.empty((arr.shape[0], len(joints)))
        for j, c in enumerate(columns):
            out[:, j] = arr[:, c] if c >= 0 else fill(j)
        return out

    return TrajectoryArrays(
        joints, traj.stamp_ns, traj.time_from_start_ns,
        remap(traj.positions, lambda j: hold[j]),
        remap(traj.velocities, lambda j: 0.0),
        remap(traj.accelerations, lambda j: 0.0))


class TrajectorySample(NamedTuple):
    """
    The JTC's samples at k times.

    ``positions``, ``velocities``, ``accelerations``: float arrays (k, m) in rad or m, per s,
    per s^2. ``valid``: bool array (k,), False where the time is before the state before the
    trajectory (``Trajectory::sample`` returns false there): those rows are NaN.
    """

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    valid: np.ndarray


def spline_coefficients(pa, va, aa, pb, vb, ab, duration_s, degree: int) -> np.ndarray:
    """
    Return the JTC's spline coefficients (n, m, 6) of n segments, vectorized.

    Segment i goes from state a at 0 to state b at ``duration_s[i]``: ``pa`` .. ``ab``
    (n, m), ``duration_s`` (n,) s. The formulas of ``interpolate_between_points``;
    ``degree`` 1, 3 or 5. A duration that is not positive gives the constant ``pa`` (the
    JTC's zero-duration guard; such a segment is never sampled).
    """
    pa, va, aa, pb, vb, ab = (np.asarray(x, dtype=float) for x in (pa, va, aa, pb, vb, ab))
    c = np.zeros(pa.shape + (6,))
    c[..., 0] = pa
    if degree >= 3:
        c[..., 1] = va
    if degree == 5:
        c[..., 2] = 0.5 * aa
    d = np.asarray(duration_s, dtype=float)
    ok = d > 0.0
    if not ok.any():
        return c
    T1 = np.where(ok, d, 1.0)[:, None]
    T2, T3, T4, T5 = T1 ** 2, T1 ** 3, T1 ** 4, T1 ** 5
    new = np.zeros_like(c)
    if degree == 1:
        new[..., 1] = (pb - pa) / T1
    elif degree == 3:
        new[..., 1] = va
        new[..., 2] = (-3.0 * pa + 3.0 * pb - 2.0 * va * T1 - vb * T1) / T2
        new[..., 3] = (2.0 * pa - 2.0 * pb + va * T1 + vb * T1) / T3
    else:
        new[..., 1] = va
        new[..., 2] = 0.5 * aa
        new[..., 3] = (-20.0 * pa + 20.0 * pb - 3.0 * aa * T2 + ab * T2
                       - 12.0 * va * T1 - 8.0 * vb * T1) / (2.0 * T3)
        new[..., 4] = (30.0 * pa - 30.0 * pb + 3.0 * aa * T2 - 2.0 * ab * T2
                       + 16.0 * va * T1 + 14.0 * vb * T1) / (2.0 * T4)
        new[..., 5] = (-12.0 * pa + 12.0 * pb - aa * T2 + ab * T2
                       - 6.0 * va * T1 - 6.0 * vb * T1) / (2.0 * T5)
    new[..., 0] = pa
    c[ok] = new[ok]
    return c


def evaluate_spline(coef: np.ndarray, tau: np.ndarray):
    """Evaluate coefficients (k, m, 6) at tau (k,) s: positions, velocities, accelerations."""
    e = np.arange(6.0)
    powers = tau[:, None] ** e                  # (k, 6): tau ** 0 .. tau ** 5
    w = np.zeros((len(tau), 6, 3))              # the weights of each coefficient in p, v, a
    w[:, :, 0] = powers
    w[:, 1:, 1] = e[1:] * powers[:, :5]
    w[:, 2:, 2] = (e[2:] * (e[2:] - 1.0)) * powers[:, :4]
    out = coef @ w                              # (k, m, 3): one product for the three
    return out[..., 0], out[..., 1], out[..., 2]


class ActiveTrajectory:
    """
    The JTC's current trajectory: replaced by each new one, sampled at the ticks.

    ``joints``: the controller's joints (m names, the order of every array);
    ``interpolation_method``: ``'splines'`` (default) or ``'none'`` (see the module).
    """

    def __init__(self, joints: Sequence[str], interpolation_method: str = 'splines'):
        if interpolation_method not in INTERPOLATION_METHODS:
            raise ValueError(f'interpolation_method {interpolation_method!r} is not one of '
                             f'{INTERPOLATION_METHODS}')
        self._joints = tuple(joints)
        if not self._joints:
            raise ValueError('joints is empty')
        self._method = interpolation_method
        self._traj: Optional[TrajectoryArrays] = None

    @property
    def joints(self) -> Tuple[str, ...]:
        """Return the controller's joint names."""
        return self._joints

    @property
    def interpolation_method(self) -> str:
        """Return ``'splines'`` or ``'none'``."""
        return self._method

    @property
    def has_trajectory(self) -> bool:
        """Return whether a trajectory was taken over (the JTC's has_active_trajectory)."""
        return self._traj is not None

    @property
    def trajectory(self) -> Optional[TrajectoryArrays]:
        """Return the active trajectory, in the controller's joint order (None before any)."""
        return self._traj

    def _require(self) -> TrajectoryArrays:
        if self._traj is None:
            raise RuntimeError('no trajectory yet: call replace() first')
        return self._traj

    @property
    def start_ns(self) -> int:
        """Return the start time (ns): header.stamp, or the take-over tick if it is 0."""
        self._require()
        return self._start_ns

    @property
    def state_time_ns(self) -> int:
        """Return the time (ns) of the state before the trajectory (nothing samples before)."""
        self._require()
        return self._state_time_ns

    @property
    def end_ns(self) -> int:
        """Return the time (ns) of the last point: the trajectory holds from then on."""
        self._require()
        return int(self._knots[-1])

    @property
    def first_point_ns(self) -> int:
        """Return the time (ns) of the first point (the end of the segment from the state)."""
        self._require()
        return int(self._knots[1])

    def replace(self, traj: TrajectoryArrays, arrival_ns: int, state_pos, state_vel=None,
                state_acc=None, *, state_time_ns: Optional[int] = None) -> None:
        """
        Make ``traj`` the active trajectory, forgetting the current one (JTC take-over).

        ``traj``: in the controller's joint order (see :func:`to_controller_order`), already
        validated at reception by :func:`validate` (only its structure is checked again
        here). ``arrival_ns``: the update tick that takes it over; the start when its stamp
        is 0. ``state_pos`` (m,), ``state_vel``/``state_acc`` (m,) or None (taken as 0
        where the spline needs them): the state the trajectory starts from, at
        ``state_time_ns`` (default ``arrival_ns``). The caller chooses it as the JTC
        would: by default (``interpolate_from_desired_state: false``) the measured state at
        this tick; with ``interpolate_from_desired_state: true`` the last command written
        (the sample at ``t_prev + period``), with ``state_time_ns = t_prev`` the tick that
        wrote it. ValueError naming the field for a bad trajectory or state.
        """
        if traj.joint_names != self._joints:
            raise ValueError(f'joint_names {list(traj.joint_names)} is not the controller '
                             f'order {list(self._joints)}: use to_controller_order()')
        error = _structure_error(traj, len(self._joints), self._method)
        if error is not None:
            raise ValueError(error)
        if traj.stamp_ns < 0:
            raise ValueError(f'header.stamp {traj.stamp_ns} ns is negative')
        for name, value in (('arrival_ns', arrival_ns), ('state_time_ns', state_time_ns)):
            if not _is_int(value) and not (name == 'state_time_ns' and value is None):
                raise ValueError(f'{name} {value!r} is not an int (ns)')
        m = len(self._joints)
        state = {}
        for name, value in (('state_pos', state_pos), ('state_vel', state_vel),
                            ('state_acc', state_acc)):
            if value is None:
                if name == 'state_pos':
                    raise ValueError('state_pos is required')
                state[name] = None
                continue
            arr = np.array(value, dtype=float)
            if arr.shape != (m,):
                raise ValueError(f'{name} has shape {arr.shape}, expected ({m},)')
            if not np.all(np.isfinite(arr)):
                j = int(np.argmin(np.isfinite(arr)))
                raise ValueError(f'{name}[{j}] (joint {self._joints[j]!r}) is {arr[j]}, '
                                 'not finite')
            state[name] = arr
        arrival_ns = int(arrival_ns)
        state_time = arrival_ns if state_time_ns is None else int(state_time_ns)
        start = traj.stamp_ns if traj.stamp_ns != 0 else arrival_ns
        knots = np.concatenate(([state_time], start + traj.time_from_start_ns))
        n = traj.n_points
        pos = traj.positions
        has_vel = traj.velocities is not None
        has_acc = traj.accelerations is not None
        degree = 5 if has_vel and has_acc else 3 if has_vel else 1
        zeros = np.zeros((n, m))
        vel = traj.velocities if has_vel else zeros
        acc = traj.accelerations if has_acc else zeros
        # the state before the trajectory, padded as set_point_before_trajectory_msg does
        s_pos = state['state_pos']
        s_vel = state['state_vel'] if state['state_vel'] is not None else np.zeros(m)
        s_acc = state['state_acc'] if state['state_acc'] is not None else np.zeros(m)
        ext_pos = np.vstack((s_pos, pos))
        ext_vel = np.vstack((s_vel, vel))
        ext_acc = np.vstack((s_acc, acc))
        # segment j goes from knot j to knot j + 1 (j = 0: from the state)
        duration_s = np.diff(knots).astype(float) / NS_PER_S
        coef = spline_coefficients(ext_pos[:-1], ext_vel[:-1], ext_acc[:-1], ext_pos[1:],
                                   ext_vel[1:], ext_acc[1:], duration_s, degree)
        # interpolation 'none': the raw points, NaN where the JTC leaves a field empty
        nan = np.full((n, m), np.nan)
        raw_vel = np.vstack((
            state['state_vel'] if state['state_vel'] is not None
            else np.zeros(m) if has_vel else np.full(m, np.nan),
            vel if has_vel else nan))
        raw_acc = np.vstack((
            state['state_acc'] if state['state_acc'] is not None
            else np.zeros(m) if has_acc else np.full(m, np.nan),
            acc if has_acc else nan))
        self._traj = traj
        self._start_ns = start
        self._state_time_ns = state_time
        self._knots = knots
        self._coef = coef
        self._degree = degree
        self._ext_pos, self._raw_vel, self._raw_acc = ext_pos, raw_vel, raw_acc
        self._hold = (pos[-1].copy(), vel[-1].copy(), acc[-1].copy())

    @property
    def degree(self) -> int:
        """Return the spline degree: 1 (positions), 3 (+ velocities), 5 (+ accelerations)."""
        self._require()
        return self._degree

    def sample(self, t_ns) -> TrajectorySample:
        """
        Sample the trajectory as the JTC's ``Trajectory::sample`` at the times ``t_ns``.

        ``t_ns``: 1-D integer array (k,) of times in ns (any order). Returns a
        :class:`TrajectorySample` (k, m). Before the state's time: invalid (NaN); before the
        first point: the spline from the state to the first point; in ``[t_i, t_{i+1})``:
        the spline of that segment; from the last point on: the last point (velocities and
        accelerations as given, 0 if absent).
        """
        self._require()
        t = np.asarray(t_ns)
        if t.ndim != 1 or (t.size and t.dtype.kind not in 'iu'):
            raise ValueError(f't_ns must be a 1-D integer array (ns), got shape {t.shape} '
                             f'dtype {t.dtype}')
        t = t.astype(np.int64)
        k, m = t.shape[0], len(self._joints)
        n = self._traj.n_points
        # segment j (0: from the state to point 0, j: from point j - 1 to point j) or n: hold
        seg = np.searchsorted(self._knots[1:], t, side='right')
        valid = t >= self._state_time_ns
        pos = np.full((k, m), np.nan)
        vel = np.full((k, m), np.nan)
        acc = np.full((k, m), np.nan)
        moving = valid & (seg < n)
        idx = seg[moving]
        if idx.size:
            if self._method == 'splines':
                tau = (t[moving] - self._knots[idx]) / NS_PER_S
                pos[moving], vel[moving], acc[moving] = evaluate_spline(self._coef[idx], tau)
            else:
                row = np.where(idx == 0, 0, idx + 1)   # the state, else the next point
                pos[moving] = self._ext_pos[row]
                vel[moving] = self._raw_vel[row]
                acc[moving] = self._raw_acc[row]
        holding = valid & (seg >= n)
        pos[holding], vel[holding], acc[holding] = self._hold
        return TrajectorySample(pos, vel, acc, valid)

    def state_at(self, t_ns: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Return the sampled positions, velocities, accelerations (m,) each at ``t_ns`` (ns).

        ValueError if ``t_ns`` is before the state's time (the JTC samples nothing there).
        """
        if not _is_int(t_ns):
            raise ValueError(f't_ns {t_ns!r} is not an int (ns)')
        s = self.sample(np.array([t_ns], dtype=np.int64))
        if not s.valid[0]:
            raise ValueError(f't_ns {_fmt_s(t_ns)} is before the state before the trajectory '
                             f'({_fmt_s(self._state_time_ns)}): the JTC samples nothing there')
        return s.positions[0], s.velocities[0], s.accelerations[0]

    def reached_end(self, t_ns):
        """
        Return whether ``t_ns`` (int or integer array, ns) is at or after the last point.

        The JTC's "past the final point" (``end_segment_itr == end()``); note that in
        ``update()`` it is judged on the command sample, i.e. at the tick + one period.
        """
        self._require()
        result = np.asarray(t_ns) >= self._knots[-1]
        return bool(result) if result.ndim == 0 else result


class GridSamples:
    """
    The active trajectory sampled once on the update grid, for the updates that follow.

    A controller's updates come on a fixed grid (``first_ns + i * period_ns``), and the
    active trajectory does not change between two take-overs, so its samples at the coming
    ticks are known at the take-over. Sampling them there in one vectorized call, from
    ``first_ns`` to the tick after the last point (from there on the trajectory holds), costs
    less than sampling each batch of ticks as it comes. :meth:`take` returns exactly what
    ``traj.sample(ticks)`` returns; ticks off the grid, before ``first_ns`` or past
    ``max_ticks`` are sampled directly.

    ``traj``: the :class:`ActiveTrajectory` just replaced; ``first_ns``: the take-over tick
    (ns); ``period_ns``: the update period (ns, > 0); ``max_ticks``: the most ticks sampled
    ahead (memory: 100 bytes per tick).
    """

    def __init__(self, traj: ActiveTrajectory, first_ns: int, period_ns: int,
                 max_ticks: int = 20_000):
        if period_ns <= 0:
            raise ValueError(f'period_ns {period_ns} must be > 0')
        self._traj = traj
        self._first = int(first_ns)
        self._period = int(period_ns)
        ticks = max(1, min(int(max_ticks), (traj.end_ns - self._first) // self._period + 2))
        self._s = traj.sample(self._first + self._period * np.arange(ticks, dtype=np.int64))
        # the last row is at or past the last point (a hold) unless max_ticks cut it short
        self._holds = self._first + self._period * (ticks - 1) >= traj.end_ns

    @property
    def samples(self) -> TrajectorySample:
        """Return the samples at the grid's ticks (n rows, from ``first_ns``)."""
        return self._s

    def index(self, ticks: np.ndarray) -> Optional[int]:
        """
        Return the grid row of ``ticks[0]``, or None.

        None unless ``ticks`` (k,) are consecutive ticks of the grid, all within it.
        """
        k = len(ticks)
        if k == 0:
            return None
        i0, off = divmod(int(ticks[0]) - self._first, self._period)
        if off or i0 < 0 or i0 + k > len(self._s.valid) or \
                int(ticks[-1]) - int(ticks[0]) != (k - 1) * self._period:
            return None
        return i0

    def take(self, ticks: np.ndarray) -> TrajectorySample:
        """Return the samples at ``ticks`` (k,) int64 ns, consecutive ticks of the grid."""
        k = len(ticks)
        if k == 0:
            return self._traj.sample(ticks)
        i0, off = divmod(int(ticks[0]) - self._first, self._period)
        n = len(self._s.valid)
        on_grid = off == 0 and i0 >= 0 and int(ticks[-1]) - int(ticks[0]) == (k - 1) * \
            self._period
        if not on_grid or (i0 + k > n and not self._holds):
            return self._traj.sample(ticks)
        if i0 + k <= n:
            rows = slice(i0, i0 + k)
        else:                                   # past the end: the hold, the last row
            rows = np.minimum(np.arange(i0, i0 + k), n - 1)
        s = self._s
        return TrajectorySample(s.positions[rows], s.velocities[rows], s.accelerations[rows],
                                s.valid[rows])
