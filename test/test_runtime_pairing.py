"""Pairing of pose and delta setpoints in the kinematics node (pure logic, no ROS)."""

import random

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from rrr_redundancy.runtime.pairing import SetpointPairing

MS = 1_000_000


def pose(k):
    """Return a distinct pose for tick k."""
    return (0.5 + 1e-4 * k, 0.3, 0.0)


def test_before_any_delta_nothing_is_solved():
    p = SetpointPairing()
    assert p.on_pose(pose(0), 0) == []
    assert p.on_delta(0.01, 0.0, 0) == []          # for a pose already gone: the next one's
    assert [x.delta for x in p.on_pose(pose(1), MS)] == [0.01]


def test_without_a_delta_stream_each_pose_goes_at_once_with_the_latest_delta():
    p = SetpointPairing()
    p.on_delta(0.02, 0.0, 0)                         # ahead of any pose: kept for stamp 0
    out = [x for k in range(5) for x in p.on_pose(pose(k), k * MS)]
    assert [x.stamp_ns for x in out] == [k * MS for k in range(5)]
    assert all(x.delta == 0.02 for x in out)


def test_a_streamed_delta_goes_with_the_pose_of_its_stamp():
    p = SetpointPairing()
    p.on_delta(0.0, 0.0, 0)
    out = []
    for k in range(10):
        out += p.on_pose(pose(k), k * MS)
        out += p.on_delta(1e-3 * k, 1.0, k * MS)    # the manager answers every tick
    assert [x.stamp_ns for x in out] == [k * MS for k in range(10)]
    # the first two ticks go before the stream is recognised; from then on pose k has delta k
    assert [x.delta for x in out[2:]] == [1e-3 * k for k in range(2, 10)]


def test_an_early_delta_waits_for_its_pose():
    p = SetpointPairing()
    p.on_delta(0.0, 0.0, 0)
    p.on_pose(pose(0), 0)
    assert p.on_delta(0.005, 0.0, MS) == []
    assert [(x.delta, x.stamp_ns) for x in p.on_pose(pose(1), MS)] == [(0.005, MS)]


def test_a_missing_delta_releases_the_waiting_poses_after_max_wait():
    p = SetpointPairing(max_wait_ns=20 * MS)
    p.on_delta(0.0, 0.0, 0)
    for k in range(3):
        p.on_pose(pose(k), k * MS)
        p.on_delta(1e-3 * k, 1.0, k * MS)
    assert p.streaming
    assert p.on_pose(pose(3), 3 * MS) == []          # waits for delta 3, which never comes
    out = []
    for k in range(4, 24):
        out += p.on_pose(pose(k), k * MS)             # all released after max_wait (20 ms)
    assert [(x.stamp_ns, x.delta) for x in out] == [(k * MS, 2e-3) for k in range(3, 24)]
    p.on_delta(0.0, 0.0, 24 * MS)
    assert not p.streaming and not p.pending
    assert [x.stamp_ns for x in p.on_pose(pose(25), 25 * MS)] == [25 * MS]   # at once again


def test_a_delta_at_rest_does_not_hold_the_pose_back():
    """Streamed deltas with zero velocity (settling): each pose goes at once."""
    p = SetpointPairing()
    p.on_delta(0.0, 0.0, 0)
    for k in range(10):
        assert [x.stamp_ns for x in p.on_pose(pose(k), k * MS)] == [k * MS]
        p.on_delta(0.01, 0.0, k * MS)


def test_a_late_manager_delays_delta_in_order():
    """A streaming manager falling 5 ticks behind: each pose still gets its own delta."""
    p = SetpointPairing(max_wait_ns=20 * MS)
    p.on_delta(0.0, 0.0, 0)
    out = []
    for k in range(10):                               # answered at once: streaming
        out += p.on_pose(pose(k), k * MS)
        out += p.on_delta(1e-3 * k, 1.0, k * MS)
    for k in range(10, 40):                           # then 5 ticks late
        out += p.on_pose(pose(k), k * MS)
        if k >= 15:
            out += p.on_delta(1e-3 * (k - 5), 1.0, (k - 5) * MS)
    assert [x.stamp_ns for x in out] == sorted(x.stamp_ns for x in out)
    paired = {x.stamp_ns // MS: x.delta for x in out}
    assert all(paired[k] == 1e-3 * k for k in range(10, 30))


def test_a_delta_alone_publishes_nothing():
    p = SetpointPairing()
    p.on_delta(0.0, 0.0, 0)
    p.on_pose(pose(0), 0)
    assert all(p.on_delta(0.01 * k, 0.0, (10 + k) * MS) == [] for k in range(100))


def test_stale_pose_stamps_are_flagged():
    p = SetpointPairing()
    p.on_delta(0.0, 0.0, 0)
    p.on_pose(pose(0), 5 * MS)
    assert p.is_stale(5 * MS) and p.is_stale(4 * MS) and not p.is_stale(6 * MS)
    assert p.on_pose(pose(1), 4 * MS) == []


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.integers(-2, 3), st.booleans()), max_size=80))
def test_every_pose_goes_out_once_in_stamp_order(events):
    """Any interleaving: each pose stamp at most once, increasing, none lost but the last."""
    p = SetpointPairing()
    p.on_delta(0.0, 0.0, 0)
    out, sent, k = [], [], 0
    for is_pose, offset, answer in events:
        if is_pose:
            k += 1
            sent.append(k * MS)
            out += p.on_pose(pose(k), k * MS)
        if answer:
            out += p.on_delta(1e-3 * k, float(offset % 2), (k + offset) * MS)
    stamps = [x.stamp_ns for x in out]
    assert stamps == sorted(set(stamps))
    assert set(stamps) <= set(sent)
    assert set(sent) - set(stamps) == {stamp for _, stamp in p.pending}
    assert all(x.pose == pose(x.stamp_ns // MS) for x in out)


def test_a_manager_late_from_the_start_delays_delta_without_a_jump():
    """Deltas 3 ticks late from the start of a move: never waited for; delta delayed, smooth."""
    p = SetpointPairing(max_wait_ns=20 * MS)
    p.on_delta(0.0, 0.0, 0)
    out = []
    for k in range(1, 40):
        out += p.on_pose(pose(k), k * MS)
        if k > 3:
            out += p.on_delta(1e-3 * (k - 3), 1.0, (k - 3) * MS)
    assert [x.stamp_ns for x in out] == [k * MS for k in range(1, 40)]
    steps = [b.delta - a.delta for a, b in zip(out, out[1:])]
    assert max(steps) <= 1e-3 + 1e-12 and min(steps) >= 0.0


def test_after_a_lag_delta_catches_up_through_the_managers_setpoints():
    """A manager 30 ticks late, then a burst: no step above max_rate dt, along the stream."""
    rate = 2.0                                       # m/s: 2 mm per 1 ms tick
    p = SetpointPairing(max_wait_ns=20 * MS, max_rate=rate)
    manager = [0.8e-3 * min(k, 120) for k in range(200)]   # 0.8 m/s, then at rest
    p.on_delta(0.0, 0.0, 0)
    out = []
    for k in range(1, 200):
        out += p.on_pose(pose(k), k * MS)
        if k < 10 or k >= 40:                        # silent from tick 10 to 39, then all
            for j in (range(k, k + 1) if k < 10 else range(10, k + 1) if k == 40 else [k]):
                out += p.on_delta(manager[j], 0.8 if j < 120 else 0.0, j * MS)
    assert [x.stamp_ns for x in out] == [k * MS for k in range(1, 200)]
    deltas = [x.delta for x in out]
    steps = np.diff(deltas) / np.diff([x.stamp_ns * 1e-9 for x in out])
    assert np.all(np.abs(steps) <= rate * (1 + 1e-9))
    assert deltas == sorted(deltas)                  # along the manager's, never ahead
    assert all(x.delta <= manager[x.stamp_ns // MS] + 1e-15 for x in out)
    assert out[-1].delta == manager[199] and p.behind == 0.0 and p.behind_pairs > 0


def test_a_delta_setpoint_that_jumps_is_passed_on_as_it_is():
    """The catch-up never softens a jump of the stream itself: the gate has to refuse it."""
    p = SetpointPairing(max_rate=1.0)
    p.on_delta(0.0, 0.0, 0)
    p.on_pose(pose(0), 0)
    p.on_delta(0.2, 0.0, 0)                          # 0.2 m away: not a catch-up
    assert [x.delta for x in p.on_pose(pose(1), MS)] == [0.2]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(0, 3), min_size=5, max_size=120),
       st.floats(0.1, 1.0))
def test_any_lag_pattern_of_a_limited_stream_publishes_within_the_rate(deliveries, speed):
    """The manager answers every tick at ``speed`` x the limit; its setpoints arrive in bursts."""
    rate = 2.0
    p = SetpointPairing(max_wait_ns=5 * MS, max_rate=rate)
    p.on_delta(0.0, 0.0, 0)
    manager = [speed * rate * 1e-3 * k for k in range(len(deliveries) + 1)]
    out, sent = [], 1
    for k, n in enumerate(deliveries, start=1):
        out += p.on_pose(pose(k), k * MS)
        for _ in range(n):                           # 0..3 of the pending answers arrive
            if sent <= k:
                out += p.on_delta(manager[sent], speed * rate, sent * MS)
                sent += 1
    stamps = [x.stamp_ns * 1e-9 for x in out]
    deltas = [x.delta for x in out]
    assert stamps == sorted(set(stamps))
    if len(out) > 1:
        assert np.all(np.abs(np.diff(deltas)) <= rate * np.diff(stamps) * (1 + 1e-9) + 1e-12)
    assert deltas == sorted(deltas)                  # along the manager's, never ahead
    assert all(0.0 <= x.delta <= manager[x.stamp_ns // MS] + 1e-15 for x in out)


def test_a_lagging_pose_stream_finds_every_delta_kept_for_it():
    """Poses 40 ticks late, then in a burst (delta at 2.4 m/s): each with its own delta."""
    p = SetpointPairing(max_wait_ns=50 * MS, max_rate=3.0, max_dt=0.1)
    out = []
    for k in range(20):
        out += p.on_delta(2.4e-3 * k, 2.4, k * MS)
        out += p.on_pose(pose(k), k * MS)
    for k in range(20, 60):
        out += p.on_delta(2.4e-3 * k, 2.4, k * MS)  # ahead of their poses
    for k in range(20, 60):
        out += p.on_pose(pose(k), k * MS)
    for k in range(60, 80):
        out += p.on_delta(2.4e-3 * k, 2.4, k * MS)
        out += p.on_pose(pose(k), k * MS)
    assert [(x.stamp_ns, x.delta) for x in out] == [(k * MS, 2.4e-3 * k) for k in range(80)]
    assert p.dropped == 0 and p.behind == 0.0


def test_out_of_order_delta_setpoints_ahead_of_the_poses_are_dropped_and_counted():
    p = SetpointPairing()
    p.on_delta(0.0, 0.0, 0)
    p.on_pose(pose(0), 0)
    p.on_delta(0.002, 1.0, 2 * MS)
    p.on_delta(0.001, 1.0, MS)                       # older than one already kept
    assert p.dropped == 1
    assert [x.delta for x in p.on_pose(pose(2), 2 * MS)] == [0.002]


def test_a_gap_in_the_managers_stream_is_crossed_at_the_rate_limit():
    """Lagging 20 ticks when the ticks skip 40 ms (delta 2.4 m/s): no step above the limit."""
    rate = 3.0
    p = SetpointPairing(max_wait_ns=5 * MS, max_rate=rate, max_dt=0.1)
    ticks = list(range(0, 30)) + list(range(70, 200))          # the planner skipped 40 ms
    manager = {k: 2.4e-3 * k for k in ticks}
    out = []
    for i, k in enumerate(ticks):
        out += p.on_pose(pose(k), k * MS)
        if i == 10:                                            # silent for 20 ticks, then all
            continue
        for j in (ticks[i - 20:i + 1] if i == 30 else [] if 10 < i < 30 else [k]):
            out += p.on_delta(manager[j], 2.4, j * MS)
    stamps = np.array([x.stamp_ns * 1e-9 for x in out])
    deltas = np.array([x.delta for x in out])
    assert np.all(np.abs(np.diff(deltas)) <= rate * np.diff(stamps) * (1 + 1e-9) + 1e-12)
    assert np.all(np.diff(deltas) >= 0.0)
    assert all(x.delta <= manager[x.stamp_ns // MS] + 1e-15 for x in out)
    assert p.behind_pairs > 0


def test_a_refused_pair_moves_nothing():
    """The catch-up goes on from the last pair the judge accepted, not from a refused one."""
    p = SetpointPairing(max_wait_ns=5 * MS, max_rate=1.0)
    p.on_delta(0.0, 0.0, 0)
    p.on_pose(pose(0), 0)
    for j in range(1, 6):
        p.on_delta(1e-3 * j, 1.0, j * MS)           # 1 m/s for 5 ms, nothing paired yet
    refused = p.on_pose(pose(6), 6 * MS, judge=lambda pair: False)
    assert [x.delta for x in refused] == [pytest.approx(5e-3)]
    assert p.out == (0, 0.0, 0.0)                   # the reference is still the accepted one
    again = p.on_pose(pose(7), 7 * MS, judge=lambda pair: True)
    assert [x.delta for x in again] == [pytest.approx(5e-3)]
    assert p.out[0] == 7 * MS


def test_a_late_delta_setpoint_older_than_one_taken_is_dropped():
    p = SetpointPairing()
    p.on_delta(0.0, 0.0, 0)
    p.on_pose(pose(5), 5 * MS)
    p.on_delta(0.004, 1.0, 4 * MS)
    p.on_delta(0.003, 1.0, 3 * MS)                   # older than the one just taken
    assert p.dropped == 1 and p.delta == (0.004, 1.0)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_any_delivery_of_both_streams_with_refusals_stays_within_the_rate(seed):
    """Ticks skipped, both streams delayed in bursts, poses lost, the judge refusing some."""
    rng = random.Random(seed)
    rate, n = 3.0, 400
    p = SetpointPairing(max_wait_ns=20 * MS, max_rate=rate, max_dt=0.1)
    stamps, t = [], 0
    for _ in range(n):
        t += MS * (1 if rng.random() > 0.05 else rng.randint(2, 60))
        stamps.append(t)
    manager, d, v, last = [], 0.0, 0.0, 0
    for s in stamps:                                 # the manager's stream: within the rate
        if rng.random() < 0.05:
            v = rng.choice([0.0, rng.uniform(-rate, rate)])
        d += v * (s - last) * 1e-9
        manager.append((d, v))
        last = s
    events, tp, td = [], 0.0, 0.0
    for k, s in enumerate(stamps):                   # in order per stream, random delays
        tp = max(tp, s + rng.expovariate(1.0 / (MS * rng.choice([0.2, 0.2, 0.2, 30]))))
        td = max(td, s + rng.expovariate(1.0 / (MS * rng.choice([0.5, 0.5, 0.5, 30]))))
        events += [(tp, 0, k), (td, 1, k)]
    accepted = []

    def judge(pair):
        if rng.random() < 0.1:
            return False
        accepted.append(pair)
        return True

    for _, kind, k in sorted(events):
        if kind == 1:
            p.on_delta(*manager[k], stamps[k], judge)
        elif rng.random() > 0.05:                    # 5 % of the poses lost before
            p.on_pose(pose(k), stamps[k], judge)
    s = np.array([x.stamp_ns for x in accepted]) * 1e-9
    dl = np.array([x.delta for x in accepted])
    dt = np.minimum(np.diff(s), 0.1)
    assert np.all(np.diff(s) > 0.0)
    assert np.all(np.abs(np.diff(dl)) <= rate * dt * (1 + 1e-9) + 1e-12)
    lo, hi = min(m[0] for m in manager), max(m[0] for m in manager)
    assert np.all((dl >= lo - 1e-12) & (dl <= hi + 1e-12))


def test_a_pose_before_any_delta_is_counted_as_dropped():
    p = SetpointPairing()
    assert p.on_pose(pose(0), 0) == [] and p.without_delta == 1
    p.on_delta(0.01, 0.0, MS)                        # ahead of the next pose
    assert [x.delta for x in p.on_pose(pose(2), 2 * MS)] == [0.01] and p.without_delta == 1


def _gate_judge(published):
    """Return a judge with the kinematics' step gate on delta alone (3 m/s, 5 ms slack, 0.1 s)."""
    from rrr_redundancy.runtime.gates import StepGate
    gate = StepGate([3.0], 5e-3, max_dt=0.1)

    def judge(pair):
        if gate.check(pair.stamp_ns, [pair.delta]) is not None:
            return False
        gate.accept(pair.stamp_ns, [pair.delta])
        published.append(pair)
        return True
    return judge


def _stream(p, judge, deltas):
    """One pose and its delta setpoint per 1 ms tick, delta at rest (velocity 0)."""
    for k, d in enumerate(deltas):
        p.on_delta(d, 0.0, k * MS, judge)
        p.on_pose(pose(k), k * MS, judge)


def test_a_glitch_of_the_managers_stream_is_refused_once_and_never_published():
    p = SetpointPairing(max_wait_ns=5 * MS, max_rate=3.0, max_dt=0.1)
    published = []
    _stream(p, _gate_judge(published), [0.0] * 100 + [0.1] + [0.0] * 200)
    assert len(published) == 300 and {x.delta for x in published} == {0.0}


@pytest.mark.parametrize('jump', [0.2, 0.4])
def test_a_persistent_jump_of_the_managers_stream_is_never_ramped(jump):
    """Refused until the step gate allows the step itself (0.2 m), or for good (0.4 m)."""
    p = SetpointPairing(max_wait_ns=5 * MS, max_rate=3.0, max_dt=0.1)
    published = []
    _stream(p, _gate_judge(published), [0.0] * 100 + [jump] * 2900)   # trail overflow too
    assert {x.delta for x in published} <= {0.0, jump}
    assert (published[-1].delta == jump) == (jump < 3.0 * 0.105)


def test_delta_at_rest_keeps_one_sample_while_everything_is_refused():
    p = SetpointPairing(max_wait_ns=5 * MS, max_rate=3.0, max_dt=0.1)
    _stream(p, lambda pair: False, [0.01] * 3000)
    assert len(p.trail) == 1 and p.dropped == 0


def test_an_out_of_order_delta_for_a_waiting_pose_is_dropped():
    p = SetpointPairing(max_wait_ns=50 * MS, max_rate=3.0)
    p.on_delta(0.0, 1.0, 0)
    p.on_pose(pose(0), 0)
    p.on_delta(1e-3, 1.0, MS)
    p.on_pose(pose(1), MS)                           # streaming and moving: poses wait now
    p.on_pose(pose(2), 2 * MS)
    p.on_pose(pose(3), 3 * MS)
    assert [x.stamp_ns for x in p.on_delta(3e-3, 1.0, 3 * MS)] == [2 * MS, 3 * MS]
    assert p.on_delta(2e-3, 1.0, 2 * MS) == [] and p.dropped == 1


def test_a_lasting_jump_at_rest_is_refused_until_the_step_gate_allows_it():
    """A 0.2 m jump in 1 ms, then delta at rest at 10 Hz: proposed again, never ramped."""
    p = SetpointPairing(max_wait_ns=5 * MS, max_rate=3.0, max_dt=0.1)
    published = []
    judge = _gate_judge(published)
    for k in range(400):
        if k <= 100 or k % 100 == 0:
            p.on_delta(0.0 if k < 100 else 0.2, 0.0, k * MS, judge)
        p.on_pose(pose(k), k * MS, judge)
    assert {x.delta for x in published} == {0.0, 0.2}
    first = next(x for x in published if x.delta == 0.2)
    assert 100 * MS < first.stamp_ns < 200 * MS      # after 0.2 / 3 - slack of refusals
