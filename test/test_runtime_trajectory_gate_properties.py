"""
Property-based invariants of kinematics' trajectory gate (hypothesis), whatever the chunks.

Every sample of every chunk the gate accepts is finite, inside the joint limits and the
delta stroke, reachable, at ``sign(det A0) det A >= det_hard`` (on the side where it
started), and within the velocity and acceleration limits, the join with the chunk in
effect included. The chunks are straight lines between poses drawn over the workspace, with
delta drawn over its stroke, so many of them cross a type-2 singularity; the test also
checks that the singularity guard was exercised.
"""

import math

from hypothesis import example, given, HealthCheck, settings, strategies as st
import numpy as np
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.runtime.trajectory_gate import derivatives, TrajectoryGate

MECH = Mechanism.paper(working_mode=('right',) * 3)
DET_HARD = 5e-3
LIMITS = ((-2.5, 2.5), (-math.pi, 4.0), (-4.0, math.pi))
V_MAX = (20.0, 20.0, 20.0, 3.0)
A_MAX = (2000.0, 2000.0, 2000.0, 20.0)
MS = 1_000_000
REFUSED = []                      # the reasons of every refusal, over all the examples

pose = st.tuples(st.floats(0.3, 0.9), st.floats(0.1, 0.7), st.floats(-0.6, 0.6))
chunk = st.tuples(pose, st.floats(-0.5, 0.5), st.integers(5, 60), st.sampled_from([
    'continue', 'continue', 'continue', 'jump', 'nan']))


def _samples(start_pose, start_delta, end_pose, end_delta, n, t0):
    u = np.linspace(0.0, 1.0, n + 1)[1:, None]
    p = np.asarray(start_pose) + u * (np.asarray(end_pose) - np.asarray(start_pose))
    d = start_delta + u[:, 0] * (end_delta - start_delta)
    return t0 + MS * np.arange(1, n + 1, dtype=np.int64), p, d


# Derandomized: the same draws on every run. About 1 % of the drawn chunks cross a type-2
# singularity, so the guard was exercised only by the luck of the draws (a full run failed
# the guard test once): the example below crosses one (|det A| 4e-4 at its sample 56).
@settings(max_examples=60, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(chunk, min_size=3, max_size=12))
@example([((0.3056342217727094, 0.2756517836917211, -0.11910627868612284), 0.4704494067485071,
           60, 'continue'),
          ((0.6, 0.36, 0.0), 0.0, 40, 'continue'), ((0.6, 0.37, 0.0), 0.0, 40, 'continue')])
def test_every_accepted_sample_keeps_every_invariant(chunks):
    gate = TrajectoryGate(MECH, DET_HARD, LIMITS, V_MAX, A_MAX)
    last_pose, last_delta, t = np.array([0.6, 0.35, 0.0]), 0.0, 10 * 10 ** 9
    reasons = []
    for end_pose, end_delta, n, kind in chunks:
        tt, p, d = _samples(last_pose, last_delta, end_pose, end_delta, n, t)
        if kind == 'jump':
            tt = tt + 5 * MS                      # a gap and a jump in the middle of nowhere
        if kind == 'nan':
            p[n // 2, 0] = math.nan
        res = gate.check(tt, p, d)
        if not res.ok:
            reasons.append(res.reason)
            continue
        assert np.all(np.isfinite(res.q))
        assert np.all((res.q[:, :3] >= np.array(LIMITS)[:, 0]) &
                      (res.q[:, :3] <= np.array(LIMITS)[:, 1]))
        assert np.all(np.abs(res.q[:, 3]) <= 0.5)
        assert np.all(gate.sign * res.det_a >= DET_HARD)
        theta, ok = MECH.inverse_kinematics(p, d)
        assert np.all(ok)
        # the velocity and acceleration of everything in effect, joins included
        te, qe = gate.published.window(0, int(tt[-1]) + 1)
        v, a = derivatives(te, qe)
        assert np.all(np.abs(v) <= np.array(V_MAX) * (1 + 1e-6))
        assert np.all(np.abs(a) <= np.array(A_MAX) * (1 + 1e-6))
        last_pose, last_delta, t = p[-1], d[-1], int(tt[-1])
    REFUSED.extend(reasons)


def test_the_singularity_guard_was_exercised():
    # run after the property: some drawn chunks were refused for their |det A|
    assert any('det A' in r for r in REFUSED)


def test_a_chunk_after_a_long_gap_still_joins_and_keeps_the_turns():
    # the trajectory in effect ended 5 s ago (nothing new was sent meanwhile): the next
    # chunk is joined with it and its angles unwrapped against it, never 2 pi away
    gate = TrajectoryGate(MECH, DET_HARD)
    p0 = np.array([0.6, 0.35, 0.0])
    t0 = 10 * 10 ** 9
    first = gate.check(t0 + MS * np.arange(1, 11), np.tile(p0, (10, 1)), np.zeros(10))
    assert first.ok
    later = t0 + 5 * 10 ** 9 + MS * np.arange(1, 11)
    res = gate.check(later, np.tile(p0, (10, 1)), np.zeros(10))
    assert res.ok and np.allclose(res.q[0], first.q[-1], rtol=0, atol=1e-12)
    jump = gate.check(later + 10 * MS, np.tile(p0 + [0.05, 0, 0], (10, 1)), np.zeros(10))
    assert not jump.ok and 'join' in jump.reason


def test_a_chunk_after_the_end_of_the_one_in_effect_joins_its_held_last_point():
    # the controller holds the last point of a trajectory that ended: a chunk that starts
    # 100 ms later, 27.5 mm of delta away, is a jump (an after-reset chunk from the measured
    # delta of a lagging actuator was accepted as a 0.3 m/s move over the gap)
    gate = TrajectoryGate(MECH, DET_HARD)
    p0 = np.array([0.6, 0.35, 0.0])
    t0 = 10 * 10 ** 9
    assert gate.check(t0 + MS * np.arange(1, 11), np.tile(p0, (10, 1)), np.full(10, 0.0315)).ok
    later = t0 + 110 * MS + MS * np.arange(1, 11)
    jump = gate.check(later, np.tile(p0, (10, 1)), np.full(10, 0.0040))
    assert not jump.ok and 'velocity' in jump.reason and 'at the join' in jump.reason
    assert gate.check(later, np.tile(p0, (10, 1)), np.full(10, 0.0315)).ok


def test_a_smooth_stop_keeps_delta_within_its_acceleration_limit():
    from rrr_redundancy.runtime.timeline import Timeline
    from rrr_redundancy.runtime.trajectory_gate import smooth_stop
    tl = Timeline(4)
    t = MS * np.arange(1000, dtype=np.int64)
    q = np.zeros((1000, 4))
    q[:, 3] = 3.0 * t * 1e-9 - 0.5                  # delta at 3 m/s
    tl.add(t, q)
    ts, qs = smooth_stop(tl, 100 * MS, 0.1, a_max=A_MAX)
    a = np.diff(qs[:, 3], 2) / 1e-6
    assert np.max(np.abs(a)) <= A_MAX[3] * 1.01
    assert qs[-1, 3] == qs[-2, 3]                    # at rest


def test_a_fresh_gate_starts_where_the_robot_is_measured_in_its_turns():
    # a kinematics node started in the middle of a run: nothing is in effect, and the robot
    # stands with theta_1 a turn away from the IK's (-pi, pi] (multi-turn encoders)
    pose0, delta0 = np.array([0.6, 0.35, 0.0]), 0.0
    theta0, ok = MECH.inverse_kinematics(pose0, delta0)
    assert ok.all()
    robot = np.concatenate([theta0 + [2 * math.pi, 0.0, 0.0], [delta0]])
    tt, p, d = _samples(pose0, delta0, pose0 + [0.01, 0.0, 0.0], delta0, 20, 10 ** 9)
    wide = ((-8.0, 8.0),) * 3
    res = TrajectoryGate(MECH, DET_HARD, wide, V_MAX, A_MAX).check(tt, p, d, held=robot)
    assert res.ok, res.reason
    assert abs(res.q[0, 0] - robot[0]) < 5e-3           # in the robot's turn, not 2 pi away
    # without the measured positions the first sample is taken as the IK gives it
    res = TrajectoryGate(MECH, DET_HARD, wide, V_MAX, A_MAX).check(tt, p, d)
    assert res.ok and abs(res.q[0, 0] - robot[0]) > 6.0
    # a first sample away from where the robot stands: refused, naming the joint
    away = robot + [0.0, 0.0, 0.0, 0.002]
    res = TrajectoryGate(MECH, DET_HARD, wide, V_MAX, A_MAX).check(tt, p, d, held=away)
    assert not res.ok and res.reason.startswith('delta = ') and 'from the measured' in \
        res.reason, res.reason
    # once something is in effect, the join with it is judged, not the measurement
    gate = TrajectoryGate(MECH, DET_HARD, wide, V_MAX, A_MAX)
    assert gate.check(tt, p, d, held=robot).ok
    t2, p2, d2 = _samples(p[-1], d[-1], p[-1] + [0.01, 0.0, 0.0], d[-1], 20, int(tt[-1]))
    assert gate.check(t2, p2, d2, held=away).ok
