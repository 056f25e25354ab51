"""
The node suite end to end on the mock driver: one OS process per node, real rclpy/Fast DDS.

One module-scoped suite (planner, manager, kinematics, mock driver) runs every strategy in
turn (switched through /redundancy_manager/set_parameters from this process), on t_I with a
0.6 s motion time to keep the test fast.
"""

import math

from conftest import close_session, make_session, start_suite
import numpy as np
import pytest

DURATION = 0.6
RATE_HZ = 200.0      # setpoint rate of the tests (any rate works; this keeps 2 cores unloaded)
STRATEGIES = ['none', 'single', 'discrete', 'discrete_on_demand', 'continuous',
              'semi_continuous', 'continuous_optimal', 'semi_continuous_optimal']
MARGIN = 1.1     # measured error <= bound * MARGIN (quantization gives <= 0.5 to first order)


@pytest.fixture(scope='module')
def suite(ros_context, process_group):
    """Start the four nodes and yield a Session driving them."""
    traj = start_suite(process_group, DURATION, RATE_HZ)
    session = make_session(ros_context, process_group)
    try:
        session.wait_ready(timeout=30.0)
        yield session, traj
    finally:
        close_session(session)


def _plan(traj, strategy):
    from rrr_redundancy.mechanism import Mechanism
    from rrr_redundancy.config import config_file
    from rrr_redundancy.strategies import get_strategy, Problem
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    return mech, get_strategy(strategy).plan(Problem(mech, traj))


def _set_strategy(session, strategy):
    res = session.set_parameters('redundancy_manager', {'strategy': strategy})
    assert res == [(True, '')], res
    session.spin_until(lambda: f'strategy={strategy}' in (session.mon.manager_state or ''),
                       10.0, f'the manager to show strategy {strategy}')


@pytest.mark.parametrize('strategy', STRATEGIES)
def test_full_trajectory_per_strategy(suite, strategy):
    from rrr_redundancy.actuator import DeltaActuator
    from rrr_redundancy.runtime.summary import analyze
    session, traj = suite
    _set_strategy(session, strategy)
    rec = session.run(timeout=30.0)
    mech, plan = _plan(traj, strategy)
    summary = analyze(rec, mech, DeltaActuator.for_mechanism(mech))
    assert summary.completed, session.mon.manager_state
    assert not (session.mon.manager_state or '').startswith('fault'), session.mon.manager_state
    # every vertex handshake: pose constant, delta within v/a limits, settled before the start
    assert [w.vertex for w in summary.windows] == list(range(len(summary.windows)))
    for w in summary.windows:
        assert w.pose_spread <= 1e-9, (w.vertex, w.pose_spread)
        assert w.within_limits, w
        assert w.settled_at_start, w
    assert summary.switches == plan.switches
    # the commanded delta stream as a whole stays within the actuator's limits
    t = np.array([d[0] for d in rec.deltas], dtype=np.int64)
    d = np.array([d[1] for d in rec.deltas])
    act = DeltaActuator.for_mechanism(mech)
    v = np.abs(np.diff(d) / np.maximum(np.diff(t) * 1e-9, 1e-6))
    i = int(np.argmax(v))
    assert v[i] <= act.v_max * 1.01, (v[i], rec.deltas[max(i - 3, 0):i + 3])
    # measured pose error within the first-order bound (plus a margin)
    assert summary.matched >= 30, (                # measured poses paired with their setpoint
        summary.matched, summary.unmatched, len(rec.setpoints),
        session.diagnostics('mock_driver'), session.diagnostics('kinematics'))
    assert summary.max_ratio_xy <= MARGIN, summary.max_ratio_xy
    assert summary.max_ratio_phi <= MARGIN, summary.max_ratio_phi
    # the whole path was streamed: it ends at the start vertex (closed polygon)
    last = max(rec.setpoints)
    assert math.hypot(last[1] - traj.vertices[-1][0], last[2] - traj.vertices[-1][1]) < 1e-12, \
        (len(rec.setpoints), len(rec.ticks), max(rec.ticks)[3], last[0] - max(rec.ticks)[0])


def test_strategy_parameter_refusals(suite):
    session, _ = suite
    [(ok, reason)] = session.set_parameters('redundancy_manager', {'strategy': 'bogus'})
    assert not ok and 'unknown strategy' in reason and 'discrete' in reason, reason
    [(ok, reason)] = session.set_parameters('redundancy_manager',
                                            {'strategy': 'discrete_orientation'})
    assert not ok and 'offline-only' in reason, reason
    [(ok, reason)] = session.set_parameters('redundancy_manager', {'v_max': 1.0})
    assert not ok, reason                    # read-only


def test_strategy_change_during_run_takes_effect_at_next_vertex(suite):
    session, _ = suite
    _set_strategy(session, 'discrete')

    def during(s):
        s.spin_until(lambda: (s.mon.manager_state or '').startswith('moving 0'), 10.0,
                     'segment 0')
        res = s.set_parameters('redundancy_manager', {'strategy': 'none'})
        assert res == [(True, '')], res
        s.spin_until(lambda: 'pending=none' in (s.mon.manager_state or ''), 5.0,
                     'the pending change on the state topic')

    rec = session.run(timeout=30.0, during=during)
    states = [s for _, s in rec.manager_states]
    assert any('pending=none' in s for s in states), states
    i = next(i for i, s in enumerate(states) if 'pending=none' in s)
    after = states[i:]
    first_none = next(s for s in after if 'strategy=none' in s)
    assert first_none.split()[0] in ('reconfiguring', 'settling', 'moving'), first_none
    assert int(first_none.split()[1]) >= 1, first_none
    _set_strategy(session, 'discrete')


def test_hold_and_resume_mid_segment(suite):
    session, traj = suite
    _set_strategy(session, 'single')
    session.set_parameters('trajectory_planner', {'duration': 1.5})
    mid = traj.segments[0].duration * 2.5 * 0.4     # in the first segment at 1.5 s

    def during(s):
        s.spin_until(lambda: (s.mon.planner_state or '').startswith('running 0'), 10.0,
                     'segment 0')
        s.spin_for(mid)
        assert s.hold(True)[0]
        s.spin_until(lambda: (s.mon.planner_state or '').startswith('held'), 5.0, 'held')
        s.spin_for(0.3)
        assert s.hold(False)[0]

    try:
        rec = session.run(timeout=30.0, during=during)
    finally:
        session.set_parameters('trajectory_planner', {'duration': DURATION})
    ticks = sorted(rec.ticks)
    states = [t[3].split()[0] for t in ticks]
    assert 'held' in states and 'holding' in states
    sp = {s[0]: np.array(s[1:3]) for s in rec.setpoints}
    pts = np.array([sp[t[0]] for t in ticks if t[0] in sp])
    steps = np.hypot(*np.diff(pts, axis=0).T)
    # held: at least 0.25 s of constant pose in segment 0, not at a vertex
    held = [t for t in ticks if t[3].startswith('held 0')]
    assert (held[-1][0] - held[0][0]) * 1e-9 >= 0.25
    p_held = next(sp[t[0]] for t in held if t[0] in sp)
    assert min(np.hypot(*(p_held - traj.vertices[0])), np.hypot(*(p_held - traj.vertices[1]))) \
        > 0.01
    # no jump: the speed (from the stamps) never exceeds the segment's peak speed and the
    # acceleration stays bounded through the ramps (position continuous, velocity ramped)
    seg = traj.segments[0]
    length, dur = seg.length, seg.duration * 2.5
    v_peak = traj.max_speed() / 2.5          # the planner runs it at 1.5 s, not 0.6 s
    stamps = np.array([t[0] for t in ticks if t[0] in sp], dtype=np.int64) * 1e-9
    dt = np.diff(stamps)
    ok = dt > 1e-4
    v = steps[ok] / dt[ok]
    assert v.max() <= v_peak * 1.02, (v.max(), v_peak)
    tm = 0.5 * (stamps[1:] + stamps[:-1])[ok]
    acc = np.abs(np.diff(v)) / np.maximum(np.diff(tm), 1e-4)
    a_bound = 5.78 * length / dur ** 2 + v_peak * 1.5 / 0.2
    assert np.percentile(acc, 99) <= a_bound * 1.5, (np.percentile(acc, 99), a_bound)
    assert session.mon.manager_state.split()[0] == 'done'
