"""Unit tests of the planner's committed motion and its commands (no ROS spinning)."""

import numpy as np
import pytest

from rrr_redundancy.runtime.planner import grid_ceil, PlannerCore, ramp, smoothstep
from rrr_redundancy.trajectories import polygon

MS = 1_000_000


@pytest.fixture
def traj():
    return polygon([[0.45, 0.45], [0.75, 0.45], [0.55, 0.25]], 0.0, 0.6, name='tri')


def _states(core, t0, t1, step=MS):
    return [core.state_at(t) for t in range(t0, t1, step)]


def test_idle_then_start_waits_at_vertex_0_from_the_splice(traj):
    core = PlannerCore(traj, lead_ns=30 * MS)
    assert core.state_at(0) == 'idle'
    assert np.array_equal(core.chunk(0).pose[0], [0.45, 0.45, 0.0])
    ok, msg = core.start(5 * MS)
    assert ok and msg == 'started: waiting at vertex 0 for continue'
    assert core.state_at(34 * MS) == 'idle'                # before the splice: unchanged
    assert core.state_at(35 * MS) == 'waiting_at_vertex 0'
    assert not core.start(40 * MS)[0]
    c = core.chunk(40 * MS)
    assert np.all(c.pose == [0.45, 0.45, 0.0]) and np.all(c.tau == 0.0)


def test_the_chunk_is_on_the_grid_up_to_the_horizon(traj):
    core = PlannerCore(traj, lead_ns=30 * MS, horizon_ns=200 * MS)
    c = core.chunk(7_300_000)
    assert c.t_ns[0] == grid_ceil(7_300_000 + 30 * MS, MS)
    assert np.all(np.diff(c.t_ns) == MS) and np.all(c.t_ns % MS == 0)
    assert c.t_ns[-1] <= 7_300_000 + 200 * MS < c.t_ns[-1] + MS


def test_a_chunk_after_a_command_carries_the_whole_change(traj):
    # published a little after the command, it still starts at the command's splice
    core = PlannerCore(traj, lead_ns=30 * MS)
    core.start(0)
    core.continue_(100 * MS)
    c = core.chunk(105 * MS)
    assert c.t_ns[0] == 130 * MS and c.tau[0] > 0.0
    assert core.chunk(131 * MS).t_ns[0] == 161 * MS       # the splice passed: from the lead


def test_stops_exactly_at_every_vertex_and_waits_for_the_grant(traj):
    core = PlannerCore(traj, lead_ns=30 * MS)
    core.start(0)
    now = 40 * MS
    core.continue_(now)
    now += 31 * MS                                # past the splice
    for k in (1, 2):
        while not core.state_at(now).startswith('waiting'):
            now += MS
        assert core.state_at(now) == f'waiting_at_vertex {k}'
        t, pose, tau, _ = core.sample_at(now)
        assert np.array_equal(pose, [*traj.vertices[k], 0.0])      # exactly
        assert tau == traj.vertex_times[k]
        later = [core.sample_at(now + i * MS)[1] for i in range(20)]
        assert all(np.array_equal(p, pose) for p in later)
        assert core.continue_(now)[0]
        now += 31 * MS
    while core.state_at(now) != 'done':
        now += MS
    assert np.array_equal(core.sample_at(now)[1], [*traj.vertices[-1], 0.0])


def test_grants_in_advance_chain_and_are_passed_without_pause(traj):
    core = PlannerCore(traj, lead_ns=30 * MS)
    core.start(0)
    assert not core.pass_next(0)[0]              # waiting at vertex 0: nothing to pre-grant
    core.continue_(40 * MS)
    assert not core.continue_(80 * MS)[0]        # running: continue is refused (harmless)
    ok, msg = core.pass_next(80 * MS)
    assert ok and 'vertex 1 granted in advance' in msg
    ok, msg = core.pass_next(81 * MS)            # the one after it, in a chain
    assert ok and 'vertex 2 granted in advance' in msg
    assert 'already granted' in core.pass_next(82 * MS)[1]
    states = _states(core, 100 * MS, 900 * MS)
    assert not any(s.startswith('waiting') for s in states)
    assert 'running 1' in states and 'running 2' in states and states[-1] == 'done'


def test_without_handshake_runs_through(traj):
    core = PlannerCore(traj, handshake=False, lead_ns=30 * MS)
    assert core.start(0)[1] == 'started'
    states = _states(core, 30 * MS, 800 * MS)
    assert not any(s.startswith('waiting') for s in states) and states[-1] == 'done'


def test_hold_ramps_smoothly_to_rest_and_resumes_from_the_held_time(traj):
    core = PlannerCore(traj, lead_ns=30 * MS, ramp_time=0.1)
    core.start(0)
    core.continue_(0)
    assert core.hold(True, 100 * MS)[0]
    assert 'already held' in core.hold(True, 101 * MS)[1]
    t = np.arange(105, 600) * MS
    tau = np.array([core.sample_at(int(x))[2] for x in t])
    rate = np.diff(tau) / 1e-3
    assert np.allclose(rate[:24], 1.0)                       # until the splice at 130 ms
    assert np.all(np.diff(rate) <= 1e-9)                     # slowing down monotonically
    assert rate[-1] == 0.0 and core.state_at(600 * MS).startswith('held 0')
    held_tau = tau[-1]
    assert core.hold(False, 600 * MS)[0]
    tau2 = np.array([core.sample_at(int(x))[2] for x in np.arange(600, 800) * MS])
    assert tau2[0] == held_tau and tau2[-1] > held_tau      # resumed from the held time
    assert np.max(np.diff(tau2)) <= 1e-3 + 1e-12


def test_the_next_state_change_is_where_the_state_string_changes(traj):
    # against state_at sample by sample: start, grants, a hold with its ramp, the end
    core = PlannerCore(traj, lead_ns=30 * MS, ramp_time=0.05, horizon_ns=300 * MS)
    commands = {0: lambda t: core.start(t),
                150: lambda t: core.hold(True, t), 400: lambda t: core.hold(False, t)}
    checked = changes = 0
    for ms in range(0, 3000):
        now = ms * MS
        if ms in commands:
            assert commands[ms](now)[0]
        if core.state_at(now).startswith('waiting'):
            core.continue_(now)
        nxt = core.next_state_change(now)
        end = int(core.fut.t_ns[-1])
        want = next((t for t in range(now + MS, end + 1, MS)
                     if core.state_at(t) != core.state_at(now)), None)
        assert nxt == want, (ms, core.state_at(now), nxt, want)
        checked += 1
        changes += want is not None
    assert core.state_at(3000 * MS) == 'done' and core.next_state_change(3000 * MS) is None
    assert checked == 3000 and changes > 100


def test_two_commands_in_one_sample_keep_their_order(traj):
    core = PlannerCore(traj, lead_ns=30 * MS)
    core.start(0)
    core.continue_(40 * MS)
    assert core.hold(True, 100 * MS)[0]
    assert core.hold(False, 100 * MS + 1000)[0]              # splices 130 and 131 ms
    assert core.held_at(130 * MS) and not core.held_at(131 * MS)


def test_commands_and_times_are_validated(traj):
    with pytest.raises(ValueError, match='horizon_ns'):
        PlannerCore(traj, lead_ns=30 * MS, horizon_ns=20 * MS)
    with pytest.raises(ValueError, match='ramp_time'):
        PlannerCore(traj, ramp_time=-1.0)
    core = PlannerCore(traj)
    assert not core.hold(True, 0)[0] and not core.continue_(0)[0]


def test_time_scaling():
    u = np.linspace(-0.5, 1.5, 9)
    s = smoothstep(u)
    assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) >= 0.0)
    assert np.allclose(ramp(0.0, 1.0, 0.01, 1e-3, 12)[[0, 9, 11]], [0.1, 1.0, 1.0])
    assert np.all(ramp(1.0, 0.0, 0.0, 1e-3, 3) == 0.0)
