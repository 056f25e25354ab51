"""The joint map (runtime.joint_map) on the shapes a real joint_state_broadcaster publishes."""

import math

import numpy as np
import pytest

from rrr_redundancy.runtime.cdr import decode_joint_state
from rrr_redundancy.runtime.joint_map import check_joint_names, JointReader
from rrr_redundancy.runtime.messages import joint_state, joint_state_bytes

BED = ('arm_a', 'arm_b', 'arm_c', 'carriage')      # theta_1, theta_2, theta_3, delta
#: the broadcaster's order, with passive joints of the bed that the suite does not use
SHOWN = ('passive_1', 'carriage', 'arm_c', 'passive_2', 'arm_a', 'arm_b')
MS = 1_000_000


def _msg(q, v=None, stamp_ns=0, raw=True):
    """Return a broadcaster's message of positions q (4,) in the suite's order."""
    index = {n: i for i, n in enumerate(BED)}
    pos = [q[index[n]] if n in index else 0.0 for n in SHOWN]
    vel = None if v is None else [v[index[n]] if n in index else 0.0 for n in SHOWN]
    effort = [math.nan] * len(SHOWN)
    if raw:
        return decode_joint_state(joint_state_bytes(SHOWN, pos, vel, stamp_ns,
                                                    efforts=effort))
    msg = joint_state(SHOWN, pos, vel, stamp_ns)
    msg.effort = effort
    return msg


@pytest.mark.parametrize('raw', [True, False])
def test_the_four_joints_are_read_by_name_in_any_order_and_extras_ignored(raw):
    r = JointReader(BED).read(_msg([0.1, 0.2, 0.3, 0.04], [1.0, 2.0, 3.0, 0.5], 5 * MS,
                                   raw=raw), 7 * MS)
    np.testing.assert_array_equal(r.position, [0.1, 0.2, 0.3, 0.04])
    np.testing.assert_array_equal(r.velocity, [1.0, 2.0, 3.0, 0.5])
    assert r.stamp_ns == 5 * MS and not r.derived.any()


def test_nan_or_missing_velocities_are_derived_from_the_positions():
    reader = JointReader(BED)
    nan = [math.nan] * 4
    first = reader.read(_msg([0.1, 0.2, 0.3, 0.04], nan, 10 * MS), 0)
    assert first.derived.all() and np.isnan(first.velocity).all()   # nothing to derive from
    second = reader.read(_msg([0.11, 0.2, 0.3, 0.03], nan, 30 * MS), 0)
    np.testing.assert_allclose(second.velocity, [0.5, 0.0, 0.0, -0.5])
    # no velocity array at all, stamps zero: the receipt times
    third = reader.read(_msg([0.12, 0.2, 0.3, 0.03], None, 0), 50 * MS)
    np.testing.assert_allclose(third.velocity, [0.5, 0.0, 0.0, 0.0])
    # a finite velocity is the hardware's and is kept, a NaN one beside it is derived
    mixed = reader.read(_msg([0.13, 0.2, 0.3, 0.03], [9.0, math.nan, 9.0, 9.0], 70 * MS), 0)
    np.testing.assert_allclose(mixed.velocity, [9.0, 0.0, 9.0, 9.0])
    np.testing.assert_array_equal(mixed.derived, [False, True, False, False])


def test_a_missing_joint_or_a_non_finite_position_is_refused_by_name():
    reader = JointReader(('arm_a', 'arm_b', 'arm_c', 'rail'))
    with pytest.raises(ValueError, match="joint 'rail' is not in /joint_states"):
        reader.read(_msg([0.1, 0.2, 0.3, 0.04]), 0)
    with pytest.raises(ValueError, match="joint 'arm_b' position is nan"):
        JointReader(BED).read(_msg([0.1, math.nan, 0.3, 0.04]), 0)


def test_a_joint_map_needs_four_distinct_names():
    assert check_joint_names(BED) is None
    for bad in (BED[:3], ('a', 'a', 'b', 'c'), ('a', 'b', 'c', '')):
        assert 'needs the 4 distinct names' in check_joint_names(bad)
    with pytest.raises(ValueError, match='joint_names needs'):
        JointReader(('a', 'b', 'c'))


def test_a_derived_velocity_spans_20_ms_so_a_1_khz_quantization_step_stays_below_5_mm_s():
    # delta flickering by one 40 um step at a 1 kHz broadcaster: one period would read
    # 40 mm/s, eight times the manager's settle tolerance (5 mm/s)
    reader = JointReader(BED)
    nan = [math.nan] * 4
    vs = [reader.read(_msg([0.1, 0.2, 0.3, 0.04 + 40e-6 * (i % 2)], nan, (i + 1) * MS), 0)
          .velocity[3] for i in range(100)]
    assert all(math.isnan(v) for v in vs[:20])               # until 20 ms of readings
    assert max(abs(v) for v in vs[20:]) <= 2e-3 + 1e-12


def test_after_ros_time_went_back_velocities_are_derived_from_the_new_stamps():
    reader = JointReader(BED)
    nan = [math.nan] * 4
    for k in range(4):
        reader.read(_msg([0.1 + 0.01 * k, 0.2, 0.3, 0.04], nan, 10_000 * MS + 20 * k * MS), 0)
    back = 20 * MS                    # a jump of 10 s back, then readings every 20 ms
    assert np.isnan(reader.read(_msg([0.14, 0.2, 0.3, 0.04], nan, back), 0).velocity).all()
    r = reader.read(_msg([0.15, 0.2, 0.3, 0.04], nan, back + 20 * MS), 0)
    np.testing.assert_allclose(r.velocity, [0.5, 0.0, 0.0, 0.0])


def test_a_broadcaster_that_changes_its_order_is_read_by_name_each_time():
    reader = JointReader(BED)
    q = [0.1, 0.2, 0.3, 0.04]
    first = reader.read(_msg(q, stamp_ns=10 * MS), 0)
    names = tuple(reversed(BED))
    other = reader.read(decode_joint_state(joint_state_bytes(names, q[::-1], None,
                                                             20 * MS)), 0)
    np.testing.assert_array_equal(first.position, q)
    np.testing.assert_array_equal(other.position, q)
    with pytest.raises(ValueError, match="joint 'carriage' is not in /joint_states"):
        reader.read(decode_joint_state(joint_state_bytes(BED[:3], q[:3], None, 30 * MS)), 0)
