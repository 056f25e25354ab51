"""When kinematics sends to the JTC: the controller's bridge never crosses a switch of delta."""

import numpy as np
import pytest

from rrr_redundancy.actuator import RestToRestMove
from rrr_redundancy.runtime.jtc import ActiveTrajectory, TrajectoryArrays
from rrr_redundancy.runtime.sending import Sender, TRANSPORT_NS
from rrr_redundancy.runtime.timeline import Timeline
from rrr_redundancy.runtime.trajectory_gate import derivatives, first_point, JOINT_NAMES

MS = 1_000_000
LEAD = 25 * MS
A_MAX = 15.0
#: the senders under test: without limits (only a window without a change is bridged), and
#: with delta's limit (a bridge that keeps it is sent at once)
LIMITS = [None, (np.inf, np.inf, np.inf, A_MAX)]


def _move_timeline(t0_ns=100 * MS, start=0.0, end=0.05, n_ms=400):
    """Delta's rest-to-rest move from ``t0_ns`` (thetas constant), on the 1 ms grid."""
    move = RestToRestMove(start, end, 3.0, A_MAX)
    t = np.arange(n_ms, dtype=np.int64) * MS
    q = np.zeros((n_ms, 4))
    q[:, :3] = [0.1, 0.2, 0.3]
    q[:, 3] = move.at(np.clip((t - t0_ns) * 1e-9, 0.0, move.duration))[0]
    tl = Timeline(4)
    tl.add(t, q)
    return tl, move


def _jtc_peak_acceleration(sent, state_tl, arrival_ns):
    """
    Peak |delta acceleration| a JTC at 1 kHz commands when ``sent`` arrives at ``arrival_ns``.

    The JTC takes over from its state (the trajectory it had: ``state_tl``) at the previous
    tick; the acceleration is the second difference of the positions it commands, the two
    ticks before the arrival included, as the actuators (and the mock) see them.
    """
    jtc = ActiveTrajectory(JOINT_NAMES)
    t_s, q_s = state_tl.window(arrival_ns - 3 * MS, arrival_ns)
    v, a = derivatives(t_s, q_s)
    traj = TrajectoryArrays(JOINT_NAMES, int(sent.t_ns[0]), sent.t_ns - sent.t_ns[0], sent.q,
                            sent.v, sent.a)
    jtc.replace(traj, arrival_ns, q_s[-1], v[-1], a[-1], state_time_ns=int(t_s[-1]))
    ticks = np.arange(arrival_ns, int(sent.t_ns[-1]), MS, dtype=np.int64)
    cmd = np.concatenate([q_s[-2:, 3], jtc.sample(ticks).positions[:, 3]])
    return float(np.max(np.abs(np.diff(cmd, 2)))) / 1e-6


def test_nothing_is_sent_when_nothing_changed():
    tl, _ = _move_timeline()
    sender = Sender(LEAD)
    first = sender.due(tl, 0)
    assert first is not None and first.t_ns[0] == LEAD
    assert sender.due(tl, 5 * MS) is None


def test_a_window_without_a_switch_is_sent_at_once_from_the_lead():
    tl, _ = _move_timeline(t0_ns=300 * MS)
    sender = Sender(LEAD)
    out = sender.due(tl, 10 * MS)
    assert out.t_ns[0] == 10 * MS + LEAD and np.all(np.diff(out.t_ns) == MS)
    assert np.array_equal(out.q, tl.window(out.t_ns[0], out.t_ns[-1] + 1)[1])


def _send_when_due(sender, checked, now):
    """Call due() at every timer tick from ``now`` until it sends; return (now, out)."""
    out = sender.due(checked, now)
    while out is None:
        now += 10 * MS
        out = sender.due(checked, now)
    return now, out


def _assert_within_limit(out, state_tl, now):
    """From any arrival until its first point, the JTC commands delta within its limit."""
    for arrival in range(now + MS, int(out.t_ns[0]) + 1, MS):
        peak = _jtc_peak_acceleration(out, state_tl, arrival)
        assert peak <= A_MAX * 1.01, (now * 1e-6, arrival * 1e-6, peak)


@pytest.mark.parametrize('a_max', LIMITS)
@pytest.mark.parametrize('now_ms', range(30, 76, 3))
def test_a_change_checked_a_lead_ahead_is_never_bridged(now_ms, a_max):
    # the controller has delta at rest; a move from 100 ms is checked at now_ms
    tl, _ = _move_timeline()
    sender = Sender(LEAD, tick_ns=10 * MS, a_max=a_max)
    rest = Timeline(4)
    rest.add(tl.t_ns, np.repeat(tl.values[:1], len(tl.t_ns), axis=0))
    sender.sent, sender.first_ns = rest, 0
    now, out = _send_when_due(sender, tl, now_ms * MS)
    assert now + TRANSPORT_NS <= out.t_ns[0] <= 100 * MS + MS     # before the change
    _assert_within_limit(out, rest, now)


@pytest.mark.parametrize('a_max', LIMITS)
@pytest.mark.parametrize('now_ms', range(100, 280, 3))
def test_an_extension_during_a_move_never_bridges_a_switch(now_ms, a_max):
    # the controller has the move up to now + 50 ms; the rest of it is checked at now_ms
    tl, _ = _move_timeline()
    now = now_ms * MS
    sender = Sender(LEAD, tick_ns=10 * MS, a_max=a_max)
    t, q = tl.window(0, now + 50 * MS)
    sender.sent.add(t, q)
    now, out = _send_when_due(sender, tl, now)
    assert out.t_ns[0] >= now + TRANSPORT_NS and out.t_ns[0] <= now_ms * MS + 50 * MS
    _assert_within_limit(out, tl, now)


def _smooth_timeline(n_ms=600):
    """Delta along a smooth profile whose acceleration changes at every sample (<= 12)."""
    t = np.arange(n_ms, dtype=np.int64) * MS
    q = np.zeros((n_ms, 4))
    q[:, :3] = [0.1, 0.2, 0.3]
    w = 2 * np.pi * 2.0                                  # 2 Hz: |acceleration| <= 0.077 w^2
    q[:, 3] = 0.077 * np.sin(w * t * 1e-9)
    tl = Timeline(4)
    tl.add(t, q)
    return tl


@pytest.mark.parametrize('now_ms', range(100, 400, 7))
def test_an_extension_of_a_smooth_profile_is_sent_at_once(now_ms):
    tl = _smooth_timeline()
    now = now_ms * MS
    sender = Sender(LEAD, tick_ns=10 * MS, a_max=(np.inf, np.inf, np.inf, A_MAX))
    sender.sent.add(*tl.window(0, now + 50 * MS))
    out = sender.due(tl, now)
    assert out is not None and out.t_ns[0] == now + LEAD            # not a late trajectory
    _assert_within_limit(out, tl, now)
    # without limits it must wait for a change that never passes, until the deadline
    legacy = Sender(LEAD, tick_ns=10 * MS)
    legacy.sent.add(*tl.window(0, now + 50 * MS))
    assert legacy.due(tl, now) is None


def test_a_bridge_beyond_the_limit_is_not_sent_at_once():
    # the same profile, with a limit below its acceleration: the bridge cannot keep it
    tl = _smooth_timeline()
    now = 200 * MS
    sender = Sender(LEAD, tick_ns=10 * MS, a_max=(np.inf, np.inf, np.inf, 1.0))
    sender.sent.add(*tl.window(0, now + 50 * MS))
    t, q = tl.window(now - 2 * MS, tl.end_ns() + 1)
    v, a = derivatives(t, q)
    i = int(np.searchsorted(t, now + LEAD))
    assert not sender.bridge_within_limits(t, q, v, a, now, i)
    assert sender.due(tl, now) is None


def test_a_bridge_that_leaves_the_path_is_not_taken():
    # delta's acceleration steps from 0 to 2 m/s^2 inside the window: the bridge keeps the
    # 15 m/s^2 limit but leaves the path by more than BRIDGE_TOL, so the sender starts at the
    # last sample before the step instead, and the JTC follows the path exactly
    t = np.arange(400, dtype=np.int64) * MS
    q = np.zeros((400, 4))
    q[:, :3] = [0.1, 0.2, 0.3]
    now, step = 100 * MS, 118 * MS
    q[:, 3] = 0.5 * 2.0 * np.clip((t - step) * 1e-9, 0.0, None) ** 2
    tl = Timeline(4)
    tl.add(t, q)
    sender = Sender(LEAD, tick_ns=10 * MS, a_max=(np.inf, np.inf, np.inf, A_MAX))
    sender.sent.add(*tl.window(0, now + 50 * MS))
    w, wq = tl.window(now - 2 * MS, tl.end_ns() + 1)
    v, a = derivatives(w, wq)
    assert not sender.bridge_within_limits(w, wq, v, a, now, int(np.searchsorted(w, now + LEAD)))
    out = sender.due(tl, now)
    assert out is not None and now + TRANSPORT_NS <= out.t_ns[0] <= step


def test_a_change_every_10_ms_is_sent_right_after_one_passed():
    # delta's acceleration alternates between +4 and -4 m/s^2 every 10 ms (the knots of a
    # C1 profile): 3 ms before a change there is no room, so the sender asks to be called
    # again just after it, and then starts before the next change, in time and exactly
    t = np.arange(600, dtype=np.int64) * MS
    acc = np.where((t // (10 * MS)) % 2 == 0, 4.0, -4.0)
    vel = np.concatenate([[0.0], np.cumsum(acc[:-1]) * 1e-3])
    q = np.zeros((600, 4))
    q[:, :3] = [0.1, 0.2, 0.3]
    q[:, 3] = np.concatenate([[0.0], np.cumsum(vel[:-1]) * 1e-3])
    tl = Timeline(4)
    tl.add(t, q)
    sender = Sender(LEAD, tick_ns=10 * MS, a_max=(np.inf, np.inf, np.inf, A_MAX))
    now = 197 * MS                                        # the change at 200 ms is 3 ms away
    sender.sent.add(*tl.window(0, now + 100 * MS))
    assert sender.due(tl, now) is None
    retry = sender.retry_ns
    assert 200 * MS < retry < now + 10 * MS               # before the next tick
    out = sender.due(tl, retry)
    assert out is not None and retry + TRANSPORT_NS <= out.t_ns[0] < 210 * MS
    _assert_within_limit(out, tl, retry)


def test_a_forced_send_does_not_wait():
    tl, move = _move_timeline()
    switch = 100 * MS + int(move.duration / 2 * 1e9)      # acceleration +a -> -a
    now = switch - 7 * MS                                # imminent: the sender would wait
    sender = Sender(LEAD)
    sender.sent.add(*tl.window(0, now + 50 * MS))
    assert sender.due(tl, now) is None
    assert sender.due(tl, now, force=True) is not None


def test_first_point_before_a_change():
    t = np.arange(40, dtype=np.int64) * MS
    a = np.zeros((40, 1))
    a[20:] = 15.0
    assert first_point(t, a, 5 * MS, 30 * MS) == 19        # the last sample before it
    assert first_point(t, a, 25 * MS, 30 * MS) == 30       # too soon: from the lead
    assert first_point(t, np.zeros((40, 1)), 5 * MS, 30 * MS) == 30
    assert first_point(t, a, 5 * MS, 50 * MS) == -1
