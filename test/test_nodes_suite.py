"""
The node suite end to end on the mock driver: one OS process per node, real rclpy/Fast DDS.

One module-scoped suite (planner, manager, kinematics, mock driver) runs every strategy in
turn (switched through /redundancy_manager/set_parameters from this process), on t_I with a
0.6 s motion time to keep the test fast. The monitor rebuilds the trajectories in effect
from what the nodes published (the JTC's replacement rule) and checks them sample by sample.
"""

from conftest import close_session, make_session, start_suite
import numpy as np
import pytest

DURATION = 0.6
STRATEGIES = ['none', 'single', 'discrete', 'discrete_on_demand', 'continuous',
              'semi_continuous', 'continuous_optimal', 'semi_continuous_optimal']
MARGIN = 1.1     # measured error <= bound * MARGIN (quantization gives <= 0.5 to first order)
MS = 1_000_000


@pytest.fixture(scope='module')
def suite(ros_context, process_group):
    """Start the four nodes and yield a Session driving them."""
    traj = start_suite(process_group, DURATION)
    session = make_session(ros_context, process_group)
    try:
        session.wait_ready(timeout=30.0)
        session.spin_until(lambda: session.diagnostics('kinematics') and
                           session.diagnostics('mock_driver'), 5.0, 'the diagnostics')
        yield session, traj
    finally:
        close_session(session)


def _plan(traj, strategy):
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    from rrr_redundancy.strategies import get_strategy, Problem
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    return mech, get_strategy(strategy).plan(Problem(mech, traj))


def _set_strategy(session, strategy):
    res = session.set_parameters('redundancy_manager', {'strategy': strategy})
    assert res == [(True, '')], res
    session.spin_until(lambda: f'strategy={strategy}' in (session.mon.manager_state or ''),
                       10.0, f'the manager to show strategy {strategy}')


def _counters(session):
    """
    Return what kinematics refused and what the mock rejected or went beyond its limits.

    Not the trajectories that arrived after their first point: how many do is a figure of
    the load on the machine, which benchmarks/bench_nodes.py reports (the continuous
    strategies' delta changes its acceleration every 10 ms or less, so some start close to
    now, and a process that the two cores leave waiting makes them late). Such a trajectory
    begins with samples already in effect and is sampled exactly from where it is; what
    would make it harm, a limit event or a measured error beyond the bound, is asserted.
    """
    k, m = session.diagnostics('kinematics'), session.diagnostics('mock_driver')
    return {'refused': int(k.get('refused', -1)),
            'rejected': int(m.get('trajectories_rejected', -1)),
            'limit_events': int(m.get('limit_events', -1))}


@pytest.mark.parametrize('strategy', STRATEGIES)
def test_full_trajectory_per_strategy(suite, strategy):
    from rrr_redundancy.actuator import DeltaActuator
    from rrr_redundancy.runtime.summary import analyze
    session, traj = suite
    _set_strategy(session, strategy)
    before = _counters(session)
    rec = session.run(timeout=30.0)
    mech, plan = _plan(traj, strategy)
    act = DeltaActuator.for_mechanism(mech)
    summary = analyze(rec, mech, act, traj.vertex_times)
    assert summary.completed, session.mon.manager_state
    assert not (session.mon.manager_state or '').startswith('fault'), session.mon.manager_state
    # every vertex handshake: pose constant, delta within v/a limits, settled before the start
    assert [w.vertex for w in summary.windows] == list(range(len(summary.windows)))
    for w in summary.windows:
        assert w.pose_spread <= 1e-9, (w.vertex, w.pose_spread)
        assert w.within_limits, w
        assert w.settled_at_start, w
    assert summary.switches == plan.switches
    # the task trajectory in effect: on the 1 ms grid, delta within the actuator's limits
    t, v = rec.task.t_ns, rec.task.values
    assert np.all(np.diff(t) == MS)
    assert act.within_limits((t - t[0]) * 1e-9, v[:, 3], tol=1e-6)
    # measured pose error within the first-order bound (plus a margin)
    assert summary.matched >= 30, (summary.matched, summary.unmatched)
    assert summary.max_ratio_xy <= MARGIN, summary.max_ratio_xy
    assert summary.max_ratio_phi <= MARGIN, summary.max_ratio_phi
    # the whole path: it ends exactly at the last vertex
    assert np.array_equal(rec.poses.values[-1, :2], traj.vertices[-1])
    # nothing refused or rejected, the mock never beyond its limits (diagnostics at 1 Hz)
    session.spin_for(1.1)
    after = _counters(session)
    assert after == before, (before, after, session.diagnostics('kinematics').get(
        'last_refusal'), session.diagnostics('mock_driver').get('last_rejection'))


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
    first_none = next(s for s in states[i:] if 'strategy=none' in s)
    assert first_none.split()[0] in ('planning', 'reconfiguring', 'settling', 'moving'), \
        first_none
    assert int(first_none.split()[1]) >= 1, first_none
    _set_strategy(session, 'discrete')


def test_hold_and_resume_mid_segment(suite):
    session, traj = suite
    _set_strategy(session, 'single')

    held = []

    def during(s):
        # the hold is asked for as soon as segment 0 runs: the motion ramps down over the
        # hold ramp (0.2 s) inside the segment it lands in (segment 1 when this process
        # heard of segment 0 late, on a loaded machine), whatever the timing of this process
        s.spin_until(lambda: (s.mon.planner_state or '').startswith('running 0'), 10.0,
                     'segment 0')
        assert s.hold(True)[0]
        s.spin_until(lambda: (s.mon.planner_state or '').startswith('held '), 5.0, 'held')
        held.append(int(s.mon.planner_state.split()[1]))
        s.spin_for(0.3)
        assert s.hold(False)[0]

    rec = session.run(timeout=30.0, during=during)
    tau = rec.poses.values[:, 3]
    lo, hi = traj.vertex_times[held[0]] + 1e-3, traj.vertex_times[held[0] + 1] - 1e-3
    # held: at least 0.25 s at one motion time inside the segment, not at a vertex
    rest = np.nonzero(np.diff(tau) == 0.0)[0]
    inside = rest[(tau[rest] > lo) & (tau[rest] < hi)]
    assert len(inside) * 1e-3 >= 0.25, len(inside)
    # the motion clock slowed down and sped up smoothly inside the segment: rate in [0, 1],
    # its change per sample bounded by the smoothstep over the 0.2 s ramp (at the vertices
    # the clock starts at once: the time law is at rest there)
    rate = np.diff(tau) / 1e-3
    assert np.all((rate >= -1e-9) & (rate <= 1.0 + 1e-9))
    mid = (tau > lo) & (tau < hi)
    both = mid[:-2] & mid[1:-1] & mid[2:]
    assert np.max(np.abs(np.diff(rate))[both]) <= 1.5e-3 / 0.2 * 1.0001
    assert session.mon.manager_state.split()[0] == 'done'
