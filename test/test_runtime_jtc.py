"""The joint_trajectory_controller model (pure numpy, no ROS)."""

from __future__ import annotations

import numpy as np
import pytest

from rrr_redundancy.runtime.jtc import (
    ActiveTrajectory, GridSamples, hold_position_trajectory, to_controller_order,
    TrajectoryArrays, validate)

MS = 1_000_000
S = 1_000_000_000
JOINTS = ('a', 'b', 'c')


def traj(tfs_ms, pos, vel=None, acc=None, stamp_ns=0, names=JOINTS):
    """Return a TrajectoryArrays with times in ms."""
    return TrajectoryArrays(tuple(names), stamp_ns,
                            np.array([int(round(x * MS)) for x in tfs_ms], dtype=np.int64),
                            pos, vel, acc)


def poly(coefs, u):
    """Return p, p', p'' of polynomials (coefs (m, d+1), lowest first) at u (k,) s."""
    coefs = np.asarray(coefs, dtype=float)
    u = np.asarray(u, dtype=float)[:, None]
    p = sum(c * u ** i for i, c in enumerate(coefs.T))
    v = sum(i * c * u ** (i - 1) for i, c in enumerate(coefs.T) if i >= 1)
    a = sum(i * (i - 1) * c * u ** (i - 2) for i, c in enumerate(coefs.T) if i >= 2)
    zero = np.zeros_like(p)
    return p, zero + v, zero + a


def hermite_reference(pa, va, aa, pb, vb, ab, duration, degree):
    """Return the coefficients (m, degree+1) of the Hermite spline, by a linear solve."""
    rows_a = [lambda i, t: t ** i, lambda i, t: i * t ** (i - 1) if i else 0.0,
              lambda i, t: i * (i - 1) * t ** (i - 2) if i > 1 else 0.0]
    n_cond = (degree + 1) // 2
    matrix = np.array([[rows_a[d](i, t) for i in range(degree + 1)]
                       for t in (0.0, duration) for d in range(n_cond)])
    out = []
    for j in range(len(pa)):
        rhs = np.array([pa[j], va[j], aa[j]][:n_cond] + [pb[j], vb[j], ab[j]][:n_cond])
        out.append(np.linalg.solve(matrix, rhs))
    return np.array(out)


def slow_sample(t, state_time, state, knots, pos, vel, acc, degree, cache):
    """Sample one time as Trajectory::sample does, with a loop and the reference spline."""
    m = pos.shape[1]
    if t < state_time:
        return None
    vel = np.zeros_like(pos) if vel is None else vel
    acc = np.zeros_like(pos) if acc is None else acc
    points = [(state_time, state[0], state[1], state[2])]
    points += [(knots[i], pos[i], vel[i], acc[i]) for i in range(len(knots))]
    if t < knots[0]:
        seg = 0
    else:
        seg = None
        for i in range(len(knots) - 1):
            if knots[i] <= t < knots[i + 1]:
                seg = i + 1
        if seg is None:
            return pos[-1], vel[-1], acc[-1]
    (ta, pa, va, aa), (tb, pb, vb, ab) = points[seg], points[seg + 1]
    if seg not in cache:
        cache[seg] = hermite_reference(pa, va, aa, pb, vb, ab, (tb - ta) / S, degree)
    p, v, a = poly(cache[seg], [(t - ta) / S])
    return p[0], v[0] + np.zeros(m), a[0] + np.zeros(m)


# --- splines between points -------------------------------------------------------------

QUINTIC = np.array([[0.1, -0.4, 0.8, 0.3, -0.7, 0.25],
                    [-0.2, 0.5, 0.1, -0.6, 0.4, -0.15],
                    [0.3, 0.0, -0.3, 0.2, 0.1, 0.05]])


def test_quintic_hermite_reproduces_a_quintic_and_its_knots():
    tfs = [0.0, 300.0, 700.0, 1200.0]
    stamp = 10 * S
    u = np.array(tfs) / 1e3
    p, v, a = poly(QUINTIC, u)
    active = ActiveTrajectory(JOINTS)
    active.replace(traj(tfs, p, v, a, stamp_ns=stamp), stamp, p[0], v[0], a[0])
    assert active.degree == 5
    t = np.linspace(stamp, stamp + 1200 * MS - 1, 2001).astype(np.int64)
    s = active.sample(t)
    pr, vr, ar = poly(QUINTIC, (t - stamp) / S)
    assert s.valid.all()
    np.testing.assert_allclose(s.positions, pr, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.velocities, vr, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.accelerations, ar, rtol=0, atol=1e-11)
    knots = stamp + np.array(tfs, dtype=np.int64) * MS
    k = active.sample(knots)
    np.testing.assert_allclose(k.positions, p, rtol=0, atol=1e-15)
    np.testing.assert_allclose(k.velocities, v, rtol=0, atol=1e-15)
    np.testing.assert_allclose(k.accelerations, a, rtol=0, atol=1e-15)


def test_cubic_hermite_reproduces_a_cubic():
    cubic = QUINTIC[:, :4]
    tfs = [100.0, 250.0, 900.0]
    u = np.array(tfs) / 1e3
    p, v, _ = poly(cubic, u)
    p0, v0, _ = poly(cubic, [0.0])
    active = ActiveTrajectory(JOINTS)
    active.replace(traj(tfs, p, v), 0, p0[0], v0[0])
    assert active.degree == 3
    t = np.linspace(100 * MS, 900 * MS - 1, 1001).astype(np.int64)
    s = active.sample(t)
    pr, vr, ar = poly(cubic, t / S)
    np.testing.assert_allclose(s.positions, pr, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.velocities, vr, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.accelerations, ar, rtol=0, atol=1e-11)
    # the segment from the state (the cubic's own state at 0) reproduces it too
    s0 = active.sample(np.arange(0, 100 * MS, MS, dtype=np.int64))
    np.testing.assert_allclose(s0.positions, poly(cubic, np.arange(100) / 1e3)[0], atol=1e-12)


def test_linear_between_position_only_points():
    pos = np.array([[0.0, 1.0, 2.0], [1.0, 1.0, 0.0], [3.0, 0.0, 0.0]])
    active = ActiveTrajectory(JOINTS)
    active.replace(traj([0.0, 1000.0, 1500.0], pos), 0, pos[0])
    assert active.degree == 1
    s = active.sample(np.array([250 * MS, 1000 * MS, 1250 * MS, 1500 * MS, 9 * S]))
    np.testing.assert_allclose(s.positions[0], [0.25, 1.0, 1.5])
    np.testing.assert_allclose(s.velocities[0], [1.0, 0.0, -2.0])     # the slope
    np.testing.assert_allclose(s.positions[1], pos[1])
    np.testing.assert_allclose(s.velocities[1], [4.0, -2.0, 0.0])     # the outgoing slope
    np.testing.assert_allclose(s.positions[2], [2.0, 0.5, 0.0])
    np.testing.assert_allclose(s.accelerations[:3], 0.0)
    # from the last point on: the point, velocity and acceleration 0 (none were given)
    np.testing.assert_allclose(s.positions[3:], [pos[2], pos[2]])
    np.testing.assert_allclose(s.velocities[3:], 0.0)
    np.testing.assert_allclose(s.accelerations[3:], 0.0)


@pytest.mark.parametrize('fields', ['p', 'pv', 'pva'])
def test_sampling_exactly_at_a_point_returns_that_point(fields):
    rng = np.random.default_rng(3)
    pos, vel, acc = (rng.normal(size=(4, 3)) for _ in range(3))
    vel[-1] = 0.0
    vel = vel if 'v' in fields else None
    acc = acc if 'a' in fields else None
    tfs = [20.0, 70.0, 110.0, 200.0]
    active = ActiveTrajectory(JOINTS)
    active.replace(traj(tfs, pos, vel, acc, stamp_ns=5 * S), 5 * S - 3 * MS, np.zeros(3))
    s = active.sample(5 * S + np.array(tfs, dtype=np.int64) * MS)
    np.testing.assert_array_equal(s.positions, pos)
    if vel is not None:
        np.testing.assert_array_equal(s.velocities, vel)
    if acc is not None:
        np.testing.assert_array_equal(s.accelerations, acc)


# --- the segment before the first point, replacement -----------------------------------

def test_a_second_trajectory_takes_over_from_the_given_state():
    first = ActiveTrajectory(JOINTS)
    p, v, a = poly(QUINTIC, np.array([0.0, 1.0, 2.0]))
    v[-1] = 0.0
    first.replace(traj([0.0, 1000.0, 2000.0], p, v, a), 0, p[0], v[0], a[0])
    arrival = 600 * MS
    state = first.state_at(arrival)
    assert np.abs(state[1]).max() > 0.1                     # taken over in motion
    q = np.array([[0.5, 0.2, -0.1], [0.6, 0.1, 0.0]])
    qd = np.array([[0.3, -0.2, 0.1], [0.0, 0.0, 0.0]])
    qdd = np.array([[1.0, 0.0, -1.0], [0.0, 0.0, 0.0]])
    active = first
    active.replace(traj([200.0, 500.0], q, qd, qdd), arrival, *state)
    assert active.start_ns == arrival and active.first_point_ns == arrival + 200 * MS
    # continuity at the arrival: exactly the state
    at = active.state_at(arrival)
    for got, want in zip(at, state):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    # between: the quintic from the state to the first point
    t = np.arange(arrival, arrival + 200 * MS, 7 * MS // 3, dtype=np.int64)
    s = active.sample(t)
    coef = hermite_reference(*state, q[0], qd[0], qdd[0], 0.2, 5)
    ref = poly(coef, (t - arrival) / S)
    for got, want in zip(s[:3], ref):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    # continuity at the first point: 1 ns before tends to it, at it is it
    before = active.state_at(arrival + 200 * MS - 1)
    at_first = active.state_at(arrival + 200 * MS)
    for got_before, got_at, want in zip(before, at_first, (q[0], qd[0], qdd[0])):
        np.testing.assert_allclose(got_before, want, rtol=0, atol=1e-5)   # jerk * 1 ns
        np.testing.assert_allclose(got_at, want, rtol=0, atol=1e-15)
    # the old trajectory is forgotten: at 2 s it would be at p[2]; now it holds q[1]
    np.testing.assert_allclose(active.state_at(2 * S)[0], q[1])


def test_a_missing_state_velocity_is_zero_and_the_degree_is_the_trajectorys():
    active = ActiveTrajectory(JOINTS)
    q = np.array([[1.0, 2.0, 3.0]])
    qd = np.zeros((1, 3))
    active.replace(traj([400.0], q, qd), 100 * MS, np.zeros(3))
    t = np.arange(100 * MS, 500 * MS, 10 * MS, dtype=np.int64)
    coef = hermite_reference(np.zeros(3), np.zeros(3), np.zeros(3), q[0], qd[0], qd[0], 0.4,
                             3)
    ref = poly(coef, (t - 100 * MS) / S)
    np.testing.assert_allclose(active.sample(t).positions, ref[0], rtol=0, atol=1e-12)
    # a measured velocity is ignored by a position-only trajectory (linear)
    active.replace(traj([400.0], q), 100 * MS, np.zeros(3), np.ones(3))
    np.testing.assert_allclose(active.state_at(300 * MS)[0], q[0] * 0.5)


def test_stamp_zero_starts_at_the_arrival_and_a_stamp_at_the_stamp():
    q = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    active = ActiveTrajectory(JOINTS)
    active.replace(traj([100.0, 200.0], q), 7 * S, np.zeros(3))
    assert (active.start_ns, active.end_ns) == (7 * S, 7 * S + 200 * MS)
    np.testing.assert_allclose(active.state_at(7 * S + 150 * MS)[0], [1.5, 0, 0])
    # a future stamp does not wait: the motion to the first point starts at the arrival
    active.replace(traj([100.0, 200.0], q, stamp_ns=8 * S), 7 * S, np.zeros(3))
    assert (active.start_ns, active.end_ns) == (8 * S, 8 * S + 200 * MS)
    np.testing.assert_allclose(active.state_at(7 * S + 550 * MS)[0], [0.5, 0, 0])
    np.testing.assert_allclose(active.state_at(8 * S + 150 * MS)[0], [1.5, 0, 0])
    # a past stamp (still ending in the future) jumps into the middle, ignoring the state
    active.replace(traj([100.0, 200.0], q, stamp_ns=7 * S - 150 * MS), 7 * S, np.zeros(3))
    np.testing.assert_allclose(active.state_at(7 * S)[0], [1.5, 0, 0])
    # time_from_start 0 with stamp 0: no segment from the state, the first point at once
    active.replace(traj([0.0, 100.0], q), 7 * S, np.zeros(3))
    np.testing.assert_allclose(active.state_at(7 * S)[0], q[0])


def test_the_state_time_of_interpolate_from_desired_state():
    q = np.array([[1.0, 0.0, 0.0]])
    active = ActiveTrajectory(JOINTS)
    active.replace(traj([100.0], q), 10 * MS, np.zeros(3), state_time_ns=9 * MS)
    assert active.start_ns == 10 * MS and active.state_time_ns == 9 * MS
    np.testing.assert_allclose(active.state_at(9 * MS)[0], 0.0)
    np.testing.assert_allclose(active.state_at(10 * MS)[0], [1 / 101, 0, 0])   # linear


def test_holding_after_the_last_point_keeps_its_velocity():
    q = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    qd = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, -0.5]])
    qdd = np.array([[0.0, 0.0, 0.0], [0.0, 0.1, 0.0]])
    assert 'velocities[0]' in validate(traj([0, 100.0], q, qd, qdd), JOINTS, 0)
    assert validate(traj([0, 100.0], q, qd, qdd), JOINTS, 0,
                    allow_nonzero_velocity_at_trajectory_end=True) is None
    active = ActiveTrajectory(JOINTS)
    active.replace(traj([0, 100.0], q, qd, qdd), 0, q[0])
    t = np.array([100 * MS - 1, 100 * MS, 101 * MS, 50 * S])
    s = active.sample(t)
    np.testing.assert_array_equal(s.positions[1:], np.tile(q[1], (3, 1)))
    np.testing.assert_array_equal(s.velocities[1:], np.tile(qd[1], (3, 1)))
    np.testing.assert_array_equal(s.accelerations[1:], np.tile(qdd[1], (3, 1)))
    assert active.reached_end(100 * MS) and not active.reached_end(100 * MS - 1)
    np.testing.assert_array_equal(active.reached_end(t), [False, True, True, True])


def test_before_the_state_time_nothing_is_sampled():
    active = ActiveTrajectory(JOINTS)
    with pytest.raises(RuntimeError, match='replace'):
        active.sample(np.array([0]))
    active.replace(traj([100.0], np.ones((1, 3))), 50 * MS, np.zeros(3))
    s = active.sample(np.array([50 * MS - 1, 50 * MS]))
    np.testing.assert_array_equal(s.valid, [False, True])
    assert np.isnan(s.positions[0]).all() and np.isnan(s.velocities[0]).all()
    np.testing.assert_array_equal(s.positions[1], np.zeros(3))
    with pytest.raises(ValueError, match='before the state'):
        active.state_at(50 * MS - 1)


def test_hold_position_trajectory_holds_at_zero_velocity():
    active = ActiveTrajectory(JOINTS)
    active.replace(hold_position_trajectory(JOINTS, [0.1, 0.2, 0.3]), 3 * S, [0.0, 0.0, 0.0])
    s = active.sample(np.array([3 * S, 4 * S]))
    np.testing.assert_array_equal(s.positions, [[0.1, 0.2, 0.3]] * 2)
    np.testing.assert_array_equal(s.velocities, np.zeros((2, 3)))
    assert active.reached_end(3 * S)


def test_interpolation_none_forwards_the_next_point():
    q = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    active = ActiveTrajectory(JOINTS, interpolation_method='none')
    active.replace(traj([100.0, 200.0, 300.0], q), 0, np.full(3, 9.0))
    s = active.sample(np.array([0, 99 * MS, 100 * MS, 150 * MS, 250 * MS, 300 * MS]))
    np.testing.assert_array_equal(s.positions[:, 0], [9.0, 9.0, 2.0, 2.0, 3.0, 3.0])
    assert np.isnan(s.velocities[:5]).all()            # fields the JTC leaves empty
    np.testing.assert_array_equal(s.velocities[5], np.zeros(3))
    # accelerations without velocities are fine without a spline
    acc = np.zeros((3, 3))
    assert validate(traj([100.0, 200.0, 300.0], q, None, acc), JOINTS, 0,
                    interpolation_method='none') is None
    with pytest.raises(ValueError, match='interpolation_method'):
        ActiveTrajectory(JOINTS, interpolation_method='cubic')


# --- validate ----------------------------------------------------------------------------

def good(**kw):
    """Return a valid three-point trajectory with the fields in kw replaced."""
    args = {'tfs_ms': [100.0, 200.0, 300.0], 'pos': np.zeros((3, 3)),
            'vel': np.zeros((3, 3)), 'acc': np.zeros((3, 3))}
    args.update(kw)
    return traj(**args)


def test_validate_accepts_a_good_trajectory():
    assert validate(good(), JOINTS, 10 * S) is None
    assert validate(good(vel=None, acc=None), JOINTS, 10 * S) is None
    assert validate(good(vel=np.zeros((0,)), acc=[]), JOINTS, 10 * S) is None   # empty
    assert validate(good(names=('c', 'a', 'b')), JOINTS, 0) is None


@pytest.mark.parametrize('kw, options, words', [
    ({'names': (), 'pos': np.zeros((3, 0)), 'vel': None, 'acc': None}, {},
     ['joint_names', 'empty']),
    ({'names': ('a', 'x', 'c')}, {}, ["joint_names[1] 'x'", 'not a joint']),
    ({'names': ('a', 'b', 'a')}, {}, ["joint_names[2] 'a'", 'repeats joint_names[0]']),
    ({'names': ('a', 'b'), 'pos': np.zeros((3, 2)), 'vel': None, 'acc': None}, {},
     ["['c']", 'allow_partial_joints_goal']),
    ({'tfs_ms': [], 'pos': np.zeros((0, 3)), 'vel': None, 'acc': None}, {},
     ['points', 'empty']),
    ({'pos': np.zeros((3, 2))}, {}, ['points[0].positions has 2 values', 'joint_names has 3']),
    ({'pos': np.zeros((3, 0))}, {}, ['points[0].positions has 0 values']),
    ({'vel': np.zeros((3, 4))}, {}, ['points[0].velocities has 4 values']),
    ({'acc': np.zeros((3, 1))}, {}, ['points[0].accelerations has 1 values']),
    ({'pos': np.zeros((2, 3))}, {}, ['positions has shape (2, 3)', '(3, 3)']),
    ({'pos': np.zeros(3)}, {}, ['positions has shape (3,)']),
    ({'tfs_ms': [1.0, 2.0, 4.0, 4.0], 'pos': np.zeros((4, 3)), 'vel': None, 'acc': None}, {},
     ['points[3].time_from_start 0.004 s is not after points[2] (0.004 s)']),
    ({'tfs_ms': [1.0, 3.0, 2.0]}, {}, ['points[2].time_from_start 0.002 s',
                                       'points[1] (0.003 s)']),
    ({'stamp_ns': 9 * S}, {}, ['header.stamp 9 s', 'points[2].time_from_start 0.3 s',
                               'ends at 9.3 s', 'now (10 s)']),
    ({'stamp_ns': -1}, {}, ['header.stamp -1 ns', 'negative']),
    ({'vel': [[0, 0, 0], [0, 0, 0], [0, 0.25, 0]]}, {},
     ["points[2].velocities[1] (joint 'b')", '0.25', 'allow_nonzero_velocity']),
    ({'pos': [[0, 0, 0], [0, np.nan, 0], [0, 0, 0]]}, {},
     ['points[1].positions[1]', 'nan', 'finite']),
    ({'vel': [[0, 0, np.inf], [0, 0, 0], [0, 0, 0]]},
     {'allow_nonzero_velocity_at_trajectory_end': True}, ['points[0].velocities[2]', 'inf']),
    ({'acc': [[0, 0, 0], [0, 0, 0], [-np.inf, 0, 0]]}, {}, ['points[2].accelerations[0]']),
    ({'vel': None}, {}, ['accelerations are given without velocities']),
])
def test_validate_rejects_with_a_message_naming_the_field(kw, options, words):
    message = validate(good(**kw), JOINTS, 10 * S, **options)
    assert message is not None
    for word in words:
        assert word in message, (word, message)


def test_validate_options_and_limits():
    partial = good(names=('b',), pos=np.zeros((3, 1)), vel=None, acc=None)
    assert validate(partial, JOINTS, 0, allow_partial_joints_goal=True) is None
    assert validate(good(stamp_ns=9 * S + 700 * MS), JOINTS, 10 * S) is None    # ends at now
    assert 'before now' in validate(good(stamp_ns=9 * S + 700 * MS - 1), JOINTS, 10 * S)
    assert validate(good(), JOINTS, 10 * S) is None                               # stamp 0
    tiny = np.zeros((3, 3))
    tiny[2, 0] = 1e-8                                 # below float epsilon: zero for the JTC
    assert validate(good(vel=tiny), JOINTS, 0) is None
    assert validate(good(tfs_ms=[-5.0, 0.0, 1.0]), JOINTS, 0) is None   # as the JTC does


def test_trajectory_arrays_convert_and_name_the_field():
    t = good()
    assert t.time_from_start_ns.dtype == np.int64 and t.n_points == 3
    assert not t.positions.flags.writeable
    with pytest.raises(ValueError, match='time_from_start_ns'):
        TrajectoryArrays(JOINTS, 0, np.array([0.1, 0.2]), np.zeros((2, 3)))
    with pytest.raises(ValueError, match='stamp_ns'):
        TrajectoryArrays(JOINTS, 0.5, np.array([1, 2]), np.zeros((2, 3)))
    with pytest.raises(ValueError, match='positions'):
        TrajectoryArrays(JOINTS, 0, np.array([1, 2]), [[0, 0, 0], [0, 0]])
    with pytest.raises(ValueError, match=r'joint_names\[1\]'):
        TrajectoryArrays(('a', 2), 0, np.array([1]), np.zeros((1, 2)))


# --- joint order -------------------------------------------------------------------------

def test_reordering_to_the_controller_joints():
    pos = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    vel = pos / 10
    t = traj([10.0, 20.0], pos, vel, names=('c', 'a', 'b'))
    out = to_controller_order(t, JOINTS)
    assert out.joint_names == JOINTS
    np.testing.assert_array_equal(out.positions, pos[:, [1, 2, 0]])
    np.testing.assert_array_equal(out.velocities, vel[:, [1, 2, 0]])
    assert out.accelerations is None
    np.testing.assert_array_equal(out.time_from_start_ns, t.time_from_start_ns)
    # a partial goal: the missing joint holds the given position, velocity 0
    part = traj([10.0, 20.0], pos[:, :2], vel[:, :2], names=('c', 'a'))
    out = to_controller_order(part, JOINTS, hold_positions=[7.0, 8.0, 9.0])
    np.testing.assert_array_equal(out.positions, [[2.0, 8.0, 1.0], [5.0, 8.0, 4.0]])
    np.testing.assert_array_equal(out.velocities[:, 1], [0.0, 0.0])
    with pytest.raises(ValueError, match=r"\['b'\].*hold_positions"):
        to_controller_order(part, JOINTS)
    with pytest.raises(ValueError, match="'x'"):
        to_controller_order(traj([10.0], [[0.0]], names=('x',)), JOINTS)
    with pytest.raises(ValueError, match='to_controller_order'):
        ActiveTrajectory(JOINTS).replace(t, 0, np.zeros(3))


def test_replace_refuses_a_bad_state_or_trajectory():
    active = ActiveTrajectory(JOINTS)
    good_traj = good()
    with pytest.raises(ValueError, match=r'state_pos has shape \(2,\)'):
        active.replace(good_traj, 0, np.zeros(2))
    with pytest.raises(ValueError, match=r"state_vel\[1\] \(joint 'b'\) is nan"):
        active.replace(good_traj, 0, np.zeros(3), [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match='arrival_ns'):
        active.replace(good_traj, 0.5, np.zeros(3))
    with pytest.raises(ValueError, match='not after'):
        active.replace(good(tfs_ms=[1.0, 1.0, 2.0]), 0, np.zeros(3))
    with pytest.raises(ValueError, match='1-D integer'):
        active.replace(good_traj, 0, np.zeros(3))
        active.sample(np.array([0.5]))
    assert active.has_trajectory


# --- vectorized against a per-time reference ---------------------------------------------

@pytest.mark.parametrize('fields', ['p', 'pv', 'pva'])
def test_vectorized_sampling_agrees_with_a_slow_reference(fields):
    rng = np.random.default_rng(11)
    n, m = 6, 3
    tfs = np.cumsum(rng.integers(20, 200, size=n)) * MS + 7 * MS // 10
    pos = rng.normal(size=(n, m))
    vel = rng.normal(size=(n, m)) if 'v' in fields else None
    acc = rng.normal(size=(n, m)) if 'a' in fields else None
    stamp, arrival, state_time = 3 * S + 17, 3 * S - 40 * MS, 3 * S - 41 * MS
    state = (rng.normal(size=m), rng.normal(size=m), rng.normal(size=m))
    active = ActiveTrajectory(JOINTS)
    t = TrajectoryArrays(JOINTS, stamp, tfs, pos, vel, acc)
    active.replace(t, arrival, *state, state_time_ns=state_time)
    knots = stamp + tfs
    times = np.concatenate((
        rng.integers(state_time - 10 * MS, knots[-1] + 50 * MS, size=10_000 - 2 * n - 2),
        knots, knots - 1, [state_time, state_time - 1]))
    s = active.sample(times)
    degree = {'p': 1, 'pv': 3, 'pva': 5}[fields]
    ref_state = (state[0], state[1] if degree >= 3 else np.zeros(m),
                 state[2] if degree == 5 else np.zeros(m))
    cache = {}
    refs = [slow_sample(int(ti), state_time, ref_state, knots, pos, vel, acc, degree, cache)
            for ti in times]
    valid = np.array([ref is not None for ref in refs])
    assert 0 < valid.sum() < len(times)
    np.testing.assert_array_equal(s.valid, valid)
    assert np.isnan(s.positions[~valid]).all()
    for k, got in enumerate((s.positions, s.velocities, s.accelerations)):
        want = np.array([ref[k] for ref in refs if ref is not None])
        np.testing.assert_allclose(got[valid], want, rtol=1e-9, atol=1e-7)


@pytest.mark.parametrize('max_ticks', [20_000, 50])
def test_grid_samples_are_what_sampling_the_ticks_returns(max_ticks):
    """Samples taken once at the take-over: the same, bit for bit, in and past the grid."""
    rng = np.random.default_rng(5)
    period = MS
    tfs = np.cumsum(rng.integers(20, 60, size=5)) * MS + MS // 2     # the end off the grid
    t = TrajectoryArrays(JOINTS, 0, tfs, rng.normal(size=(5, 3)), rng.normal(size=(5, 3)),
                         rng.normal(size=(5, 3)))
    active = ActiveTrajectory(JOINTS)
    first = 2 * S + 3 * period
    active.replace(t, first, *rng.normal(size=(3, 3)), state_time_ns=first - period)
    grid = GridSamples(active, first, period, max_ticks=max_ticks)
    end = (active.end_ns - first) // period + 40            # well past the last point
    windows = [(i, k) for i in range(0, end, 7) for k in (1, 10)] + [(-3, 10), (end, 10)]
    for i, k in windows:
        ticks = first + period * np.arange(i, i + k, dtype=np.int64)
        for ts in (ticks, ticks + 1):                       # on the grid, and off it
            got, want = grid.take(ts), active.sample(ts)
            for g, w in zip(got, want):
                np.testing.assert_array_equal(g, w)
    with pytest.raises(ValueError, match='period_ns'):
        GridSamples(active, first, 0)
