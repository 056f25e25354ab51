"""The approach move (runtime.approach) and the executor's use of it, at a start and a reset."""

import math

import numpy as np
import pytest

from rrr_redundancy.actuator import DeltaActuator
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.runtime.approach import ApproachError, ApproachLimits, plan_approach
from rrr_redundancy.runtime.executor import PlanExecutor
from rrr_redundancy.runtime.planner import PlannerCore
from rrr_redundancy.runtime.trajectory_gate import derivatives
from rrr_redundancy.strategies import Problem, StrategyOptions
from rrr_redundancy.trajectories import polygon

MS = 1_000_000
START = np.array([0.45, 0.45, 0.0])          # the first pose of the trajectory below


@pytest.fixture(scope='module')
def setup():
    mech = Mechanism.paper()
    act = DeltaActuator.for_mechanism(mech)
    traj = polygon([[0.45, 0.45], [0.75, 0.45], [0.55, 0.25]], 0.0, 0.6, name='tri')
    return mech, act, traj, Problem(mech, traj, act, StrategyOptions())


def _q(mech, pose, delta=0.0):
    theta, reach = mech.inverse_kinematics(np.asarray(pose, dtype=float), delta)
    assert np.all(reach)
    return np.concatenate([theta, [delta]])


def _plan(setup, q, limits=ApproachLimits()):
    mech, _, _, problem = setup
    return plan_approach(mech, q, START, 0.0, 0, limits, problem.feasible_gamma, problem.sign,
                         mech.prismatic[0].stroke)


@pytest.mark.parametrize('offset', [(0.05, 0.0, 0.0), (0.0, 0.0, math.radians(20)),
                                    (0.03, -0.04, math.radians(-20))])
def test_an_approach_goes_from_the_actuators_to_the_target_within_its_speeds(setup, offset):
    # 5 cm, 20 deg, both: from the actuators' own pose (its thetas are theirs), straight,
    # at rest at both ends, never faster than the approach speeds, safe all the way
    mech, _, _, problem = setup
    q = _q(mech, START + offset)
    lim = ApproachLimits(speed=0.05, angular_speed=0.5)
    a = _plan(setup, q, lim)
    t = a.t0_ns + MS * np.arange(int(round(a.duration * 1e3)) + 1)
    pose, delta = a.at(t)
    np.testing.assert_allclose(pose[0], START + offset, atol=1e-9)
    np.testing.assert_allclose(_q(mech, pose[0]), q, atol=1e-9)
    np.testing.assert_array_equal(pose[-1], START)
    v, _ = derivatives(t, np.column_stack([pose, delta]))
    assert np.hypot(v[:, 0], v[:, 1]).max() <= lim.speed * (1 + 1e-3)
    assert np.abs(v[:, 2]).max() <= lim.angular_speed * (1 + 1e-3)
    assert np.abs(v[[0, -1]]).max() < 1e-3                    # at rest at both ends
    assert np.all(np.isfinite(problem.feasible_gamma(pose, delta)))
    assert a.min_abs_det >= problem.options.det_hard
    assert a.duration >= lim.min_time


#: a start and a target on the plans' side (det A > 0.05) whose straight line crosses the
#: type-2 singularity (min det A -0.048 on the way)
ACROSS = ([0.603, 0.885, -0.414], [0.488, 0.949, -0.835])


def test_an_approach_across_a_singularity_is_refused_with_where(setup):
    mech, _, _, problem = setup
    start, target = ACROSS
    with pytest.raises(ApproachError,
                       match=r'unsafe at 1\.694 s of 4\.936 s: .* det A = 0\.00499'):
        plan_approach(mech, _q(mech, start), target, 0.0, 0, ApproachLimits(),
                      problem.feasible_gamma, problem.sign, mech.prismatic[0].stroke)


def test_an_approach_from_a_pose_below_det_hard_is_refused(setup):
    # phi -50.5 deg is on the plans' side, but |det A| there is below det_hard (0.005)
    mech = setup[0]
    pose = [0.45, 0.45, math.radians(-50.5)]
    assert 0.0 < mech.det_a(pose, 0.0) < 0.005
    with pytest.raises(ApproachError, match=r'unsafe at 0\.000 s '):
        _plan(setup, _q(mech, pose))


def test_the_assembly_mode_of_the_actuators_is_the_plans_one(setup):
    # joint positions alone have an assembly mode on each side of the singularities (two
    # in the working mode here): the pose taken is the one on the plans' side
    mech, _, _, problem = setup
    q = _q(mech, START + [0.05, 0.0, 0.3])
    assert len(mech.forward_kinematics(q[:3], 0.0)) >= 2
    a = _plan(setup, q)
    np.testing.assert_allclose(a.start[:3], START + [0.05, 0.0, 0.3], atol=1e-9)


def test_bad_approach_limits_are_refused_by_name():
    with pytest.raises(ValueError, match='approach speed'):
        ApproachLimits(speed=0.0)
    with pytest.raises(ValueError, match='start_tolerance'):
        ApproachLimits(start_tolerance=(0.1, 0.1, 0.1))


def _executor(setup, **kw):
    mech, act, traj, _ = setup
    ex = PlanExecutor(mech, act, 'discrete', **kw)
    ex.on_commanded_end(None, 0)          # kinematics, just started, has sent nothing
    ex.set_trajectory(traj)
    return ex


def _forwarded(ex, core, now):
    out = ex.on_chunk(core.chunk(now), now)
    return out if out is not None else ex.task(now, own=True)


def test_a_start_away_from_the_first_pose_approaches_it_first(setup):
    # the robot stands 5 cm and 20 deg away, nothing sent yet: the first poses forwarded
    # are the measured ones, then the approach, then vertex 0 is worked on at the first pose
    mech, _, traj, _ = setup
    ex = _executor(setup)
    q = _q(mech, START + [0.05, 0.0, math.radians(20)])
    ex.on_measured(0.0, 0.0, 0, positions=q)
    ex.plan_now(0)
    core = PlannerCore(traj)
    assert ex.on_chunk(core.chunk(0), 0) is None     # idle: no jump to the first pose
    core.start(0)
    ex.on_planner_state(core.state_at(60 * MS), 60 * MS)
    assert ex.phase == 'approaching' and ex.state.startswith('approaching 0')
    out = _forwarded(ex, core, 60 * MS)
    np.testing.assert_allclose(_q(mech, out.pose[0], out.delta[0]), q, atol=1e-9)
    end = ex.approach.end_ns
    ex.on_measured(0.0, 0.0, end, positions=_q(mech, START))
    assert ex.phase in ('planning', 'reconfiguring', 'settling')
    later = _forwarded(ex, core, end)
    np.testing.assert_array_equal(later.pose[later.t_ns > end], core.chunk(end).pose[
        core.chunk(end).t_ns > end][:np.count_nonzero(later.t_ns > end)])


def test_a_start_at_the_first_pose_makes_no_approach(setup):
    mech, _, traj, _ = setup
    ex = _executor(setup)
    ex.on_measured(0.0, 0.0, 0, positions=_q(mech, START) + [2e-4, -2e-4, 1e-4, 1e-5])
    ex.plan_now(0)
    ex.on_chunk(PlannerCore(traj).chunk(0), 0)
    ex.on_planner_state('waiting_at_vertex 0', 10 * MS)
    assert ex.phase != 'approaching' and ex.approach is None


def test_a_start_from_across_a_singularity_is_refused_and_holds(setup):
    mech, act, _, _ = setup
    start, target = ACROSS
    ex = PlanExecutor(mech, act, 'discrete')
    traj = polygon([target[:2], [0.50, 0.93], [0.47, 0.93]], target[2], 0.6)
    ex.set_trajectory(traj)
    ex.on_measured(0.0, 0.0, 0, positions=_q(mech, start))
    ex.on_chunk(PlannerCore(traj).chunk(0), 0)
    ex.on_planner_state('waiting_at_vertex 0', 10 * MS)
    assert ex.phase == 'fault' and 'start refused: no safe approach' in ex.fault
    assert ex.want_hold and ex.approach is None


def _waiting_at_vertex_1(traj):
    """Return (the planner granted vertex 0 only, a time it waits at vertex 1)."""
    core = PlannerCore(traj)
    core.start(0)
    core.continue_(50 * MS)
    now = int(traj.vertex_times[1] * 1e9) + 2000 * MS
    assert core.state_at(now) == 'waiting_at_vertex 1'
    return core, now


def _stopped_short(setup):
    """Return a restarted manager in fault; the planner waits at vertex 1, the robot short."""
    mech, _, traj, _ = setup
    core, now = _waiting_at_vertex_1(traj)
    ex = _executor(setup)
    short = np.array(traj.segments[0].pose_at(0.8 * traj.durations[0]))
    held = _q(mech, short)
    ex.on_commanded_end(held, now - 1000 * MS)
    ex.on_measured(0.0, 0.0, now, positions=held + [3e-4, 0.0, -3e-4, 2e-5])
    ex.plan_now(now)
    ex.on_planner_state('waiting_at_vertex 1', now)
    assert ex.on_chunk(core.chunk(now), now) is None      # (no jump is forwarded)
    assert ex.phase == 'fault' and 'started during a run' in ex.fault
    assert any('nothing forwarded while fault' in line for line in ex.log)
    return ex, core, now, held


def test_a_reset_after_a_stop_short_of_the_vertex_approaches_it_from_the_held_point(setup):
    # kinematics stopped the robot short of vertex 1 while the manager was away: the reset
    # moves it from where the controller holds to the vertex (the join is exact), then
    # plans and reconfigures there; the poses at the vertex are the planner's again
    mech, _, traj, _ = setup
    ex, core, now, held = _stopped_short(setup)
    ok, msg = ex.reset(now)
    assert ok and 'approaching vertex 1' in msg, msg
    out = ex.task(now, own=True)
    first = out.t_ns < ex.approach.t0_ns + MS
    np.testing.assert_allclose(_q(mech, out.pose[first][0], out.delta[first][0]), held,
                               atol=1e-9)
    theta = np.array([_q(mech, p, d) for p, d in zip(out.pose, out.delta)])
    assert np.abs(np.diff(theta, axis=0)).max() < 1e-3       # no jump on the way
    end = ex.approach.end_ns
    ex.on_measured(0.0, 0.0, end, positions=_q(mech, traj.segments[1].pose_at(0.0)))
    assert ex.phase == 'planning' and ex.vertex == 1
    ex.plan_now(end)
    assert ex.phase in ('reconfiguring', 'settling')
    after = _forwarded(ex, core, end + MS)
    np.testing.assert_array_equal(after.pose, core.chunk(end + MS).pose[
        core.chunk(end + MS).t_ns > end + MS][:len(after.pose)])


def test_a_reset_with_the_actuators_away_from_the_held_point_is_refused(setup):
    ex, core, now, held = _stopped_short(setup)
    ex.on_measured(0.0, 0.0, now, positions=held + [0.0, 0.02, 0.0, 0.0])
    ok, msg = ex.reset(now)
    assert not ok and 'theta_2 is measured at' in msg and 'start tolerance' in msg, msg
    assert ex.phase == 'fault' and ex.approach is None


def test_a_replayed_start_approaches_nothing_before_the_first_chunk(setup):
    # a manager restarted mid-run first gets the planner's state history, oldest first; the
    # start in it is an earlier one (the planner waits at vertex 1, the robot stands there):
    # nothing is approached, planned or moved on a state alone. The first chunk shows the
    # run: a fault, and what is forwarded stays where the robot stands. (Before, the start
    # of the history began an approach to vertex 0, which went on through the fault.)
    mech, _, traj, _ = setup
    core, now = _waiting_at_vertex_1(traj)
    ex = _executor(setup)
    at = _q(mech, traj.segments[1].pose_at(0.0))
    ex.on_commanded_end(at, now - 1000 * MS)
    ex.on_measured(0.0, 0.0, now, positions=at)
    ex.plan_now(now)
    for state in ('idle', 'waiting_at_vertex 0', 'running 0', 'waiting_at_vertex 1'):
        ex.on_planner_state(state, now)
        assert ex.phase == 'idle' and ex.approach is None and ex.move is None, state
        assert ex.plan_request is None
    out = ex.on_chunk(core.chunk(now), now)
    assert ex.phase == 'fault' and 'started during a run' in ex.fault
    assert ex.approach is None
    np.testing.assert_array_equal(out.pose, core.chunk(now).pose[:len(out.pose)])
    assert np.all(out.delta == 0.0)


def test_a_start_state_before_its_chunk_starts_when_the_chunk_comes(setup):
    # the state and the chunks come on two topics, in any order: a start shown before any
    # chunk (a just started manager) waits for the chunk, then goes on as any start
    mech, _, traj, _ = setup
    ex = _executor(setup)
    ex.on_measured(0.0, 0.0, 0, positions=_q(mech, START))
    ex.plan_now(0)
    ex.on_planner_state('waiting_at_vertex 0', 60 * MS)
    assert ex.phase == 'idle'
    core = PlannerCore(traj)
    core.start(0)
    ex.on_chunk(core.chunk(60 * MS), 60 * MS)
    assert ex.phase in ('reconfiguring', 'settling') and ex.vertex == 0, ex.state
