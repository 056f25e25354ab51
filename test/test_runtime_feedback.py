"""The plausibility of the measured joint positions (runtime.feedback, no ROS)."""

import math

import numpy as np
import pytest

from rrr_redundancy.runtime.feedback import FeedbackCheck, FeedbackLimits
from rrr_redundancy.runtime.mock import RESOLUTION

MS = 1_000_000
Q0 = np.array([0.3, -0.2, 1.1, 0.01])


def _quantized(q):
    r = np.asarray(RESOLUTION)
    return np.round(np.asarray(q) / r) * r


def _ramp(t_ns, joint=0, speed=0.5):
    """Command (4,) at ``t_ns``: ``joint`` moving at ``speed`` (rad/s or m/s) from Q0."""
    q = Q0.copy()
    q[joint] += speed * t_ns * 1e-9
    return q


def test_limits_are_validated_with_the_field_and_the_value():
    with pytest.raises(ValueError, match=r'tracking must be 4 finite values > 0.*\[0\.1, 0\.1'):
        FeedbackLimits(tracking=(0.1, 0.1))
    with pytest.raises(ValueError, match='frozen_motion.*nan'):
        FeedbackLimits(frozen_motion=(0.01, 0.01, math.nan, 0.001))
    with pytest.raises(ValueError, match='frozen_time .*got 0.0'):
        FeedbackLimits(frozen_time=0.0)


@pytest.mark.parametrize('joint', range(4))
def test_a_quantized_reading_that_follows_the_command_is_plausible(joint):
    # the mock reads back at its resolution: the worst error is half of it, far from the
    # tolerance, and a moving joint's reading changes
    check = FeedbackCheck()
    speed = 0.5 if joint < 3 else 0.05
    for t in range(0, 2000 * MS, 10 * MS):
        cmd = _ramp(t, joint, speed)
        assert check.check(t, _quantized(cmd), cmd) is None, t
    assert check.worst.max() < 0.01


def test_a_tracking_error_over_the_tolerance_names_the_joint_and_both_values():
    check = FeedbackCheck(FeedbackLimits(tracking=(0.05, 0.05, 0.05, 0.005)))
    cmd = Q0.copy()
    meas = Q0.copy()
    meas[3] += 0.0049
    assert check.check(0, meas, cmd) is None
    meas[3] = Q0[3] + 0.0051
    why = check.check(10 * MS, meas, cmd)
    assert why == ('tracking error of delta 0.0051 m > 0.005 m (measured 0.0151, commanded '
                   '0.01)'), why
    meas = Q0.copy()
    meas[1] -= 0.06
    why = check.check(20 * MS, meas, cmd)
    assert why.startswith('tracking error of theta_2 0.06 rad > 0.05 rad'), why


def test_a_slowly_commanded_stuck_actuator_is_found_once_its_command_moved():
    # the actuator does not move (nor its reading) while its command creeps at 0.02 rad/s:
    # found when the command has moved frozen_motion (0.01 rad, at 0.5 s) under the same
    # reading, long before the error reaches the tracking tolerance (0.05 rad, at 2.5 s)
    check = FeedbackCheck()
    for t in range(0, 3000 * MS, 10 * MS):
        why = check.check(t, _quantized(Q0), _ramp(t, 2, 0.02))
        if why:
            break
    assert why.startswith('theta_3 reads 1.09999 rad unchanged for 0.5'), why
    assert 'while its command moved 0.01' in why
    assert 500 * MS <= t <= 510 * MS


def test_a_tracking_error_alone_names_no_frozen_reading():
    # the reading follows at a lag: it changes, so only the tracking error is reported
    check = FeedbackCheck()
    for t in range(0, 1000 * MS, 10 * MS):
        why = check.check(t, _quantized(_ramp(t - 60 * MS, 0, 1.0)), _ramp(t, 0, 1.0))
        if why:
            break
    assert why.startswith('tracking error of theta_1 0.06'), why


@pytest.mark.parametrize('joint', range(4))
def test_a_frozen_encoder_is_found_within_the_frozen_time(joint):
    # the actuator follows, the reading keeps its last value: found once the reading has
    # been unchanged for frozen_time while the command moved beyond frozen_motion, before
    # the error reaches the tracking tolerance (0.025 rad, 2.5 mm over the 0.25 s)
    check = FeedbackCheck()
    speed = 0.1 if joint < 3 else 0.01
    frozen_at = 500 * MS
    found = None
    for t in range(0, 2000 * MS, 10 * MS):
        cmd = _ramp(t, joint, speed)
        meas = _quantized(cmd)
        if t >= frozen_at:
            meas[joint] = _quantized(_ramp(frozen_at, joint, speed))[joint]
        why = check.check(t, meas, cmd)
        if why:
            found = t
            break
    name = ('theta_1', 'theta_2', 'theta_3', 'delta')[joint]
    assert why.startswith(f'{name} reads '), why
    assert why.endswith('(a frozen encoder or a stuck actuator)'), why
    assert frozen_at + 250 * MS <= found <= frozen_at + 270 * MS


def test_a_tracking_error_of_a_reading_that_stopped_changing_says_so():
    # a fast joint: the error reaches the tolerance before frozen_time; the reason says
    # that the reading has not changed while the command moved
    check = FeedbackCheck()
    for t in range(0, 1000 * MS, 10 * MS):
        cmd = _ramp(t, 1, 1.5)
        meas = _quantized(cmd if t < 500 * MS else _ramp(500 * MS, 1, 1.5))
        why = check.check(t, meas, cmd)
        if why:
            break
    assert why.startswith('theta_2 reads '), why
    assert '(a frozen encoder or a stuck actuator); tracking error of theta_2 0.059785' in why
    assert t == 540 * MS


def test_an_unchanged_reading_of_a_joint_at_rest_is_plausible():
    check = FeedbackCheck()
    for t in range(0, 2000 * MS, 10 * MS):
        cmd = Q0 + np.array([0.0, 0.0, 0.0, 0.0009 * (t > 1000 * MS)])   # (below motion)
        assert check.check(t, _quantized(Q0), cmd) is None


def test_a_non_finite_position_is_implausible_even_before_any_command():
    check = FeedbackCheck()
    meas = Q0.copy()
    meas[2] = math.nan
    assert check.check(0, meas, None) == "joint 'theta_3' position is nan"
    assert check.check(0, Q0, None) is None        # nothing commanded: nothing to track


def test_an_older_reading_does_not_hide_a_frozen_encoder():
    # readings out of order (an older stamp, another value) are judged but not taken into
    # the history: they do not restart the count of an unchanged reading
    check = FeedbackCheck()
    found = None
    for t in range(0, 2000 * MS, 10 * MS):
        cmd = _ramp(t, 0, 0.1)
        meas = _quantized(cmd)
        if t >= 500 * MS:
            meas[0] = _quantized(_ramp(500 * MS, 0, 0.1))[0]
            old = _ramp(t - 15 * MS, 0, 0.1)         # (before the last one taken)
            assert check.check(t - 15 * MS, _quantized(old), old) is None
        if check.check(t, meas, cmd):
            found = t
            break
    assert found is not None and 750 * MS <= found <= 770 * MS, found
