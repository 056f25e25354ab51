"""ROS time against the steady clock (runtime.clock_guard), and moving what is in effect."""

import numpy as np
import pytest

from rrr_redundancy.runtime.clock_guard import ClockGuard
from rrr_redundancy.runtime.sending import Sender
from rrr_redundancy.runtime.timeline import Timeline

MS = 1_000_000
TICK = 25 * MS
T0 = 1_798_000_000 * 1000 * MS          # a ROS time (ns) far from the steady clock's


def _ticks(guard, steady, ros):
    return [guard.check(s, r) for s, r in zip(steady, ros)]


def test_clocks_running_alike_are_sound_even_when_ticks_come_late():
    g = ClockGuard(0.1)
    steady = np.cumsum([TICK, TICK, 400 * MS, TICK, 3 * MS])     # a tick 0.4 s late
    assert _ticks(g, steady, T0 + steady) == [''] * 5
    # a simulated /clock at 100 Hz: ROS time in 10 ms steps, read at 25 ms ticks
    g = ClockGuard(0.1)
    steady = TICK * np.arange(1, 41)
    assert _ticks(g, steady, T0 + steady // (10 * MS) * (10 * MS)) == [''] * 40


@pytest.mark.parametrize('jump_s, way', [(10.0, 'forward'), (-10.0, 'back'), (0.15, 'forward')])
def test_a_jump_is_a_fault_with_its_size(jump_s, way):
    g = ClockGuard(0.1)
    assert g.check(0, T0) == '' and g.check(TICK, T0 + TICK) == ''
    jump = int(jump_s * 1e9)
    why = g.check(2 * TICK, T0 + 2 * TICK + jump)
    assert why == f'ROS time jumped {way} by {abs(jump_s):.3f} s against the steady clock'
    assert g.jump_ns == jump and g.jump_on_grid() == jump
    assert g.check(3 * TICK, T0 + 3 * TICK + jump) == '' and g.jump_ns == 0   # runs on


def test_a_jump_within_the_tolerance_is_none_and_the_grid_rounds_it():
    g = ClockGuard(0.1)
    g.check(0, T0)
    assert g.check(TICK, T0 + TICK + 99 * MS) == '' and g.jump_on_grid() == 0
    g.check(2 * TICK, T0 + 2 * TICK)          # (back by 99 ms: none either)
    g.check(3 * TICK, T0 + 3 * TICK + 3_400_600_000)
    assert g.jump_on_grid() == 3_401 * MS


def test_a_clock_that_stands_still_is_a_fault_after_the_tolerance():
    g = ClockGuard(0.1)
    g.check(0, T0)
    verdicts = [g.check(k * TICK, T0 + TICK) for k in range(1, 7)]   # stopped at T0 + 25 ms
    assert verdicts[:5] == [''] * 5       # 0 .. 100 ms of standstill after ROS time moved
    assert verdicts[5] == ('ROS time stood still for 0.125 s while the steady clock ran '
                           '(a /clock that stopped?)')
    assert g.check(7 * TICK, T0 + 2 * TICK) == ''        # a /clock that goes on from there


def test_ros_time_zero_has_not_started():
    # use_sim_time before the first /clock: ROS time reads 0 and is not judged
    g = ClockGuard(0.1)
    assert [g.check(k * TICK, 0) for k in range(10)] == [''] * 10
    assert g.check(10 * TICK, T0) == '' and g.check(11 * TICK, T0 + TICK) == ''


def test_the_tolerance_must_be_positive():
    with pytest.raises(ValueError, match='tolerance must be > 0 s'):
        ClockGuard(0.0)


def test_what_is_in_effect_moves_with_a_jump():
    tl = Timeline(4)
    tl.add(T0 + MS * np.arange(5), np.arange(20.0).reshape(5, 4))
    v = tl.version
    tl.shift(-10_000 * MS)
    assert tl.t_ns[0] == T0 - 10_000 * MS and tl.version == v + 1
    assert tl.at(T0 - 10_000 * MS + 2 * MS)[1].tolist() == [8.0, 9.0, 10.0, 11.0]
    s = Sender(25 * MS)
    s.sent.add(T0 + MS * np.arange(3), np.zeros((3, 4)))
    s.first_ns = T0
    s.same = ('x', 1)
    s.shift(5 * MS)
    assert s.sent.t_ns[0] == T0 + 5 * MS and s.first_ns == T0 + 5 * MS and s.same is None
