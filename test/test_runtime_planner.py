"""Unit tests of the planner's state machine (no ROS spinning)."""

import math

import numpy as np
import pytest

from rrr_redundancy.runtime.planner import PlannerCore, smoothstep, TimeScaling
from rrr_redundancy.trajectories import polygon


@pytest.fixture
def traj():
    return polygon([[0.45, 0.45], [0.75, 0.45], [0.55, 0.25]], 0.0, 0.6, name='tri')


def _run(core, n, dt=None):
    return [core.tick(dt) for _ in range(n)]


def test_idle_streams_start_pose_and_start_waits_at_vertex_0(traj):
    core = PlannerCore(traj, 0.002)
    assert core.tick().state == 'idle'
    assert core.tick().pose == (0.45, 0.45, 0.0)
    assert core.start() == (True, 'started: waiting at vertex 0 for continue')
    assert not core.start()[0]
    ticks = _run(core, 10)
    assert all(t.state == 'waiting_at_vertex 0' and t.pose == (0.45, 0.45, 0.0) for t in ticks)


def test_stops_exactly_at_every_vertex_and_waits_for_the_grant(traj):
    core = PlannerCore(traj, 0.003)             # does not divide the segment durations
    core.start()
    assert core.continue_()[0]
    for k in (1, 2):
        for _ in range(1000):
            tick = core.tick(0.003 * (1.0 + 0.3 * math.sin(core.t_motion * 50)))   # jitter
            if tick.state.startswith('waiting'):
                break
        assert tick.state == f'waiting_at_vertex {k}'
        assert tick.pose == (*traj.vertices[k], 0.0)          # exactly, not approximately
        assert tick.t_motion == pytest.approx(traj.vertex_times[k], abs=1e-12)
        held = _run(core, 20)
        assert all(t.pose == tick.pose for t in held)
        assert core.continue_()[0]
    ticks = _run(core, 1000)
    assert ticks[-1].state == 'done'
    assert ticks[-1].pose == (*traj.vertices[-1], 0.0)


def test_pre_granted_vertex_is_passed_without_pause(traj):
    core = PlannerCore(traj, 0.002)
    core.start()
    assert not core.pass_next()[0]              # waiting at vertex 0: nothing to pre-grant
    core.continue_()
    core.tick()
    assert not core.continue_()[0]              # running: continue is refused (harmless)
    ok, msg = core.pass_next()
    assert ok and 'vertex 1 granted in advance' in msg
    assert 'already granted' in core.pass_next()[1]
    states = [t.state for t in _run(core, 400)]
    assert 'waiting_at_vertex 1' not in states
    assert 'running 1' in states and 'waiting_at_vertex 2' in states


def test_without_handshake_runs_through(traj):
    core = PlannerCore(traj, 0.002, handshake=False)
    core.start()
    ticks = _run(core, 400)
    assert not any(t.state.startswith('waiting') for t in ticks)
    assert ticks[-1].state == 'done'


def test_hold_mid_segment_ramps_smoothly_and_resumes_from_the_held_time(traj):
    core = PlannerCore(traj, 0.001, handshake=False, ramp_time=0.1)
    core.start()
    _run(core, 80)                               # inside segment 0 (0.23 s)
    assert core.hold(True)[0]
    ticks = _run(core, 300)
    assert ticks[-1].state == 'held 0'
    t_held = core.t_motion
    assert 0.08 < t_held < traj.durations[0]
    assert core.hold(False)[0]
    ticks += _run(core, 1000)
    xy = np.array([t.pose[:2] for t in ticks])
    v = np.hypot(*np.diff(xy, axis=0).T) / 0.001
    assert np.max(np.abs(np.diff(v))) / 0.001 < 5.78 * traj.segments[0].length / \
        traj.durations[0] ** 2 + traj.max_speed() * 1.5 / 0.1 + 1.0
    assert v.max() <= traj.max_speed() * 1.001
    rates = [t.rate for t in ticks if t.state != 'done']
    assert min(rates) == 0.0 and max(np.abs(np.diff(rates))) <= 1.5 * 0.001 / 0.1 + 1e-12
    assert ticks[-1].state == 'done'


def test_hold_refused_when_idle_and_continue_when_idle(traj):
    core = PlannerCore(traj, 0.002)
    assert not core.hold(True)[0]
    assert not core.continue_()[0]


def test_time_scaling():
    s = TimeScaling(0.1)
    assert s.rate == 1.0 and smoothstep(0.5) == 0.5
    s.target = 0.0
    total = sum(s.step(0.001) for _ in range(200))
    assert s.rate == 0.0
    assert total == pytest.approx(0.05, abs=1e-4)   # integral of the smoothstep ramp
    with pytest.raises(ValueError):
        TimeScaling(-1.0)
