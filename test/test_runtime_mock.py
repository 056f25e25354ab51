"""The mock driver's simulated actuators (runtime.mock.MockActuators), without ROS."""

import numpy as np

from rrr_redundancy.runtime.mock import MockActuators

DT = 1e-3
LOWER, UPPER = [-9.0] * 3 + [-0.5], [9.0] * 3 + [0.5]
V_MAX, A_MAX = [20.0, 20.0, 20.0, 3.0], 20.0


def _moving(v=0.5, ticks=100):
    """Return actuators whose delta moved at ``v`` m/s for ``ticks`` ticks."""
    act = MockActuators([0.0] * 4, LOWER, UPPER, V_MAX, A_MAX)
    act.vel[3] = v                                   # (already moving: a feasible path)
    t = DT * np.arange(1, ticks + 1)
    out = act.advance(DT, np.column_stack([np.zeros((ticks, 3)), v * t]))
    np.testing.assert_array_equal(out[:, 3], v * t)          # feasible: followed exactly
    assert act.limit_events == 0
    return act


def test_a_command_that_stops_dead_is_reached_at_rest_without_an_offset():
    # a trajectory that ended in motion: the JTC holds its last point; delta cannot stop
    # within a_max, so the servo brakes it and brings it back to the held position
    act = _moving()
    held = act.pos.copy()
    for _ in range(50):
        act.advance(DT, np.repeat(held[None, :], 10, axis=0))
    events = act.limit_events
    assert events > 0
    np.testing.assert_allclose(act.pos, held, atol=1e-9)
    for _ in range(20):                           # at rest there: no more limit events
        act.advance(DT, np.repeat(held[None, :], 10, axis=0))
    assert act.limit_events == events
    np.testing.assert_array_equal(act.measured(), act.measured(held))


def test_the_jtc_velocity_fed_forward_at_a_hold_would_stand_off_it():
    # why the driver feeds the command's own differences forward: the JTC holds the last
    # point with its velocity (0.5 m/s), and a servo fed that stands 2 v / 100 = 1 cm off
    act = _moving()
    held = act.pos.copy()
    for _ in range(50):
        act.advance(DT, np.repeat(held[None, :], 10, axis=0),
                    np.repeat(np.array([[0.0, 0.0, 0.0, 0.5]]), 10, axis=0))
    assert abs(act.pos[3] - held[3] - 0.01) < 1e-4


def _state(act):
    return (act.pos.copy(), act.vel.copy(), act.last_desired.copy(), act.limit_events,
            act.on_command)


def test_following_a_checked_path_is_what_advancing_through_it_does():
    """Steps checked once on the grid: the same state as advance, batch after batch."""
    rng = np.random.default_rng(4)
    kinds = ('feasible', 'too fast', 'faster mid-way', 'beyond the limit', 'servo')
    followed = dict.fromkeys(kinds, 0)
    for trial in range(60):
        kind, n = kinds[trial % len(kinds)], 400
        t = DT * np.arange(n)[:, None]
        a = rng.uniform(-1.0, 1.0, size=4) * (60.0 if kind == 'too fast' else 5.0)
        path = 0.5 * a * t ** 2
        if kind == 'faster mid-way':                 # delta's acceleration 10 -> 30 m/s^2
            s = np.maximum(t[:, 0] - 0.2, 0.0)
            path[:, 3] = 5.0 * t[:, 0] ** 2 + 10.0 * s ** 2
        if kind == 'beyond the limit':               # delta crosses 0.5 m at 0.2 s
            path[:, 3] = 0.48 + 0.5 * t[:, 0] ** 2
        fast = MockActuators(path[0], LOWER, UPPER, V_MAX, A_MAX)
        ref = MockActuators(path[0], LOWER, UPPER, V_MAX, A_MAX)
        if kind == 'servo':                          # delta at 0.05 m/s, its path at 0.1:
            path[:, 3] = 0.1 * t[:, 0]               # the servo brings it on the path
            fast.vel[3] = ref.vel[3] = 0.05
            fast.on_command = ref.on_command = False
        steps = fast.path_steps(DT, path)
        assert not steps.ok[:2].any()
        i = 1
        while i < n:
            rows = path[i:i + int(rng.integers(1, 12))]
            if fast.follow(steps, i, len(rows)):
                followed[kind] += 1
            else:
                fast.advance(DT, rows)
            ref.advance(DT, rows)
            for got, want in zip(_state(fast), _state(ref)):
                np.testing.assert_array_equal(got, want)
            i += len(rows)
    assert all(followed.values()), followed          # each kind followed part of the way
    act = MockActuators(path[0], LOWER, UPPER, V_MAX, A_MAX)
    act.set_stuck('delta')
    assert not act.follow(act.path_steps(DT, path), 2, 3)    # a fault: never the fast way


def test_delta_caught_up_by_the_servo_follows_a_moving_command_exactly_again():
    # the servo once compared the new command with the position of the tick before: it
    # settled one tick ahead of a moving command (0.1 mm at 0.1 m/s), never back on it,
    # with a limit event at every tick for as long as delta moved
    act = MockActuators([0.0] * 4, LOWER, UPPER, V_MAX, A_MAX)
    act.vel[3], act.on_command = 0.05, False          # off its command, slower than it
    path = np.zeros((600, 4))
    path[:, 3] = 0.1 * DT * np.arange(1, 601)
    for i in range(0, 300, 10):
        act.advance(DT, path[i:i + 10])
    assert act.on_command
    events = act.limit_events
    for i in range(300, 600, 10):
        out = act.advance(DT, path[i:i + 10])
        np.testing.assert_array_equal(out, path[i:i + 10])
    assert act.limit_events == events
