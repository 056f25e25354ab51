"""Unit tests of the manager's plan executor against the planner core (no ROS spinning)."""

import dataclasses

import numpy as np
import pytest

from rrr_redundancy.actuator import DeltaActuator
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.runtime.executor import check_strategy, compute, PlanExecutor, PlanResult
from rrr_redundancy.runtime.planner import Chunk, PlannerCore
from rrr_redundancy.runtime.timeline import Timeline
from rrr_redundancy.strategies import get_strategy, Problem
from rrr_redundancy.trajectories import polygon

MS = 1_000_000
TICK = 10 * MS           # the nodes' timers


@pytest.fixture(scope='module')
def setup():
    mech = Mechanism.paper()
    traj = polygon([[0.45, 0.45], [0.75, 0.45], [0.55, 0.25]], 0.0, 0.6, name='tri')
    return mech, DeltaActuator.for_mechanism(mech), traj


class Pipeline:
    """Planner and executor in simulated time; the measured delta lags the commanded one."""

    def __init__(self, mech, act, traj, strategy, lag_ms=20, measured=None, ramp_time=0.2,
                 plan_ticks=3, horizon_ns=200 * MS, **kw):
        self.core = PlannerCore(traj, ramp_time=ramp_time, horizon_ns=horizon_ns)
        self.ex = PlanExecutor(mech, act, strategy, **kw)
        self.ex.on_commanded_end(None, 0)  # kinematics, just started, has sent nothing
        self.act = act
        self.infeasible = []               # (now, first sample) of chunks delta cannot follow
        self.plan_ticks = plan_ticks       # the worker answers a plan request this late
        self.asked = None                  # (request id, tick) of the request in work
        self.ex.set_trajectory(traj)
        self.poses = Timeline(4)           # x, y, phi, motion time
        self.task = Timeline(4)            # x, y, phi, delta
        self.states = []                   # (time, planner state)
        self.lag = lag_ms * MS
        self.measured = measured           # delta reading override
        self.kinematics_sends = True       # False: kinematics stopped (nothing reaches it)
        self.now = 0
        self.ex.on_measured(0.0, 0.0, 0)
        self.ex.plan_now(0)
        self.ex.on_planner_state(self.core.state_at(0), 0)
        self.publish()

    def work(self):
        """Answer the plan request ``plan_ticks`` ticks after it came (the worker process)."""
        req = self.ex.plan_request
        if req is None:
            return
        if self.asked is None or self.asked[0] != req.request_id:
            self.asked = (req.request_id, self.now)
        if self.now - self.asked[1] >= self.plan_ticks * TICK:
            self.ex.plan_done(compute(req), self.now)
            self.republish()

    def publish(self):
        c = self.core.chunk(self.now)
        self.poses.add(c.t_ns, np.column_stack([c.pose, c.tau]))
        self._add(self.ex.on_chunk(c, self.now))

    def republish(self):
        self._add(self.ex.republish(self.now))

    def _add(self, out):
        """
        Take a published task chunk; record where delta, with what it replaces, jumps.

        Kinematics sends it at once: its ``~/commanded_end`` is the chunk's last sample.
        """
        if out is None:
            return
        if self.kinematics_sends:
            theta, _ = self.ex.mech.inverse_kinematics(out.pose[-1], float(out.delta[-1]))
            self.ex.on_commanded_end([*theta, float(out.delta[-1])], int(out.t_ns[-1]))
        t, d = self.task.window(int(out.t_ns[0]) - 2 * MS, int(out.t_ns[0]))
        tt = np.concatenate([t[-2:], out.t_ns])
        dd = np.concatenate([d[-2:, 3], out.delta])
        if len(tt) > 2 and not self.act.within_limits(tt * 1e-9, dd, tol=1e-6):
            self.infeasible.append((self.now, int(out.t_ns[0])))
        self.task.add(out.t_ns, np.column_stack([out.pose, out.delta]))

    def command(self, result):
        self.publish()
        return result

    def step(self, n=1, during=None):
        for _ in range(n):
            self.now += TICK
            st = self.core.state_at(self.now)
            if not self.states or st != self.states[-1][1]:
                self.states.append((self.now, st))
                self.ex.on_planner_state(st, self.now)
                self.republish()
            if self.now % (100 * MS) == 0:
                self.publish()
            seen = self.task.at(self.now - self.lag)
            d = seen[1][3] if seen is not None else 0.0
            if self.measured is not None:
                d = self.measured
            self.ex.on_measured(d, 0.0, self.now)
            self.ex.check_watchdogs(self.now)
            self.work()
            ex = self.ex
            if ex.want_grant is not None:
                v = ex.want_grant
                kind = ex.grant_kind()
                ok, msg = self.command(self.core.continue_(self.now) if kind == 'continue'
                                       else self.core.pass_next(self.now))
                ex.granted_ok(v) if ok else ex.grant_failed(v, msg)
            if ex.want_hold:
                self.command(self.core.hold(True, self.now))
                ex.planner_held(self.core.state_at(self.now))
            if ex.want_resume:
                self.command(self.core.hold(False, self.now))
                ex.resumed()
            if during is not None:
                during(self)
            self.republish()
            if st == 'done':
                return True
        return False

    def run(self, limit_s=20.0, during=None):
        self.command(self.core.start(self.now))
        return self.step(int(limit_s * 1e9 / TICK), during)


def _waits(p):
    """Return {vertex: (times, task samples)} of the samples at rest at a vertex wait."""
    tv = p.ex.trajectory.vertex_times
    out = {}
    for k, tk in enumerate(tv):
        m = p.poses.values[:, 3] == tk
        if np.count_nonzero(m) > 1:
            t = p.poses.t_ns[m]
            a, b = np.searchsorted(p.task.t_ns, [t[0], t[-1] + 1])
            out[k] = (p.task.t_ns[a:b], p.task.values[a:b])
    return out


@pytest.mark.parametrize('strategy', ['none', 'single', 'discrete', 'discrete_on_demand',
                                      'continuous', 'semi_continuous', 'continuous_optimal',
                                      'semi_continuous_optimal'])
def test_every_strategy_runs_its_plan(setup, strategy):
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, strategy)
    assert p.run() and p.ex.phase == 'done'
    assert p.infeasible == []                  # every chunk, joined with what it replaces
    plan = get_strategy(strategy).plan(Problem(mech, traj, act))
    assert p.ex.switches_done == plan.switches
    # the samples in effect are on the 1 ms grid without a gap
    assert np.all(np.diff(p.task.t_ns) == MS)
    # every wait: pose exactly constant; delta moves only there (discrete) within its limits
    for k, (t, v) in _waits(p).items():
        assert np.all(v[:, :3] == v[0, :3]), k
    t, d = p.task.t_ns * 1e-9, p.task.values[:, 3]
    assert act.within_limits(t, d, tol=1e-6)
    # delta follows the plan: at the end it is the plan's last value
    assert d[-1] == pytest.approx(plan.segments[-1].knot_delta[-1], abs=1e-12)


def test_a_vertex_is_granted_only_after_delta_settled(setup):
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete', lag_ms=150)
    assert p.run()
    plan = get_strategy('discrete').plan(Problem(mech, traj, act))
    for k, (t, v) in _waits(p).items():
        if k >= len(traj.segments):
            continue
        target = plan.segments[k].delta_start
        # the wait lasts until the reading (150 ms late) has settled at the target
        settled = t[np.nonzero(np.abs(v[:, 3] - target) <= 1e-4)[0][0]]
        assert t[-1] >= settled + 150 * MS, k


def _to_vertex_1(p, silence: bool) -> str:
    """Run ``p`` to its arrival at vertex 1; ``silence``: /joint_states stops on the way."""
    def silent(pl):
        if silence and pl.ex.phase == 'moving' and pl.ex.segment == 0 and \
                'on_measured' not in vars(pl.ex):
            # /joint_states falls silent and the watchdog's timer runs late (a loaded
            # machine): only what the chunks bring is acted on
            pl.ex.on_measured = lambda *args, **kwargs: None
            pl.ex.check_watchdogs = lambda now_ns: None
    p.command(p.core.start(p.now))
    for _ in range(500):
        p.step(during=silent)
        if p.ex.vertex == 1 or p.ex.phase in ('fault', 'done'):
            return p.ex.phase
    raise AssertionError(f'still {p.ex.phase} at vertex {p.ex.vertex}')


def test_no_reconfiguration_starts_from_a_stale_measurement(setup):
    # the move of delta at vertex 1 is found in a chunk 0.2 s ahead; with the last reading
    # older than state_timeout by then (and the watchdog late), delta waits at rest for a
    # fresh reading, and moves once one comes
    mech, act, traj = setup
    fresh = Pipeline(mech, act, traj, 'discrete', state_timeout=0.1)
    assert _to_vertex_1(fresh, silence=False) == 'reconfiguring'
    p = Pipeline(mech, act, traj, 'discrete', state_timeout=0.1)
    assert _to_vertex_1(p, silence=True) == 'planning'
    assert p.ex.move is None and p.ex.fresh_wait == ('vertex', 1)
    assert 'delta waits for a fresh one' in p.ex.log[-1], p.ex.log[-1]
    del p.ex.on_measured, p.ex.check_watchdogs          # /joint_states back
    p.step()
    assert p.ex.phase == 'reconfiguring' and p.ex.vertex == 1 and p.ex.fresh_wait is None
    assert p.step(2000) and p.ex.phase == 'done' and p.infeasible == []


def test_a_move_waiting_for_a_fresh_reading_faults_when_none_comes(setup):
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete', state_timeout=0.1)
    assert _to_vertex_1(p, silence=True) == 'planning'
    del p.ex.check_watchdogs                              # the watchdog runs (late)
    p.step()
    assert p.ex.phase == 'fault' and p.ex.fault.startswith('no /joint_states for ')
    assert p.ex.fresh_wait is None and p.ex.move is None


def test_strategy_change_takes_effect_at_the_next_vertex(setup):
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete')

    def change(pl):
        if pl.states[-1][1] == 'running 0' and pl.ex.strategy == 'discrete' and \
                pl.ex.pending is None:
            assert pl.ex.request_strategy('none')[0]
    assert p.run(during=change)
    assert p.ex.strategy == 'none' and p.ex.pending is None
    assert any('pending until the next vertex' in line for line in p.ex.log)
    assert any('strategy discrete -> none at vertex 1' in line for line in p.ex.log)


def test_a_hold_before_a_vertex_postpones_its_reconfiguration(setup):
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete', ramp_time=0.05)   # stops before the vertex
    held = []

    def hold(pl):
        st = pl.states[-1][1]
        if st == 'running 0' and not held and pl.ex.phase == 'reconfiguring':
            assert pl.command(pl.core.hold(True, pl.now))[0]
            held.append(pl.now)
        elif held and len(held) == 1 and pl.now > held[0] + 500 * MS:
            assert pl.command(pl.core.hold(False, pl.now))[0]
            held.append(pl.now)
    assert p.run(during=hold) and len(held) == 2
    assert any('reconfiguration postponed' in line for line in p.ex.log)
    for k, (t, v) in _waits(p).items():
        assert np.all(v[:, :3] == v[0, :3]), k
    assert act.within_limits(p.task.t_ns * 1e-9, p.task.values[:, 3], tol=1e-6)
    plan = get_strategy('discrete').plan(Problem(mech, traj, act))
    assert p.ex.switches_done == plan.switches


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


def test_settle_timeout_is_a_fault_and_holds_the_planner(setup):
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete', measured=0.3, settle_timeout=0.5)
    assert not p.run(limit_s=2.0)
    assert p.ex.phase == 'fault' and 'did not settle' in p.ex.state
    assert p.core.held_at(p.now) or p.core.phase_at(p.now) == 'waiting_at_vertex'


def test_a_fault_is_cleared_by_a_new_start(setup):
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete', measured=0.4, settle_timeout=0.1)
    p.run(limit_s=1.0)
    assert p.ex.phase == 'fault'
    p.ex.on_planner_state('idle', p.now)
    p.ex.on_planner_state('waiting_at_vertex 0', p.now)
    assert p.ex.phase == 'planning' and p.ex.fault is None
    p.ex.plan_now(p.now)
    assert p.ex.phase in ('reconfiguring', 'settling') and p.ex.fault is None
    assert any('fault cleared' in line for line in p.ex.log)


def test_a_reset_plans_from_the_delta_commanded_not_the_lagging_measured_one(setup):
    # delta stuck at 0 while the reconfiguration at vertex 0 commands its move: the settling
    # times out; unstuck, the actuator is still on its way (4.2 mm) at the reset, which
    # plans from the delta in effect: the forwarded delta goes on without a jump (one from
    # the measured delta was refused by kinematics' gate at the join), and the run completes
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete', measured=0.0, settle_timeout=0.3)
    assert not p.run(limit_s=1.0)
    assert p.ex.phase == 'fault' and 'did not settle' in p.ex.fault
    commanded = p.ex.commanded_delta(p.now)
    assert commanded > 0.03
    p.measured = 0.0042
    p.step()
    ok, msg = p.ex.reset(p.now)
    assert ok, msg
    assert p.ex.delta_cmd == commanded
    p.measured = None                        # the actuator follows again
    assert p.step(int(20e9 / TICK))
    assert p.infeasible == []
    assert act.within_limits(p.task.t_ns * 1e-9, p.task.values[:, 3], tol=1e-6)


def test_a_reconfiguration_starts_a_lead_after_the_plan_came(setup):
    # the plan comes 40 ms after the start (the worker process): meanwhile delta waits at
    # rest, and the move starts a lead time after the plan came, so the trajectory that
    # carries it reaches the actuators before it starts
    mech, act, traj = setup
    clock = [0]
    ex = PlanExecutor(mech, act, 'discrete', clock=lambda: clock[0], lead_ns=30 * MS)
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0, 0)
    ex.on_chunk(PlannerCore(traj).chunk(0), 0)            # the planner idle
    ex.on_planner_state('waiting_at_vertex 0', 0)
    assert ex.phase == 'planning' and ex.state.startswith('planning 0')
    req = ex.plan_request
    clock[0] = 40 * MS
    ex.plan_done(compute(req), 40 * MS)
    assert ex.phase == 'reconfiguring' and ex.move.t0_ns == 70 * MS
    ex.plan_done(compute(req), 41 * MS)            # an answer twice: the second is dropped
    assert ex.phase == 'reconfiguring' and ex.move.t0_ns == 70 * MS
    core = PlannerCore(traj, lead_ns=30 * MS)
    core.start(0)
    out = ex.on_chunk(core.chunk(45 * MS), 45 * MS)
    before = out.t_ns < 70 * MS
    assert np.all(out.delta[before] == ex.move.profile.start)
    moving = ~before & (out.t_ns < ex.move.end_ns)
    assert np.count_nonzero(moving) > 100 and np.all(np.diff(out.delta[moving]) > 0.0)


@pytest.mark.parametrize('strategy', ['continuous', 'semi_continuous', 'discrete'])
def test_a_preview_past_the_next_vertex_forwards_only_what_delta_can_follow(setup, strategy):
    # a 300 ms preview over segments of 0.2 to 0.23 s: the chunk the planner publishes at a
    # grant reaches past the next vertex, not granted yet (a wait there, which a delta in
    # motion cannot make: it is not forwarded until the vertex is granted in advance), and
    # past the end of the run (delta there: the last segment's plan, not the rest before)
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, strategy, horizon_ns=300 * MS)
    assert p.run()
    assert p.infeasible == []
    t, v = p.task.t_ns, p.task.values
    assert act.within_limits((t - t[0]) * 1e-9, v[:, 3], tol=1e-6)


def test_a_start_waits_for_kinematics(setup):
    # nothing takes /task_trajectory: the start waits at vertex 0 (no plan, no move), the
    # state says why, and the start goes on when kinematics comes
    mech, act, traj = setup
    ex = PlanExecutor(mech, act, 'discrete')
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0, 0)
    ex.set_linked(False, 0)
    assert ex.state.startswith('waiting_for_kinematics')
    ex.on_chunk(PlannerCore(traj).chunk(0), 0)
    ex.on_planner_state('waiting_at_vertex 0', 0)
    ex.on_planner_state('waiting_at_vertex 0', 1 * MS)     # a repeat logs nothing more
    assert ex.phase == 'idle' and ex.move is None and ex.want_grant is None
    assert ex.state.startswith('waiting_for_kinematics')
    assert ex.log.count('the start waits: nothing subscribes to /task_trajectory') == 1
    chunk = PlannerCore(traj).chunk(2 * MS)
    assert ex.on_chunk(chunk, 2 * MS) is None               # nothing goes out meanwhile
    ex.set_linked(True, 5 * MS)
    assert ex.phase == 'planning' and ex.state.startswith('planning 0')
    out = ex.on_chunk(chunk, 60 * MS)           # the first one forwarded, come late: its
    assert out is not None and out.t_ns[0] == 61 * MS     # past head was owed to nobody
    assert chunk.t_ns[0] < 60 * MS and ex.dropped_samples == 0


@pytest.mark.parametrize('first, second', [('continuous', 'discrete'),
                                           ('semi_continuous_optimal', 'continuous')])
def test_back_to_back_runs_with_a_strategy_change_between_them(setup, first, second):
    """The next start begins where the last run left delta; every chunk is feasible."""
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, first)
    assert p.run() and p.ex.phase == 'done'
    end = p.task.values[-1, 3]
    assert end == pytest.approx(get_strategy(first).plan(Problem(mech, traj, act))
                                .segments[-1].knot_delta[-1], abs=1e-12)
    p.step(5)
    assert p.ex.request_strategy(second)[0]
    p.step(5)
    assert p.task.values[-1, 3] == end          # a new plan does not move delta at rest
    # the next start while the new plan is still being computed, answered before the state
    # topic shows the start: the end samples still in the chunk keep delta where it was
    p.plan_ticks = 1
    assert p.run() and p.ex.phase == 'done'
    assert p.infeasible == []
    assert act.within_limits(p.task.t_ns * 1e-9, p.task.values[:, 3], tol=1e-6)


def _manager_at_rest(setup):
    """Return a discrete manager with the trajectory, delta measured at 0, nothing sent."""
    mech, act, traj = setup
    ex = PlanExecutor(mech, act, 'discrete')
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0, 0)
    ex.on_commanded_end(None, 0)          # (delta stands as measured)
    return ex


def _late_manager(setup):
    """Return (the planner running segment 0, a manager that has seen no state yet)."""
    core = PlannerCore(setup[2])
    core.start(0)
    core.continue_(50 * MS)
    return core, _manager_at_rest(setup)


def test_a_manager_started_during_a_run_faults_on_the_first_chunk(setup):
    # the planner's latched state history is replayed to a late manager (idle, a start,
    # ...): the first chunk, which is never replayed, shows the planner mid-run
    core, ex = _late_manager(setup)
    for state in ('idle', 'waiting_at_vertex 0', 'running 0'):
        ex.on_planner_state(state, 300 * MS)
    assert ex.phase != 'fault'
    ex.on_chunk(core.chunk(300 * MS), 300 * MS)
    assert ex.phase == 'fault' and 'started during a run' in ex.fault
    # and it commands no plan of its own: delta stays as measured on every sample
    out = ex.task(300 * MS)
    assert np.all(out.delta == 0.0)


def test_a_plan_from_the_start_answered_in_the_fault_is_not_followed(setup):
    # the late manager asked for a plan from the start when it got the trajectory; the
    # answer comes after the first chunk's fault: it is kept for a start, but delta does
    # not follow it. (Before, its segments were installed, and the chunks in the fault got
    # the plan's delta of the segment the planner is in, 0.12 m from the robot's: kinematics
    # refused every join, theta_1 at 99 rad/s.)
    core, ex = _late_manager(setup)
    req = ex.plan_request
    assert req is not None and req.start_segment == 0
    ex.on_chunk(core.chunk(300 * MS), 300 * MS)
    assert ex.phase == 'fault' and 'started during a run' in ex.fault
    answer = compute(req)
    assert abs(float(answer.plan.segments[0].delta_at(0.1)[0])) > 1e-3  # (it would move)
    ex.plan_done(answer, 310 * MS)
    assert ex.segplans == {} and ex.plan is None
    out = ex.on_chunk(core.chunk(320 * MS), 320 * MS)
    assert np.all(out.delta == 0.0)
    assert ex.cached_answer(dataclasses.replace(req, request_id=99)) is not None


@pytest.mark.parametrize('held_first', [True, False])
def test_a_late_manager_commands_delta_where_the_controller_holds_it(setup, held_first):
    # the measured delta is quantized (40 um) and within that of the command: a manager
    # just started forwards delta where kinematics' latched end says the controller holds
    # it, whichever comes first; it forwards nothing, and refuses a reset, until that end
    # comes, however late after the link (the topics are matched one by one)
    mech, act, traj = setup
    core = PlannerCore(traj)
    core.start(0)
    core.continue_(50 * MS)
    now = int(traj.vertex_times[1] * 1e9) + 2000 * MS
    assert core.state_at(now) == 'waiting_at_vertex 1'
    ex = PlanExecutor(mech, act, 'discrete')
    ex.set_linked(False, now)
    ex.set_trajectory(traj)
    theta, _ = mech.inverse_kinematics(np.asarray(traj.segments[1].pose_at(0.0)), 0.01234)
    held = np.concatenate([theta, [0.01234]])
    if held_first:
        ex.on_commanded_end(held, now - 1000 * MS)
    ex.on_measured(0.01236, 0.0, now)
    ex.set_linked(True, now)
    first = ex.on_chunk(core.chunk(now + 10 * MS), now + 10 * MS)
    assert ex.phase == 'fault' and 'started during a run' in ex.fault
    if held_first:
        assert np.all(first.delta == held[3])
    else:
        assert first is None              # waiting for where the controller holds
        assert ex.on_chunk(core.chunk(now + 900 * MS), now + 900 * MS) is None
        ex.on_measured(0.01236, 0.0, now + 900 * MS)
        assert ex.reset(now + 900 * MS) == (False,
                                            'cannot reset: no /kinematics/commanded_end yet')
        ex.on_commanded_end(held, now - 1000 * MS)
    out = ex.on_chunk(core.chunk(now + 20 * MS), now + 20 * MS)
    assert np.all(out.delta == held[3])


def test_a_reset_waits_until_kinematics_takes_the_task_trajectories(setup):
    # a manager just started may not be matched with kinematics yet (discovery pairs the
    # processes one by one): a reset then would plan and start a move whose first samples
    # reach nobody, and the chunks sent once the link comes would begin in the middle of it
    # (the CI failure of test_manager_restarted_mid_run: delta at -7.9 m/s at the join)
    core, ex = _late_manager(setup)
    ex.on_chunk(core.chunk(100 * MS), 100 * MS)
    assert ex.phase == 'fault'
    _held_in_segment_0(core, ex, 100 * MS)
    ex.set_linked(False, 410 * MS)
    ex.on_chunk(core.chunk(420 * MS), 420 * MS)
    asked = ex.plan_request                          # (the one from the start, filed before)
    ok, msg = ex.reset(430 * MS)
    assert not ok and msg == 'cannot reset: no kinematics takes /task_trajectory yet'
    assert ex.phase == 'fault' and ex.move is None and ex.plan_request is asked
    ex.set_linked(True, 440 * MS)
    ok, msg = ex.reset(440 * MS)
    assert ok, msg


def _held_in_segment_0(core, ex, now_ns):
    """Hold the planner at ``now_ns``; give the manager its state and chunk once held."""
    assert core.hold(True, now_ns)[0]
    t = now_ns + 300 * MS
    assert core.state_at(t) == 'held 0'
    ex.on_planner_state('held 0', t)
    ex.on_chunk(core.chunk(t), t)
    ex.on_measured(0.0, 0.0, t)


@pytest.mark.parametrize('history', [(), ('idle',), ('idle', 'waiting_at_vertex 0')])
def test_a_reset_waits_for_a_planner_state_that_agrees_with_its_trajectory(setup, history):
    # a manager just started has the planner's chunks (mid-run) before all of its latched
    # state history, seconds later now and then: a reset from an older state (none, idle)
    # left it idle while the planner waited mid-run (the CI failure of
    # test_manager_restarted_mid_run: planner 'waiting_at_vertex 2', manager 'idle')
    core, ex = _late_manager(setup)
    ex.on_chunk(core.chunk(100 * MS), 100 * MS)
    assert ex.phase == 'fault'
    assert core.hold(True, 100 * MS)[0]
    for state in history:
        ex.on_planner_state(state, 200 * MS)
    ex.on_chunk(core.chunk(400 * MS), 400 * MS)
    ex.on_measured(0.0, 0.0, 400 * MS)
    ok, msg = ex.reset(410 * MS)
    assert not ok and msg.startswith('cannot reset: no planner state agrees with its '
                                     'trajectory yet'), msg
    assert ex.phase == 'fault'
    for state in ('running 0', 'holding 0', 'held 0'):      # the rest of the history
        ex.on_planner_state(state, 420 * MS)
    ok, msg = ex.reset(430 * MS)
    assert ok and 'held pose' in msg, msg
    assert ex.phase != 'idle'


@pytest.mark.parametrize('chunk_first', [True, False])
def test_a_replayed_start_does_not_clear_the_fault_of_a_late_manager(setup, chunk_first):
    # the replayed history can come after the first chunk: its start is not a new one
    # while the chunks show the planner mid-run; a new start (state and chunk at motion
    # time 0, in either order) clears the fault
    traj = setup[2]
    core, ex = _late_manager(setup)
    ex.on_chunk(core.chunk(300 * MS), 300 * MS)
    assert ex.phase == 'fault'
    for state in ('idle', 'waiting_at_vertex 0', 'running 0', 'done', 'waiting_at_vertex 0'):
        ex.on_planner_state(state, 310 * MS)
        assert ex.phase == 'fault', state
    ex.on_chunk(core.chunk(320 * MS), 320 * MS)
    assert ex.phase == 'fault'
    new = PlannerCore(traj)
    new.start(400 * MS)
    chunk = new.chunk(400 * MS)
    t1 = int(chunk.t_ns[-1])                     # (the start takes effect a lead later)
    assert new.state_at(t1) == 'waiting_at_vertex 0'
    events = [lambda: ex.on_chunk(chunk, 400 * MS),
              lambda: ex.on_planner_state(new.state_at(t1), 401 * MS)]
    for event in (events if chunk_first else events[::-1]):
        event()
    assert ex.phase == 'planning' and ex.fault is None
    assert any('fault cleared by a new start' in line for line in ex.log)


def test_a_start_made_before_a_watchdog_fault_does_not_clear_it(setup):
    # a manager stopped 3.5 s just as the operator started a run reads the start's chunk
    # and state, then its watchdog (no /joint_states for 3.5 s), then the planner's
    # states again: the start came before the fault and must not clear it (the planner
    # holds for the fault, and would wait forever for the manager's reset); a start made
    # after the fault does
    traj = setup[2]
    ex = _manager_at_rest(setup)
    core = PlannerCore(traj)
    core.start(100 * MS)
    chunk = core.chunk(100 * MS)
    wake = 3600 * MS
    ex.on_chunk(chunk, wake)
    ex.on_planner_state('waiting_at_vertex 0', wake)
    assert ex.phase not in ('fault', 'idle'), ex.phase
    ex.check_watchdogs(wake + 50 * MS)
    assert ex.phase == 'fault' and ex.fault.startswith('no /joint_states'), ex.fault
    ex.on_measured(0.0, 0.0, wake + 60 * MS)
    ex.on_planner_state('held 0', wake + 70 * MS)
    ex.on_planner_state('waiting_at_vertex 0', wake + 80 * MS)
    ex.on_chunk(chunk, wake + 90 * MS)
    assert ex.phase == 'fault', ex.phase
    assert any('a start from before the fault does not clear it' in line for line in ex.log)
    new = PlannerCore(traj)                      # the operator starts again
    new.start(wake + 500 * MS)
    fresh = new.chunk(wake + 500 * MS)
    ex.on_chunk(fresh, wake + 500 * MS)
    ex.on_planner_state(new.state_at(int(fresh.t_ns[-1])), wake + 501 * MS)
    assert ex.phase != 'fault' and ex.fault is None, ex.fault


def test_a_refused_grant_is_not_asked_again_at_once(setup):
    mech, act, traj = setup
    ex = PlanExecutor(mech, act, 'continuous')
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0, 0)
    ex.plan_now(0)
    ex.phase, ex.segment, ex.passed, ex.want_grant = 'moving', 0, 0, 1
    ex.grant_failed(1, 'not running: the planner is waiting_at_vertex 1')
    assert ex.want_grant is None
    ex.phase, ex.vertex, ex.want_grant = 'settling', 1, 1
    ex.grant_failed(1, 'not waiting at a vertex: the planner is running 1')
    assert ex.passed == 1 and ex.phase == 'moving'     # the late answer of a continue


def _planned(setup, strategy):
    """Return (a manager with its plan of the trajectory, the delta the plan ends at)."""
    mech, act, traj = setup
    ex = PlanExecutor(mech, act, strategy)
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0, 0)
    ex.plan_now(0)
    return ex, float(ex.segplans[2].delta_at(traj.durations[2])[0])


def test_the_end_keeps_delta_where_the_plan_leaves_it_when_the_segments_lag(setup):
    # the manager still thinks it is in segment 0 when the chunk shows the end (a loaded
    # machine): after 'done', delta stays at the plan's end, never jumps back
    ex, end = _planned(setup, 'continuous')
    ex.phase, ex.segment, ex.passed = 'moving', 0, 2
    ex.on_planner_state('done', 10 * MS)
    assert ex.phase == 'done' and ex.delta_cmd == end


@pytest.mark.parametrize('segment', [0, 2])
def test_the_next_start_before_the_done_state_keeps_delta_at_the_end(setup, segment):
    # a manager stopped (SIGSTOP) at the end of a run takes, once it goes on, the next run's
    # first chunk before the planner's 'done' (states and chunks come in any order): the
    # chunk at motion time 0 ends the run; delta stays where the plan leaves it, it does not
    # jump to the plan's value at the start (kinematics refused theta_1 at -219 rad/s)
    traj = setup[2]
    ex, end = _planned(setup, 'discrete')
    assert abs(end - float(ex.segplans[0].delta_at(0.0)[0])) > 0.01
    ex.phase, ex.segment, ex.passed = 'moving', segment, 2
    ex.on_planner_state('running 2', 0)
    total = float(traj.vertex_times[-1])           # the end in effect (the last chunk)
    t = 50 * MS + MS * np.arange(600, dtype=np.int64)
    ex.on_chunk(Chunk(t, np.tile([*traj.vertices[0], 0.0], (600, 1)), np.full(600, total)),
                50 * MS)
    assert ex.phase == 'moving'
    core = PlannerCore(traj)
    core.start(100 * MS)
    out = ex.on_chunk(core.chunk(100 * MS), 100 * MS)
    assert np.all(out.delta == end)
    assert ex.phase == 'done'
    ex.on_planner_state('done', 110 * MS)
    ex.on_planner_state('waiting_at_vertex 0', 150 * MS)
    assert ex.phase == 'planning' and ex.delta_cmd == end


def test_a_late_chunk_in_a_run_does_not_end_it(setup):
    # a chunk that comes 20 ms after its first sample: its past head (motion times before
    # the one in effect now) was in effect before; the run goes on
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete')
    p.command(p.core.start(p.now))
    while not (p.core.state_at(p.now) or '').startswith('running 1'):
        p.step()
    late = p.core.chunk(p.now - 20 * MS)
    assert late.tau[0] < p.ex.future.tau[np.searchsorted(p.ex.future.t_ns, p.now) - 1]
    p.ex.on_chunk(late, p.now)
    assert p.ex.phase == 'moving' and p.ex.segment >= 1
    assert p.step(int(20e9 / TICK)) and p.infeasible == []


def test_a_repeated_plan_is_answered_from_the_cache(setup):
    # the same strategy from the same delta on the same trajectory: the verified answer of
    # the first run, with the new request's id; a new trajectory or a refusal is not reused
    mech, act, traj = setup
    pipe = Pipeline(mech, act, traj, 'discrete')
    assert pipe.run()
    first = next(iter(pipe.ex.plan_cache.values()))
    ex = PlanExecutor(mech, act, 'discrete')
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0, 0)
    ex.on_chunk(PlannerCore(traj).chunk(0), 0)
    ex.on_planner_state('waiting_at_vertex 0', 0)
    req = ex.plan_request
    assert ex.cached_answer(req) is None                   # nothing asked before
    ex.plan_done(compute(req), 10 * MS)
    again = dataclasses.replace(req, request_id=req.request_id + 1)
    hit = ex.cached_answer(again)
    assert hit is not None and hit.request_id == again.request_id
    assert hit.plan is ex.plan and hit.plan.switches == first.plan.switches
    assert ex.cached_answer(dataclasses.replace(again, delta=again.delta + 1e-3)) is None
    assert ex.cached_answer(dataclasses.replace(again, strategy='single')) is None
    same_path = polygon([[0.45, 0.45], [0.75, 0.45], [0.55, 0.25]], 0.0, 0.6, name='tri')
    other = dataclasses.replace(again, problem=Problem(mech, same_path, act))
    assert ex.cached_answer(other) is None                 # another (reloaded) trajectory
    bad = dataclasses.replace(again, request_id=again.request_id + 1, delta=0.002)
    ex.plan_request = bad
    ex.plan_done(PlanResult(bad.request_id, error='refused'), 20 * MS)
    assert ex.cached_answer(bad) is None


def test_only_samples_never_forwarded_count_as_dropped(setup):
    # the chunks overlap (each covers the preview horizon): the past head of a late chunk
    # was forwarded by the one before and is not lost; a gap beyond it is
    mech, act, traj = setup
    core = PlannerCore(traj, lead_ns=30 * MS)
    core.start(0)
    ex = PlanExecutor(mech, act, 'discrete', lead_ns=30 * MS)
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0, 0)
    ex.on_commanded_end(None, 0)
    first = ex.on_chunk(core.chunk(0), 0)
    assert first is not None and ex.dropped_samples == 0
    late = core.chunk(50 * MS)                   # handled 60 ms after it was published
    assert late.t_ns[0] < 110 * MS <= first.t_ns[-1]
    ex.on_chunk(late, 110 * MS)
    assert ex.dropped_samples == 0
    gap = core.chunk(400 * MS)                   # nothing between: handled 500 ms late
    ex.on_chunk(gap, 900 * MS)
    past = gap.t_ns[(gap.t_ns <= 900 * MS) & (gap.t_ns > late.t_ns[-1])]
    assert len(past) > 0 and ex.dropped_samples == len(past)


def test_a_fault_of_kinematics_feedback_holds_until_kinematics_cleared_it(setup):
    # kinematics stopped the robot on implausible feedback (its latched ~/fault): the
    # manager faults, which holds the planner, and its reset is refused until kinematics'
    # own reset has cleared the fault
    core, ex = _late_manager(setup)
    ex.on_planner_state('running 0', 90 * MS)
    ex.on_chunk(core.chunk(100 * MS), 100 * MS)     # (a mid-run fault of its own first)
    ex.on_kinematics_fault('')
    assert 'started during a run' in ex.fault
    ex.on_kinematics_fault('encoder of theta_2 frozen: measured 0.1 rad for 0.25 s')
    assert ex.phase == 'fault' and ex.fault == ('kinematics holds: encoder of theta_2 '
                                                'frozen: measured 0.1 rad for 0.25 s')
    assert ex.want_hold
    _held_in_segment_0(core, ex, 100 * MS)
    ok, msg = ex.reset(410 * MS)
    assert not ok and msg == ('cannot reset: kinematics holds (encoder of theta_2 frozen: '
                              'measured 0.1 rad for 0.25 s); call /kinematics/reset first')
    ex.on_kinematics_fault('')                       # kinematics' reset cleared it
    assert ex.phase == 'fault'                       # (only the manager's reset clears it)
    ok, msg = ex.reset(420 * MS)
    assert ok, msg


def test_a_fault_of_kinematics_feedback_faults_an_idle_manager_once(setup):
    # idle: the manager faults (nothing to hold); a second reason while it holds on the
    # first does not replace it; cleared, only the manager's reset leaves the fault
    _, ex = _late_manager(setup)
    ex.on_planner_state('idle', 0)
    ex.on_kinematics_fault("joint 'delta' position is nan")
    assert ex.phase == 'fault' and not ex.want_hold
    ex.on_kinematics_fault('tracking error of theta_1 0.06 rad > 0.05 rad')
    assert ex.fault == "kinematics holds: joint 'delta' position is nan"
    assert not ex.reset(10 * MS)[0]
    ex.on_kinematics_fault('')
    assert ex.phase == 'fault'


@pytest.mark.parametrize('stop_s', [0.15, 0.45])
def test_kinematics_that_stops_sending_mid_run_is_a_fault_that_holds(setup, stop_s):
    # kinematics stalls or dies: the last trajectory it sent runs out at the controller,
    # and the robot stands at its end while the manager forwards on
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete', horizon_ns=200 * MS)
    seen = {}

    def during(pl):
        if pl.now >= stop_s * 1e9 and pl.kinematics_sends:
            pl.kinematics_sends = False
            seen['end'] = pl.ex.held_ns           # where what kinematics sent ends
        if pl.ex.phase == 'fault' and 'fault' not in seen:
            seen['fault'] = pl.now
    assert not p.run(limit_s=3.0, during=during)
    assert p.ex.phase == 'fault' and p.ex.fault.startswith('kinematics sent up to'), p.ex.fault
    # the first forwarded sample after that end, kinematics_timeout later (one tick late)
    t_first = int(p.ex.sent.window(seen['end'] + 1, 2 ** 62)[0][0])
    late = seen['fault'] - t_first
    assert 250 * MS <= late <= 250 * MS + 2 * TICK, late
    assert p.core.state_at(p.now).startswith(('held', 'waiting_at_vertex')), \
        p.core.state_at(p.now)


def test_kinematics_that_sends_late_but_within_what_it_sent_is_no_fault(setup):
    # its ~/commanded_end comes 150 ms after each chunk: the controller still has the
    # preview of the one before, so nothing ran out
    mech, act, traj = setup
    p = Pipeline(mech, act, traj, 'discrete', horizon_ns=400 * MS)
    queue = []
    p.kinematics_sends = False
    add = p._add

    def delayed(out):
        add(out)
        if out is not None:
            theta, _ = mech.inverse_kinematics(out.pose[-1], float(out.delta[-1]))
            queue.append((p.now + 150 * MS, [*theta, float(out.delta[-1])],
                          int(out.t_ns[-1])))
    p._add = delayed

    def during(pl):
        while queue and queue[0][0] <= pl.now:
            _, q, end = queue.pop(0)
            pl.ex.on_commanded_end(q, end)
    assert p.run(during=during) and p.ex.phase == 'done', p.ex.fault
