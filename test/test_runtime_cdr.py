"""The CDR codec (JointTrajectory, JointState, PoseStamped) against rclpy's serializer."""

import itertools
import math

from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rrr_redundancy.runtime.cdr import (decode_joint_state, decode_joint_trajectory,
                                        encode_joint_state, encode_joint_trajectory,
                                        encode_pose_stamped)
from rrr_redundancy.runtime.messages import joint_trajectory
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

STAMP = 1_797_320_000_123_456_789


def _case(n, m, frame, with_vel, with_acc, seed=0):
    rng = np.random.default_rng(seed)
    names = [f'joint_{i}' * (i + 1) for i in range(m)]     # names of every length mod 4
    t = STAMP + np.arange(n, dtype=np.int64) * 1_000_000 + rng.integers(0, 999, n)
    pos = rng.normal(size=(n, m))
    vel = rng.normal(size=(n, m)) if with_vel else None
    acc = rng.normal(size=(n, m)) if with_acc else None
    return names, t, pos, vel, acc, frame


LAYOUTS = list(itertools.product([0, 1, 2, 3, 200], [1, 3, 4], ['', 'base', 'odd_f'],
                                 [False, True], [False, True]))


@pytest.mark.parametrize('n, m, frame, with_vel, with_acc', LAYOUTS)
def test_both_ways_against_rclpy(n, m, frame, with_vel, with_acc):
    names, t, pos, vel, acc, frame = _case(n, m, frame, with_vel, with_acc)
    msg = joint_trajectory(names, t, pos, vel, acc, frame)
    stamp = int(t[0]) if n else 0
    rel = t - stamp
    # ours, read by rclpy: the same message
    ours = encode_joint_trajectory(stamp, frame, names, rel, pos, vel, acc)
    assert deserialize_message(ours, JointTrajectory) == msg
    # rclpy's, read by ours: the same arrays
    traj, got_frame = decode_joint_trajectory(serialize_message(msg))
    assert got_frame == frame and traj.joint_names == tuple(names)
    assert traj.stamp_ns == stamp
    assert np.array_equal(traj.time_from_start_ns, rel)
    assert np.array_equal(traj.positions, pos.reshape(n, m))
    for got, want in ((traj.velocities, vel), (traj.accelerations, acc)):
        if want is None or n == 0:
            assert got is None
        else:
            assert np.array_equal(got, want)


def test_points_of_different_sizes_are_named():
    msg = joint_trajectory(['a', 'b'], STAMP + np.arange(5) * 1_000_000, np.ones((5, 2)),
                           np.ones((5, 2)))
    msg.points[3].velocities = [1.0]
    with pytest.raises(ValueError, match=r'points\[3\]\.velocities has 1 values, points\[0\] 2'):
        decode_joint_trajectory(serialize_message(msg))


@pytest.mark.parametrize('cut', [0, 3, 10, 40, -9, -1])
def test_truncated_and_foreign_bytes_are_refused(cut):
    names, t, pos, vel, acc, frame = _case(4, 4, 'base', True, True)
    data = encode_joint_trajectory(int(t[0]), frame, names, t - t[0], pos, vel, acc)
    with pytest.raises(ValueError):
        decode_joint_trajectory(data[:cut])
    with pytest.raises(ValueError, match='not little-endian CDR'):
        decode_joint_trajectory(b'\x00\x00\x00\x00' + data[4:])


def test_shapes_that_do_not_match_are_refused():
    with pytest.raises(ValueError, match=r'velocities has shape \(3, 2\), expected \(3, 4\)'):
        encode_joint_trajectory(0, '', 'abcd', [0, 1, 2], np.zeros((3, 4)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match='negative'):
        encode_joint_trajectory(0, '', 'a', [-1, 1], np.zeros((2, 1)))


def test_arrays_in_any_memory_layout():
    q = np.asfortranarray(np.arange(12.0).reshape(3, 4))
    data = encode_joint_trajectory(5, '', 'abcd', [0, 1, 2], q, q[:, ::-1], q.T.T)
    traj, _ = decode_joint_trajectory(data)
    assert np.array_equal(traj.positions, q) and np.array_equal(traj.velocities, q[:, ::-1])


JOINT_STATE_LAYOUTS = list(itertools.product([0, 1, 3, 4, 7], ['', 'base', 'odd_f'],
                                             [False, True], [False, True]))


@pytest.mark.parametrize('m, frame, with_vel, with_eff', JOINT_STATE_LAYOUTS)
def test_joint_state_both_ways_against_rclpy(m, frame, with_vel, with_eff):
    rng = np.random.default_rng(m)
    names = [f'j{i}' * (i + 1) for i in range(m)]            # names of every length mod 4
    pos = rng.normal(size=m).tolist()
    if m:
        pos[-1] = math.nan                                     # an interface not exported
    vel = rng.normal(size=m).tolist() if with_vel else []
    eff = rng.normal(size=m).tolist() if with_eff else []
    msg = JointState(name=names, position=pos, velocity=vel, effort=eff)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_797_320_000, 123_456_789
    msg.header.frame_id = frame
    ours = encode_joint_state(STAMP, frame, names, pos, vel, eff)
    back = deserialize_message(ours, JointState)
    assert back.header == msg.header and back.name == names
    for got, want in ((back.position, pos), (back.velocity, vel), (back.effort, eff)):
        assert np.array_equal(got, want, equal_nan=True)
    js = decode_joint_state(serialize_message(msg))
    assert (js.stamp_ns, js.frame_id, js.name) == (STAMP, frame, tuple(names))
    for got, want in ((js.position, pos), (js.velocity, vel), (js.effort, eff)):
        assert np.array_equal(got, want, equal_nan=True)


def test_joint_state_layout_reused_with_new_stamps_and_values():
    """The layout of a stream is reused: each message still has its own stamp and values."""
    rng = np.random.default_rng(3)
    names = ['theta_1', 'delta']
    for k in range(5):
        pos, vel = rng.normal(size=2), rng.normal(size=2)
        back = deserialize_message(encode_joint_state(STAMP + k * 999_999_937, 'base', names,
                                                      pos, vel), JointState)
        stamp = back.header.stamp.sec * 1_000_000_000 + back.header.stamp.nanosec
        assert stamp == STAMP + k * 999_999_937 and back.header.frame_id == 'base'
        assert list(back.position) == list(pos) and list(back.velocity) == list(vel)
        assert back.name == names and len(back.effort) == 0


def test_a_streams_layout_read_at_once_is_what_reading_each_field_gives():
    """Messages of several layouts in any order, some of one length: each read exactly."""
    from rrr_redundancy.runtime import cdr
    rng = np.random.default_rng(8)
    shapes = [(['a', 'b', 'c', 'd'], 4, 0, 4), (['a', 'b', 'c', 'd'], 4, 4, 0),  # one length
              (['a', 'b', 'c', 'd'], 4, 4, 4), (['a', 'b', 'c', 'e'], 4, 4, 4),
              (['theta_1', 'delta'], 2, 2, 0), (['theta_1', 'delta'], 2, 0, 0)]
    msgs = []
    for k in range(300):
        names, n_p, n_v, n_e = shapes[int(rng.integers(len(shapes)))]
        msg = JointState(name=names, position=rng.normal(size=n_p).tolist(),
                         velocity=rng.normal(size=n_v).tolist(),
                         effort=rng.normal(size=n_e).tolist())
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1_797_320_000 + k, 1000 * k
        msg.header.frame_id = 'base' if k % 3 else ''
        msgs.append(serialize_message(msg))
    assert len({len(m) for m in msgs}) < len({m[:64] for m in msgs})
    for data in msgs:
        got = decode_joint_state(data)              # the last layout's, when it is
        cdr._last_layout = None
        assert got == decode_joint_state(data)      # field by field
    cut = msgs[0][:-8]                               # short: refused, whatever came before
    decode_joint_state(msgs[0])
    with pytest.raises(ValueError):
        decode_joint_state(cut)


def test_joint_state_lengths_and_bytes_are_checked():
    with pytest.raises(ValueError, match='velocity has 1 values for 2 names'):
        encode_joint_state(0, '', 'ab', [0.0, 1.0], [1.0])
    with pytest.raises(ValueError, match='position has 0 values for 2 names'):
        encode_joint_state(0, '', 'ab', [])
    data = encode_joint_state(STAMP, 'base', ['a', 'b'], [1.0, 2.0], [3.0, 4.0])
    for cut in (0, 3, 10, 30, len(data) - 1):
        with pytest.raises(ValueError):
            decode_joint_state(data[:cut])
    with pytest.raises(ValueError, match='name has 1000000 entries'):
        decode_joint_state(data[:24] + (1_000_000).to_bytes(4, 'little') + data[28:])


def test_pose_stamped_against_rclpy():
    data = encode_pose_stamped(STAMP, 'base', (0.6, 0.35, 0.0), (0.0, 0.0, 0.38, 0.925))
    msg = deserialize_message(data, PoseStamped)
    assert msg.header.frame_id == 'base'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1_797_320_000, 123_456_789)
    p, q = msg.pose.position, msg.pose.orientation
    assert (p.x, p.y, p.z, q.x, q.y, q.z, q.w) == (0.6, 0.35, 0.0, 0.0, 0.0, 0.38, 0.925)
    with pytest.raises(ValueError, match='3 coordinates and 4 quaternion'):
        encode_pose_stamped(0, '', (1.0, 2.0), (0.0, 0.0, 0.0, 1.0))


def test_joint_state_of_a_message_and_of_its_bytes_agree():
    from rrr_redundancy.runtime.messages import joint_state_of, joint_values
    msg = JointState(name=['delta', 'theta_1'], position=[0.01, math.nan], velocity=[0.5, 1.0])
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_797_320_000, 123_456_789
    a, b = joint_state_of(msg), joint_state_of(serialize_message(msg))
    assert (a.stamp_ns, a.name, a.velocity, a.effort) == (b.stamp_ns, b.name, b.velocity, ())
    assert np.array_equal(a.position, b.position, equal_nan=True)
    assert joint_values(b, ('delta',)) == {'delta': (0.01, 0.5)}
    assert joint_values(b, ('theta_2',)) is None


def test_joint_states_of_other_names_after_a_stream_are_read_as_theirs():
    # the decoder reuses the names of the last message when its name bytes are the same
    a = encode_joint_state(STAMP, '', ['arm_a', 'arm_b'], [1.0, 2.0])
    b = encode_joint_state(STAMP, '', ['arm_a', 'arm_c'], [3.0, 4.0])   # same lengths
    c = encode_joint_state(STAMP, '', ['arm_a'], [5.0])
    for data, names, pos in ((a, ('arm_a', 'arm_b'), (1.0, 2.0)), (a, ('arm_a', 'arm_b'),
                             (1.0, 2.0)), (b, ('arm_a', 'arm_c'), (3.0, 4.0)),
                             (c, ('arm_a',), (5.0,)), (a, ('arm_a', 'arm_b'), (1.0, 2.0))):
        js = decode_joint_state(data)
        assert (js.name, js.position) == (names, pos)
    decode_joint_state(a)
    for cut in (30, 40, len(a) - 1):                   # the same names, cut short: refused
        with pytest.raises(ValueError):
            decode_joint_state(a[:cut])
