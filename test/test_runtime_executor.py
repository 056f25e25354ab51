"""Unit tests of the manager's plan executor against the planner core (no ROS spinning)."""

import numpy as np
import pytest

from rrr_redundancy.actuator import DeltaActuator
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.runtime.executor import check_strategy, PlanExecutor
from rrr_redundancy.runtime.planner import PlannerCore
from rrr_redundancy.strategies import get_strategy, Problem
from rrr_redundancy.trajectories import polygon

DT = 0.002


@pytest.fixture(scope='module')
def setup():
    mech = Mechanism.paper()
    traj = polygon([[0.45, 0.45], [0.75, 0.45], [0.55, 0.25]], 0.0, 0.6, name='tri')
    return mech, DeltaActuator.for_mechanism(mech), traj


def simulate(mech, act, traj, strategy, change=None, lag=0):
    """Run planner and executor tick by tick; the measured delta follows `lag` ticks late."""
    core = PlannerCore(traj, DT)
    ex = PlanExecutor(mech, act, strategy)
    ex.set_trajectory(traj)
    core.start()
    out = []
    hist = [ex.delta_cmd] * (lag + 1)
    for i in range(20000):
        tick = core.tick()
        stamp = i * 2_000_000
        cmd = ex.on_clock(stamp, tick.t_motion, tick.segment, tick.rate, tick.state)
        out.append((stamp, tick.pose, tick.state, cmd.delta if cmd else None))
        hist.append(ex.delta_cmd)
        ex.on_measured(hist[-1 - lag], 0.0)
        if change and tick.state == change[0]:
            assert ex.request_strategy(change[1])[0]
            change = None
        if ex.want_grant is not None:
            v = ex.want_grant
            ok, msg = core.continue_() if ex.grant_kind() == 'continue' else core.pass_next()
            ex.granted_ok(v) if ok else ex.grant_failed(v, msg)
        if tick.state == 'done':
            break
    return out, ex


@pytest.mark.parametrize('strategy', ['none', 'single', 'discrete', 'discrete_on_demand',
                                      'continuous', 'semi_continuous', 'continuous_optimal',
                                      'semi_continuous_optimal'])
def test_every_strategy_runs_its_plan(setup, strategy):
    mech, act, traj = setup
    out, ex = simulate(mech, act, traj, strategy, lag=3)
    assert out[-1][2] == 'done' and ex.phase == 'done'
    plan = get_strategy(strategy).plan(Problem(mech, traj, act))
    assert ex.switches_done == plan.switches
    # every wait: pose exactly constant, delta commands within the limits
    waits = {}
    for stamp, pose, state, d in out:
        if state.startswith('waiting'):
            waits.setdefault(state, []).append((stamp, pose, d))
    for state, rows in waits.items():
        assert len({r[1] for r in rows}) == 1, state
        ds = [(r[0], r[2]) for r in rows if r[2] is not None]
        if len(ds) > 1:
            t = np.array([d[0] for d in ds]) * 1e-9
            assert act.within_limits(t, [d[1] for d in ds], tol=1e-6), state
    # the whole commanded stream within the velocity limit
    ds = [(o[0], o[3]) for o in out if o[3] is not None]
    t = np.array([d[0] for d in ds]) * 1e-9
    v = np.abs(np.diff([d[1] for d in ds]) / np.diff(t))
    assert v.max() <= act.v_max * (1 + 1e-9)


def test_strategy_change_takes_effect_at_the_next_vertex(setup):
    mech, act, traj = setup
    out, ex = simulate(mech, act, traj, 'discrete', change=('running 0', 'none'))
    assert ex.strategy == 'none' and ex.pending is None
    assert any('pending until the next vertex' in line for line in ex.log)
    assert any('strategy discrete -> none at vertex 1' in line for line in ex.log)


def test_unknown_and_offline_strategies_are_refused(setup):
    mech, act, _ = setup
    assert 'unknown strategy' in check_strategy('bogus')
    assert 'offline-only' in check_strategy('discrete_orientation')
    assert check_strategy('discrete') is None
    ex = PlanExecutor(mech, act, 'discrete')
    ok, reason = ex.request_strategy('bogus')
    assert not ok and 'known' in reason
    with pytest.raises(ValueError):
        PlanExecutor(mech, act, 'discrete_orientation')


def test_settle_timeout_is_a_fault(setup):
    mech, act, traj = setup
    core = PlannerCore(traj, DT)
    ex = PlanExecutor(mech, act, 'discrete', settle_timeout=0.5)
    ex.set_trajectory(traj)
    core.start()
    for i in range(1000):
        tick = core.tick()
        ex.on_clock(i * 2_000_000, tick.t_motion, tick.segment, tick.rate, tick.state)
        ex.on_measured(0.3, 0.0)                     # delta never where commanded
        assert ex.want_grant is None
    assert ex.phase == 'fault' and 'did not settle' in ex.state


def test_a_fault_is_cleared_by_a_new_start(setup):
    mech, act, traj = setup
    ex = PlanExecutor(mech, act, 'discrete', settle_timeout=0.1)
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0)               # the robot's delta (then it reads 0.4: no settling)
    ex.on_clock(0, 0.0, 0, 0.0, 'waiting_at_vertex 0')
    for i in range(1, 200):
        ex.on_clock(i * 2_000_000, 0.0, 0, 0.0, 'waiting_at_vertex 0')
        ex.on_measured(0.4, 0.0)
    assert ex.phase == 'fault'
    ex.on_clock(500_000_000, 0.0, 0, 0.0, 'idle')
    ex.on_clock(502_000_000, 0.0, 0, 0.0, 'waiting_at_vertex 0')
    assert ex.phase in ('reconfiguring', 'settling') and ex.fault is None
    assert any('fault cleared' in line for line in ex.log)


@pytest.mark.parametrize('offset', [0, 10**15])
def test_a_reconfiguration_starts_with_the_first_tick_after_the_planning(setup, offset):
    # the planning blocks the manager for `lag`: the ticks queued meanwhile hold delta; the
    # move starts at the first tick stamped `lag` after the one that started the planning,
    # whatever the offset between the manager's clock and the planner's stamps
    mech, act, traj = setup
    now = [0]
    ex = PlanExecutor(mech, act, 'discrete', clock=lambda: now[0])
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0)
    lag = 30_000_000
    cmds = []
    for i in range(100):
        stamp = i * 2_000_000
        now[0] = stamp + offset + lag                # read by the executor after planning
        cmd = ex.on_clock(stamp, 0.0, 0, 0.0, 'waiting_at_vertex 0', stamp + offset)
        cmds.append((stamp, cmd.delta, cmd.velocity))
        if i == 0:
            assert ex.phase == 'reconfiguring' and ex.move_not_before == lag
            move = ex.move
    held = [c for c in cmds if c[0] < lag]
    assert held and all(d == move.start and v == 0.0 for _, d, v in held)
    moving = [c for c in cmds if c[0] >= lag]
    assert ex.move_t0 == lag and abs(move.distance) > 1e-3
    for stamp, d, v in moving:
        ref = move.at(min((stamp - lag) * 1e-9, move.duration))
        assert d == pytest.approx(float(ref[0])) and v == pytest.approx(float(ref[1]))


def test_a_reconfiguration_started_from_a_queue_of_ticks_starts_after_the_queue(setup):
    """The manager stalls 0.5 s as the run starts: the queued ticks hold delta, then it moves."""
    mech, act, traj = setup
    now = [0]
    ex = PlanExecutor(mech, act, 'discrete', clock=lambda: now[0])
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0)
    latency, stall = 100_000, 500_000_000
    for i in range(50):                              # on time: idle ticks
        stamp = i * 2_000_000
        now[0] = stamp + latency
        ex.on_clock(stamp, 0.0, 0, 0.0, 'idle', now[0])
    cmds = []
    for i in range(50, 600):                         # started at 100 ms; taken from 600 ms on
        stamp = i * 2_000_000
        now[0] = max(stamp + latency, 100_000_000 + stall + (i - 50) * 10_000)
        cmd = ex.on_clock(stamp, 0.0, 0, 0.0, 'waiting_at_vertex 0', now[0])
        if cmd is not None:
            cmds.append((stamp, cmd.delta, cmd.velocity))
        if i == 50:
            move = ex.move
            assert ex.phase == 'reconfiguring' and abs(move.distance) > 1e-3
    backlog = [c for c in cmds if c[0] < 100_000_000 + stall]
    assert backlog and all(d == move.start and v == 0.0 for _, d, v in backlog)
    t0 = ex.move_t0                                  # (kept while settling)
    assert t0 is not None and t0 >= 100_000_000 + stall
    moved = [c for c in cmds if c[0] >= t0]
    assert moved and any(v != 0.0 for _, _, v in moved)
    assert ex.fault is None
