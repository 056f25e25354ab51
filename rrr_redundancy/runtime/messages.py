"""
Conversions between the core's numbers and the standard ROS messages of the interface.

Planar poses are PoseStamped / Pose with z = 0 and a yaw quaternion, frame ``base``; SI units.
Stamps are handled as integer nanoseconds so that a time copied along the pipeline (pose
trajectory -> task trajectory -> actuator trajectory) compares exactly. Trajectories are
trajectory_msgs/JointTrajectory: ``header.stamp`` the absolute time of the first point,
``time_from_start`` relative to it (so the first point is at 0). The nodes publish them
serialized (:func:`trajectory_bytes`) and subscribe to them raw (:func:`as_arrays`), with the
numpy codec of :mod:`.cdr`: no Python object per point. The 100 Hz streams go the same way
(:func:`pose_bytes`, :func:`joint_state_bytes`, :func:`joint_state_of`).
"""

from __future__ import annotations

import math
from typing import Dict, Iterable, Optional, Sequence, Tuple

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose, PoseStamped
from nav_msgs.msg import Path
import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from .cdr import (decode_joint_state, decode_joint_trajectory, encode_joint_state,
                  encode_joint_trajectory, encode_pose_stamped, JointStateArrays)
from .jtc import TrajectoryArrays
from ..trajectories import Trajectory

FRAME = 'base'
ACTUATOR_NAMES = ('theta_1', 'theta_2', 'theta_3', 'delta')


def to_ns(stamp) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def from_ns(ns: int) -> Time:
    """Return integer nanoseconds as builtin_interfaces/Time."""
    ns = int(ns)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def yaw_to_quaternion(yaw: float) -> Tuple[float, float, float, float]:
    """Return (x, y, z, w) of a rotation by ``yaw`` about z."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


def quaternion_to_yaw(q) -> float:
    """Return the yaw of a quaternion with x, y, z, w attributes (planar rotation)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_msg(pose) -> Pose:
    """Return a geometry_msgs/Pose of a planar pose (x, y, phi)."""
    msg = Pose()
    msg.position.x, msg.position.y = float(pose[0]), float(pose[1])
    (msg.orientation.x, msg.orientation.y, msg.orientation.z,
     msg.orientation.w) = yaw_to_quaternion(float(pose[2]))
    return msg


def pose_stamped(pose, stamp_ns: int, frame: str = FRAME) -> PoseStamped:
    """Return a PoseStamped of a planar pose."""
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp = from_ns(stamp_ns)
    msg.pose = pose_msg(pose)
    return msg


def pose_bytes(pose, stamp_ns: int, frame: str = FRAME) -> bytes:
    """Return the serialized PoseStamped of a planar pose (x m, y m, phi rad)."""
    return encode_pose_stamped(stamp_ns, frame, (float(pose[0]), float(pose[1]), 0.0),
                               yaw_to_quaternion(float(pose[2])))


def planar(pose: Pose) -> Tuple[float, float, float]:
    """Return (x, y, phi) of a geometry_msgs/Pose."""
    return (pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation))


def planar_checked(msg, tol: float = 1e-6):
    """
    Return ((x, y, phi), None) of a geometry_msgs/PoseStamped, or (None, reason).

    Refused: a frame other than ``base``; non-finite numbers; z, or a rotation about x or y,
    above ``tol`` (m, rad); a quaternion whose norm is off 1 by more than ``tol``.
    """
    if msg.header.frame_id != FRAME:
        return None, f'frame_id {msg.header.frame_id!r} is not {FRAME!r}'
    p, q = msg.pose.position, msg.pose.orientation
    values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        return None, f'non-finite pose {values}'
    if abs(p.z) > tol:
        return None, f'position.z = {p.z!r} m: the pose must be planar (z = 0)'
    if abs(q.x) > tol or abs(q.y) > tol:
        return None, f'orientation ({q.x!r}, {q.y!r}, {q.z!r}, {q.w!r}) is not a rotation ' \
                     f'about z'
    norm = math.sqrt(q.z * q.z + q.w * q.w)
    if abs(norm - 1.0) > tol:
        return None, f'orientation quaternion norm {norm!r} is not 1'
    return planar(msg.pose), None


def path_msg(times: Iterable[float], poses: Sequence, stamp_ns: int,
             frame: str = FRAME) -> Path:
    """Return a nav_msgs/Path; each pose stamped with its planned motion time from the start."""
    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp = from_ns(stamp_ns)
    for t, p in zip(times, poses):
        msg.poses.append(pose_stamped(p, int(round(float(t) * 1e9)), frame))
    return msg


def vertices_msg(trajectory: Trajectory, stamp_ns: int, frame: str = FRAME) -> Path:
    """
    Return the vertices of a trajectory as a nav_msgs/Path (/planned_vertices).

    Pose k is vertex k with the orientation of segment k (of the last segment for the final
    vertex), stamped with its planned motion time.
    """
    n = len(trajectory.segments)
    poses = [(v[0], v[1], trajectory.phi[min(k, n - 1)])
             for k, v in enumerate(trajectory.vertices)]
    return path_msg(trajectory.vertex_times, poses, stamp_ns, frame)


def trajectory_from_vertices(msg: Path, name: str = 'planned') -> Trajectory:
    """Rebuild the exact Trajectory of a /planned_vertices message."""
    if len(msg.poses) < 2:
        raise ValueError(f'/planned_vertices needs at least 2 poses, got {len(msg.poses)}')
    vertices = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses])
    times = np.array([to_ns(p.header.stamp) for p in msg.poses], dtype=np.int64)
    durations = np.diff(times) * 1e-9
    if np.any(durations <= 0.0):
        raise ValueError(f'/planned_vertices: vertex times must increase, got {times.tolist()}')
    phi = np.array([quaternion_to_yaw(p.pose.orientation) for p in msg.poses[:-1]])
    # quantize to the nanosecond-exact durations the planner used
    durations = np.round(durations, 9)
    return Trajectory(name, vertices, phi, durations)


def joint_state(names: Sequence[str], positions, velocities=None, stamp_ns: int = 0,
                frame: str = '') -> JointState:
    """Return a sensor_msgs/JointState."""
    msg = JointState()
    msg.header.stamp = from_ns(stamp_ns)
    msg.header.frame_id = frame
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    if velocities is not None:
        msg.velocity = [float(v) for v in velocities]
    return msg


def joint_state_bytes(names: Sequence[str], positions, velocities=None, stamp_ns: int = 0,
                      frame: str = '', efforts=None) -> bytes:
    """Return the serialized JointState of :func:`joint_state` (for ``Publisher.publish``)."""
    return encode_joint_state(stamp_ns, frame, names, positions,
                              () if velocities is None else velocities,
                              () if efforts is None else efforts)


def joint_state_of(msg) -> JointStateArrays:
    """
    Return a JointState received raw (bytes) or as a message, as :class:`.cdr.JointStateArrays`.

    ValueError naming the field (or the byte) for bytes that do not parse.
    """
    if isinstance(msg, (bytes, bytearray, memoryview)):
        return decode_joint_state(bytes(msg))
    return JointStateArrays(to_ns(msg.header.stamp), msg.header.frame_id, tuple(msg.name),
                            tuple(msg.position), tuple(msg.velocity), tuple(msg.effort))


def joint_values(msg: JointState, names: Sequence[str]) -> Optional[Dict[str, Tuple]]:
    """
    Return {name: (position, velocity)} for ``names`` (None if one is missing).

    ``msg``: a JointState or its :class:`.cdr.JointStateArrays` (:func:`joint_state_of`).
    """
    out = {}
    for name in names:
        try:
            i = msg.name.index(name)
        except ValueError:
            return None
        pos = msg.position[i] if i < len(msg.position) else math.nan
        vel = msg.velocity[i] if i < len(msg.velocity) else 0.0
        out[name] = (float(pos), float(vel))
    return out


def status(name: str, level: int, message: str, values: Dict[str, object],
           hardware_id: str = 'rrr_redundancy') -> DiagnosticStatus:
    """Return a DiagnosticStatus with the values as key/value strings."""
    st = DiagnosticStatus()
    st.level = bytes([level]) if isinstance(DiagnosticStatus.OK, bytes) else level
    st.name = name
    st.message = message
    st.hardware_id = hardware_id
    st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
    return st


def _fmt(v) -> str:
    if isinstance(v, float):
        return repr(v)
    return str(v)


def status_values(st: DiagnosticStatus) -> Dict[str, str]:
    """Return the key/value pairs of a DiagnosticStatus as a dict."""
    return {kv.key: kv.value for kv in st.values}


def parse_state(text: str) -> Tuple[str, Optional[int], Dict[str, str]]:
    """Split a state string ``"word [k] key=value ..."`` into (word, k, {key: value})."""
    parts = text.split(' | ')[0].split() if ' | ' in text else text.split()
    extra = {}
    for p in text.replace(' | ', ' ').split():
        if '=' in p:
            k, _, v = p.partition('=')
            extra[k] = v
    word = parts[0] if parts else ''
    k = int(parts[1]) if len(parts) > 1 and parts[1].lstrip('-').isdigit() else None
    return word, k, extra


def joint_trajectory(names: Sequence[str], t_ns, positions, velocities=None,
                     accelerations=None, frame: str = '') -> JointTrajectory:
    """
    Return a trajectory_msgs/JointTrajectory of samples at absolute times ``t_ns`` (n,).

    ``positions`` (and the optional ``velocities``, ``accelerations``) are (n, len(names));
    ``header.stamp`` is ``t_ns[0]``.
    """
    t_ns = np.asarray(t_ns, dtype=np.int64)
    msg = JointTrajectory()
    msg.header.stamp = from_ns(int(t_ns[0]) if len(t_ns) else 0)
    msg.header.frame_id = frame
    msg.joint_names = list(names)
    rel = (t_ns - t_ns[0]).tolist() if len(t_ns) else []
    pos = np.asarray(positions, dtype=float).tolist()
    vel = np.asarray(velocities, dtype=float).tolist() if velocities is not None else None
    acc = np.asarray(accelerations, dtype=float).tolist() if accelerations is not None \
        else None
    points = []
    for i, r in enumerate(rel):
        p = JointTrajectoryPoint(positions=pos[i],
                                 time_from_start=Duration(sec=r // 1_000_000_000,
                                                          nanosec=r % 1_000_000_000))
        if vel is not None:
            p.velocities = vel[i]
        if acc is not None:
            p.accelerations = acc[i]
        points.append(p)
    msg.points = points
    return msg


def trajectory_bytes(names: Sequence[str], t_ns, positions, velocities=None,
                     accelerations=None, frame: str = '') -> bytes:
    """
    Return the serialized JointTrajectory of samples at absolute times ``t_ns`` (n >= 1,).

    The same message as :func:`joint_trajectory`, for ``Publisher.publish``.
    """
    t_ns = np.asarray(t_ns, dtype=np.int64)
    return encode_joint_trajectory(int(t_ns[0]), frame, names, t_ns - t_ns[0], positions,
                                   velocities, accelerations)


def as_arrays(msg) -> TrajectoryArrays:
    """
    Return a JointTrajectory received raw (bytes) or as a message, as arrays.

    ValueError naming the field (or the byte) for what does not parse.
    """
    if isinstance(msg, (bytes, bytearray, memoryview)):
        return decode_joint_trajectory(bytes(msg))[0]
    return trajectory_arrays(msg)


def trajectory_samples(msg, names: Sequence[str], now_ns: int):
    """
    Return (t_ns (n,), positions (n, m)) of a JointTrajectory, columns in ``names`` order.

    ``msg``: bytes (a raw subscription), a JointTrajectory or :class:`~.jtc.TrajectoryArrays`.
    Absolute times: ``header.stamp`` (0 = ``now_ns``) plus ``time_from_start``. Raises
    ValueError naming the field for a message that does not fit: joint names missing, a
    point of the wrong size, times not strictly increasing, non-finite positions.
    """
    traj = msg if isinstance(msg, TrajectoryArrays) else as_arrays(msg)
    got = list(traj.joint_names)
    try:
        cols = [got.index(n) for n in names]
    except ValueError:
        raise ValueError(f'joint_names {got} lack {[n for n in names if n not in got]}') \
            from None
    if traj.n_points == 0:
        raise ValueError('points is empty')
    if traj.positions.shape[1] != len(got):
        raise ValueError(f'points[0].positions has {traj.positions.shape[1]} values for '
                         f'{len(got)} joint_names')
    pos = traj.positions[:, cols]
    rel = traj.time_from_start_ns
    stamp = traj.stamp_ns or int(now_ns)
    if np.any(np.diff(rel) <= 0):
        i = int(np.nonzero(np.diff(rel) <= 0)[0][0]) + 1
        raise ValueError(f'points[{i}].time_from_start {rel[i] * 1e-9:.6f} s is not after '
                         f'points[{i - 1}] ({rel[i - 1] * 1e-9:.6f} s)')
    if not np.all(np.isfinite(pos)):
        i = int(np.nonzero(~np.all(np.isfinite(pos), axis=1))[0][0])
        raise ValueError(f'points[{i}].positions {pos[i].tolist()} is not finite')
    return stamp + rel, pos


def trajectory_arrays(msg: JointTrajectory) -> TrajectoryArrays:
    """
    Return a JointTrajectory as :class:`~.jtc.TrajectoryArrays` (validated by ``jtc.validate``).

    Raises ValueError naming the field when the points have different sizes.
    """
    pts = msg.points

    def column(field):
        rows = [getattr(p, field) for p in pts]
        sizes = {len(r) for r in rows}
        if sizes == {0} or not rows:
            return None
        if len(sizes) > 1:
            i = next(i for i, r in enumerate(rows) if len(r) != len(rows[0]))
            raise ValueError(f'points[{i}].{field} has {len(rows[i])} values, points[0] '
                             f'{len(rows[0])}')
        return np.array(rows, dtype=float)

    pos = column('positions')
    if pos is None:
        pos = np.zeros((len(pts), 0))
    tfs = np.array([int(p.time_from_start.sec) * 1_000_000_000 + int(p.time_from_start.nanosec)
                    for p in pts], dtype=np.int64)
    return TrajectoryArrays(tuple(msg.joint_names), to_ns(msg.header.stamp), tfs, pos,
                            column('velocities'), column('accelerations'))
