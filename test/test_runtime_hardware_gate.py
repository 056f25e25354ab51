"""The hardware interface's gate and the watchdog (no ROS)."""

import math

import numpy as np
import pytest
from rrr_redundancy.runtime.hardware_gate import HardwareGate
from rrr_redundancy.runtime.jtc import TrajectoryArrays
from rrr_redundancy.runtime.trajectory_gate import JOINT_NAMES
from rrr_redundancy.runtime.watchdog import Watchdog

MS = 1_000_000
LOWER = [-3.0] * 3 + [-0.5]
UPPER = [3.0] * 3 + [0.5]
V_MAX = [20.0, 20.0, 20.0, 3.0]
Q0 = np.array([0.1, 0.2, 0.3, 0.0])


def _traj(t0_ns, n=50, q0=Q0, rate=(1.0, 0.0, 0.0, 0.1)):
    """Return a ramp from ``q0`` at ``rate`` per second, every 1 ms from ``t0_ns``."""
    t = np.arange(n, dtype=np.int64) * MS
    q = q0 + np.outer(t * 1e-9, rate)
    v = np.repeat([rate], n, axis=0)
    return TrajectoryArrays(JOINT_NAMES, t0_ns, t, q, v, np.zeros_like(q))


@pytest.fixture
def gate():
    g = HardwareGate(LOWER, UPPER, V_MAX, state_timeout=0.1,
                     max_start_error=[0.02, 0.02, 0.02, 0.002])
    g.on_state(Q0, 0)
    assert g.enable(True, 1 * MS) == (True, 'enabled')
    return g


def test_nothing_goes_while_disabled_or_without_a_fresh_state():
    g = HardwareGate(LOWER, UPPER, V_MAX, state_timeout=0.1)
    assert g.check(_traj(10 * MS), 0) == (False, 'disabled')
    assert not g.enable(True, 0)[0]                       # no joint state yet
    g.on_state(Q0, 0)
    assert not g.enable(True, 200 * MS)[0]                # too old


def test_a_continuing_trajectory_goes_and_its_samples_feed_a_forward_controller(gate):
    assert gate.check(_traj(10 * MS), 5 * MS) == (True, '')
    assert np.allclose(gate.command_at(20 * MS), Q0 + [0.01, 0, 0, 0.001])
    nxt = _traj(40 * MS, q0=Q0 + np.array([0.03, 0, 0, 0.003]))
    assert gate.check(nxt, 30 * MS) == (True, '')
    assert gate.forwarded == 2


def test_a_trajectory_older_than_the_maximum_age_is_refused(gate):
    # a backlog released after a stalled sender: its first point 0.2 s in the past, its
    # last still ahead (the JTC would take it and sample it from now); 10 ms late goes
    ok, why = gate.check(_traj(10 * MS, n=400), 210 * MS)
    assert not ok and why.startswith('the trajectory is 0.200 s old'), why
    assert gate.check(_traj(10 * MS), 20 * MS) == (True, '')


@pytest.mark.parametrize('field, where, value, reason', [
    ('positions', (3, 1), math.nan, 'is nan, not finite'),
    ('positions', (3, 3), 0.7, 'delta = 0.7 at point 3 is outside'),
    ('velocities', (3, 0), 25.0, 'theta_1 velocity 25 at point 3'),
])
def test_bad_points_are_refused_with_the_reason(gate, field, where, value, reason):
    t = _traj(10 * MS)
    arrays = {'positions': t.positions.copy(), 'velocities': t.velocities.copy()}
    arrays[field][where] = value
    bad = TrajectoryArrays(JOINT_NAMES, t.stamp_ns, t.time_from_start_ns,
                           arrays['positions'], arrays['velocities'], t.accelerations)
    ok, why = gate.check(bad, 5 * MS)
    assert not ok and reason in why


def test_the_first_trajectory_starts_at_the_measured_positions(gate):
    ok, why = gate.check(_traj(10 * MS, q0=Q0 + [0.1, 0, 0, 0]), 5 * MS)
    assert not ok and 'from the measured theta_1' in why


def test_a_trajectory_that_does_not_continue_is_refused(gate):
    assert gate.check(_traj(10 * MS), 5 * MS)[0]
    ok, why = gate.check(_traj(40 * MS, q0=Q0 + [0.3, 0, 0, 0]), 30 * MS)
    assert not ok and 'does not continue' in why and 'theta_1' in why


def test_the_state_watchdog_trips_and_latches(gate):
    assert gate.check_watchdogs(50 * MS) is None
    assert 'state watchdog' in gate.check_watchdogs(150 * MS)
    assert not gate.enabled and gate.check(_traj(200 * MS), 190 * MS)[1].startswith('state')
    gate.on_state(Q0, 195 * MS)
    assert gate.enable(True, 196 * MS)[0] and gate.fault is None


def test_a_trajectory_running_out_in_motion_is_stopped_smoothly(gate):
    assert gate.check(_traj(10 * MS, n=60), 5 * MS)[0]         # ends at 69 ms, moving
    assert gate.starving(40 * MS) is None                       # 29 ms left: not yet
    t, q, v, a = gate.starving(52 * MS)
    assert t[0] >= 57 * MS and np.all(np.diff(t) == MS)
    assert np.allclose(v[-1], 0.0, atol=1e-9)                   # at rest at the end
    assert np.all(np.diff(q[:, 0]) >= 0.0)                       # along its own path
    assert gate.starving(53 * MS) is None and gate.stops == 1   # once


def test_watchdog():
    w = Watchdog(0.5)
    assert w.age(0) == math.inf and w.expired(0)
    w.feed(1 * MS)
    assert not w.expired(400 * MS) and w.expired(502 * MS)


def test_a_disable_or_a_fault_stops_what_was_sent(gate):
    assert gate.check(_traj(10 * MS, n=200), 5 * MS)[0]        # moving until 209 ms
    assert gate.enable(True, 20 * MS) == (True, 'already enabled')
    t, q, v, a = gate.stop_now(30 * MS)
    assert t[0] >= 35 * MS and np.allclose(v[-1], 0.0)
    gate.enable(False, 31 * MS)
    assert gate.command_at(60 * MS) is not None               # a FCC keeps sampling the stop
    assert gate.command_at(int(t[-1]) + 10 * MS) is None


def test_after_a_jump_of_the_clock_the_stop_starts_where_the_joints_are(gate):
    # ROS time jumps 10 s forward at 30 ms: the trajectory in effect moves with it (the
    # controller's clock jumped alike), so the stop at the new time starts from the sample
    # in effect at 30 ms of the old one, not from the end it would have reached
    assert gate.check(_traj(10 * MS, n=200), 5 * MS)[0]        # moving until 209 ms
    at_30 = gate.command_at(30 * MS).copy()
    jump = 10_000 * MS
    gate.shift(jump)
    assert np.array_equal(gate.command_at(30 * MS + jump), at_30)
    gate.fail('a fault of the clock: ROS time jumped forward by 10.000 s')
    t, q, v, a = gate.stop_now(30 * MS + jump)
    assert t[0] >= 35 * MS + jump and np.all(np.abs(q[0] - at_30) <= 0.006)
    assert np.allclose(v[-1], 0.0) and not gate.enabled
