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
