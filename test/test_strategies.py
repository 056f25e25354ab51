"""Tests of the trajectories, the delta actuator model and the redundancy strategies."""

import dataclasses
import math

import numpy as np
import pytest
from rrr_redundancy.actuator import DeltaActuator
from rrr_redundancy.mechanism import Mechanism, PrismaticActuator
from rrr_redundancy.strategies import (get_strategy, Problem, run, STRATEGIES, StrategyError,
                                       StrategyOptions, verify_plan)
from rrr_redundancy.trajectories import polygon

RIGHT = ('right',) * 3
MECH = Mechanism.paper(working_mode=RIGHT)
#: a triangle near the centre of the workspace, comfortable at phi = 0
CENTRAL = polygon([(0.5, 0.42), (0.7, 0.42), (0.6, 0.25)], 0.0, 1.5, name='central')
#: a triangle on which the 3RRR gets close to a type-2 singularity at phi = 0 (fitted t_II)
HARD = polygon([(0.58063, 0.34713), (0.09131, 0.37301), (0.3634, 0.63037)], 0.0, 1.5,
               name='hard')


# ------------------------------------------------------------------------------ trajectories

def test_polygon_rests_at_vertices_and_splits_time_by_length():
    tri = polygon([(0.0, 0.0), (0.3, 0.0), (0.0, 0.4)], 0.1, 1.5)
    assert len(tri.segments) == 3 and tri.closed
    assert tri.duration == pytest.approx(1.5)
    lengths = np.array([s.length for s in tri.segments])
    np.testing.assert_allclose(tri.durations, 1.5 * lengths / lengths.sum(), atol=0.006)
    ticks = tri.durations / 0.01
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-9)
    at = tri.at(tri.vertex_times)
    np.testing.assert_allclose(at.velocity, 0.0, atol=1e-12)
    np.testing.assert_allclose(at.pose[:, :2], tri.vertices, atol=1e-12)
    s = tri.sample(1e-3)
    assert np.all(np.diff(s.t) > 0) and s.t[-1] == pytest.approx(1.5)
    # velocity is the derivative of the position
    v_fd = np.gradient(s.pose[:, :2], s.t, axis=0)
    np.testing.assert_allclose(v_fd[5:-5], s.velocity[5:-5, :2], atol=2e-3)
    assert tri.max_speed() == pytest.approx(max(1.875 * lengths / tri.durations))


def test_polygon_refuses_bad_input():
    with pytest.raises(ValueError, match='crosses itself'):
        polygon([(0, 0), (1, 1), (1, 0), (0, 1)], 0.0, 1.5)
    with pytest.raises(ValueError, match='segment 1 has zero length'):
        polygon([(0, 0), (1, 0), (1, 0)], 0.0, 1.5)
    with pytest.raises(ValueError, match='phi must be one finite value or 3'):
        polygon([(0, 0), (1, 0), (0, 1)], [0.0, 0.1], 1.5)
    with pytest.raises(ValueError, match='duration must be positive'):
        polygon([(0, 0), (1, 0), (0, 1)], 0.0, -1.0)
    with pytest.raises(ValueError, match='not a whole multiple of time_quantum'):
        polygon([(0, 0), (1, 0), (0, 1)], 0.0, 1.5055)
    with pytest.raises(ValueError, match='vertices must be finite'):
        polygon([(0, 0), (math.nan, 0), (0, 1)], 0.0, 1.5)


def test_trajectory_yaml_errors_name_the_key(tmp_path):
    from rrr_redundancy.trajectories import load_trajectories
    p = tmp_path / 't.yaml'
    p.write_text('trajectories:\n  a: {vertices: [[0, 0], [1, 0], [0, 1]], speed: 2}\n')
    with pytest.raises(ValueError, match=r"trajectory 'a': unknown key\(s\) \['speed'\]"):
        load_trajectories(p)
    p.write_text('trajectories:\n  a: {phi: 0.0}\n')
    with pytest.raises(ValueError, match=r"trajectory 'a': missing key\(s\) \['vertices'\]"):
        load_trajectories(p)
    p.write_text('trajectories:\n  a: {vertices: [[0, 0], [1, 0], [0, 1]], duration: fast}\n')
    with pytest.raises(ValueError, match='duration must be a number'):
        load_trajectories(p)
    p.write_text('trajectories:\n  a: {vertices: [[0, 0], [1, 0], [0, 1]]}\n')
    with pytest.raises(ValueError, match=r"no trajectory named \['b'\]"):
        load_trajectories(p, names=['b'])


# ------------------------------------------------------------------------------ actuator

def test_time_optimal_rest_to_rest_moves():
    act = DeltaActuator()
    # triangular profile below v^2 / a = 0.6 m, trapezoidal above
    assert act.move_time(0.0, 0.3) == pytest.approx(2 * math.sqrt(0.3 / 15))
    assert act.move_time(-0.5, 0.5) == pytest.approx(1.0 / 3 + 3 / 15)
    for a, b in ((0.0, 0.3), (0.4, -0.5), (0.1, 0.1)):
        mv = act.move(a, b)
        t = np.linspace(0, mv.duration, 2001)
        pos, vel, acc = mv.at(t)
        assert pos[0] == pytest.approx(a) and pos[-1] == pytest.approx(b)
        assert vel[0] == 0 and abs(vel[-1]) < 1e-12
        assert act.within_limits(t, pos, tol=1e-6)
        assert np.all(np.abs(vel) <= 3 + 1e-12) and np.all(np.abs(acc) <= 15 + 1e-12)
    with pytest.raises(ValueError, match=r'end = 0.6 m is outside the stroke'):
        act.move(0.0, 0.6)
    t = np.linspace(0, 0.1, 101)
    assert not act.within_limits(t, 4.0 * t)             # 4 m/s
    assert not act.within_limits(t, 10.0 * t ** 2)       # 20 m/s^2


# ------------------------------------------------------------------------------ strategies

def test_unknown_strategy_is_refused_with_the_known_names():
    with pytest.raises(ValueError, match=r"unknown strategy 'fast'; known: \[.*'discrete'"):
        get_strategy('fast')
    assert set(STRATEGIES) >= {'none', 'single', 'discrete', 'discrete_on_demand', 'continuous',
                               'semi_continuous', 'continuous_optimal',
                               'semi_continuous_optimal', 'discrete_orientation'}


def test_segment_optimum_is_the_interior_minimum_of_a_dense_scan():
    problem = Problem(MECH, CENTRAL)
    poses = problem.segment_poses(0)
    opt = problem.optimize_segment(0, -0.5, 0.5)
    dense = np.linspace(-0.5, 0.5, 10001)
    cost = problem.cost_many(poses, dense)
    best = int(np.argmin(cost))
    assert 0 < best < len(dense) - 1                    # an interior minimum
    assert cost[best] < 0.95 * cost[0] and cost[best] < 0.95 * cost[-1]
    assert opt.gamma <= cost[best] + 1e-12              # Brent beats the 0.1 mm grid
    assert abs(opt.delta - dense[best]) < 2e-3


def test_discrete_on_demand_keeps_delta_when_the_thresholds_hold():
    res = run(MECH, CENTRAL, 'discrete_on_demand')
    assert res.switches == 0 and res.deltas == [0.0, 0.0, 0.0]
    assert res.plan.segments[0].reconfiguration is None


def test_discrete_on_demand_switches_when_a_threshold_is_violated():
    res = run(MECH, HARD, 'discrete_on_demand')
    first = res.plan.segments[0]
    assert first.reconfiguration is not None and first.reconfiguration.initial
    # with a threshold nothing can meet, it reconfigures before every segment like discrete
    strict = run(MECH, HARD, 'discrete_on_demand', gamma_max=1e-5)
    disc = run(MECH, HARD, 'discrete')
    np.testing.assert_allclose(strict.deltas, disc.deltas)
    assert strict.switches == disc.switches


def singular_delta_pose(plannable=False):
    """
    Find a pose where det A takes both signs as delta sweeps the stroke (and where).

    Return (pose, delta of the largest det A, delta of the smallest, the problem of a small
    triangle from the pose starting at the first delta). ``plannable``: the first such pose
    where the single and the discrete strategies both plan that triangle.
    """
    d = np.linspace(-0.5, 0.5, 201)
    for y in np.linspace(0.0, 0.9, 37):
        for x in np.linspace(0.1, 1.1, 41):
            pose = (x, y, math.radians(-40.0))
            det = MECH.det_a(np.broadcast_to(pose, (201, 3)), d)
            if not (np.any(det > 0.05) and np.any(det < -0.05)):
                continue
            d_pos, d_neg = d[np.nanargmax(det)], d[np.nanargmin(det)]
            tri = polygon([pose[:2], (pose[0] + 0.05, pose[1]), (pose[0], pose[1] - 0.05)],
                          pose[2], 1.5)
            problem = Problem(MECH, tri, options=StrategyOptions(initial_delta=float(d_pos)))
            try:
                if plannable:
                    for name in ('single', 'discrete'):
                        get_strategy(name).plan(problem)
            except (StrategyError, ValueError):
                continue
            return pose, d_pos, d_neg, problem
    raise AssertionError('no pose found')


def test_a_reconfiguration_that_would_cross_a_singularity_is_refused():
    pose, d_pos, d_neg, problem = singular_delta_pose()
    with pytest.raises(StrategyError, match='would cross a type-2 singularity'):
        problem.reconfiguration(0, d_pos, d_neg, pose[2], pose[2], initial=False)
    lo, hi = problem.safe_interval(pose, d_pos)
    assert lo <= d_pos <= hi and not lo <= d_neg <= hi


def test_every_plan_keeps_to_the_safe_interval_at_the_start():
    # at a pose where the singularity locus crosses the stroke, both strategies plan (the
    # loop used to skip a strategy that refused, and both did at the first such pose)
    pose, d_pos, d_neg, problem = singular_delta_pose(plannable=True)
    lo, hi = problem.safe_interval(pose, d_pos)
    assert not lo <= d_neg <= hi
    for name in ('single', 'discrete'):
        plan = get_strategy(name).plan(problem)
        assert lo - 1e-9 <= plan.segments[0].delta_start <= hi + 1e-9, name


def _max_gamma(res):
    return float(np.max(res.timeline.gamma))


@pytest.mark.parametrize('tri', [HARD, CENTRAL.with_phi(math.radians(-40.0))],
                         ids=['hard', 'central-40'])
def test_optimal_continuous_invariants(tri):
    act = DeltaActuator()
    single = run(MECH, tri, 'single')
    disc = run(MECH, tri, 'discrete')
    opt = run(MECH, tri, 'continuous_optimal')
    semi = run(MECH, tri, 'semi_continuous_optimal')
    for res in (opt, semi):
        tl = res.timeline
        moving = tl.phase == 'moving'
        for k in np.unique(tl.segment):
            sel = moving & (tl.segment == k)
            assert act.within_limits(tl.t[sel], tl.delta[sel], tol=1e-6)
        assert np.all(np.abs(tl.delta_velocity) <= act.v_max + 1e-9)
    # within the lattice resolution (0.75 mm in delta, 10 ms in time)
    assert _max_gamma(opt) <= _max_gamma(single) * 1.005
    assert _max_gamma(semi) <= _max_gamma(disc) * 1.005
    assert _max_gamma(semi) <= _max_gamma(opt) * 1.005


@pytest.mark.parametrize('name', sorted(STRATEGIES))
def test_metrics_recomputed_from_the_timeline(name):
    res = run(MECH, CENTRAL, name)
    tl = res.timeline
    assert res.max_dxy_mm == pytest.approx(1e3 * tl.dxy.max(), rel=1e-12)
    assert res.max_dphi_deg == pytest.approx(math.degrees(tl.dphi.max()), rel=1e-12)
    assert res.min_abs_det_a == pytest.approx(np.abs(tl.det_a).min(), rel=1e-12)
    recon = tl.phase == 'reconfiguring'
    dt = np.diff(tl.t, append=tl.t[-1] + 1e-3)
    assert res.reconfiguration_time_s == pytest.approx(dt[recon].sum(), abs=2e-3)
    assert res.switches == len([sp for sp in res.plan.segments if sp.reconfiguration
                                and not sp.reconfiguration.initial])
    if name != 'discrete_orientation':
        base = run(MECH, CENTRAL, 'none')
        assert res.eta_dxy_pct == pytest.approx(
            100 * (res.max_dxy_mm / base.max_dxy_mm - 1), rel=1e-9, abs=1e-9)
    # the pose is held during every reconfiguration (position exactly, phi only moves when
    # the orientation variant changes it)
    for k in np.unique(tl.segment[recon]):
        sel = recon & (tl.segment == k)
        assert np.ptp(tl.pose[sel, 0]) == 0 and np.ptp(tl.pose[sel, 1]) == 0
    assert not res.singular


def test_none_is_the_3rrr_and_counts_no_delta_error():
    res = run(MECH, CENTRAL, 'none')
    s = CENTRAL.sample(1e-3)
    plain = MECH.non_redundant()
    assert res.max_dxy_mm == pytest.approx(1e3 * plain.max_pose_error(s.pose)[0].max(),
                                           rel=1e-12)
    assert res.eta_dxy_pct == 0.0 and res.switches == 0


def test_a_singular_3rrr_trajectory_reports_infinity():
    tri = polygon([(0.58063, 0.34713), (0.09131, 0.37301), (0.3634, 0.63037)],
                  math.radians(-40.0), 1.5)
    base = run(MECH, tri, 'none')
    assert base.singular and base.max_dxy_mm == math.inf
    disc = run(MECH, tri, 'discrete')
    assert not disc.singular and math.isfinite(disc.max_dxy_mm)
    assert disc.eta_dxy_pct is None and disc.record()['eta_dxy_pct'] is None


def test_options_are_validated():
    with pytest.raises(ValueError, match='options.det_hard must be a finite number'):
        StrategyOptions(det_hard=-1.0)
    with pytest.raises(ValueError, match='options.samples_per_segment must be an integer'):
        StrategyOptions(samples_per_segment=1)
    with pytest.raises(ValueError, match='options.initial_delta = 0.7 m is outside'):
        Problem(MECH, CENTRAL, options=dataclasses.replace(StrategyOptions(),
                                                           initial_delta=0.7))


def test_verify_plan_refuses_a_heuristic_that_runs_into_a_singularity():
    # the reconstructed t_III at -40 deg: the paper-style tracker crosses a type-2 singularity
    tri = polygon([(0.75407, -0.05353), (0.45599, -0.04936), (0.5664, 0.17321)],
                  math.radians(-40.0), 1.5)
    problem = Problem(MECH, tri)
    tracking = get_strategy('continuous').plan(problem)
    assert run(MECH, tri, 'continuous').singular
    with pytest.raises(StrategyError, match='leaves the feasible region'):
        verify_plan(problem, tracking)
    tl = verify_plan(problem, get_strategy('discrete').plan(problem))
    assert np.all(np.abs(tl.det_a) >= problem.options.det_hard)


@pytest.mark.parametrize('name', ['continuous', 'semi_continuous', 'continuous_optimal',
                                  'semi_continuous_optimal', 'discrete'])
@pytest.mark.parametrize('tri', [HARD, CENTRAL.with_phi(math.radians(40.0))],
                         ids=['hard', 'central+40'])
def test_delta_profiles_respect_the_limits_up_to_every_vertex(name, tri):
    """The full knot profile of each segment (end included) and rest before every move."""
    from rrr_redundancy.strategies.simulation import _check_dynamics
    problem = Problem(MECH, tri)
    plan = get_strategy(name).plan(problem)
    _check_dynamics(problem, plan)
    act = problem.actuator
    for sp in plan.segments:
        assert act.within_limits(sp.knot_t, sp.knot_delta, tol=1e-6)
        if sp.reconfiguration is not None:
            assert sp.knot_velocity[0] == 0.0
    for prev, nxt in zip(plan.segments, plan.segments[1:]):
        if nxt.reconfiguration is not None:
            assert abs(prev.knot_velocity[-1]) < 1e-9
            assert nxt.reconfiguration.delta_from == pytest.approx(prev.knot_delta[-1])


@pytest.mark.parametrize('name', ['continuous', 'semi_continuous', 'continuous_optimal',
                                  'semi_continuous_optimal'])
def test_delta_changes_its_acceleration_only_at_the_lattice_knots(name):
    """
    Delta is piecewise quadratic on the lattice's 10 ms knots, for the trackers too.

    A JTC bridges a new trajectory exactly only within one piece (runtime.sending); a tracker
    that re-decided every 1 ms changed delta's acceleration at almost every sample.
    """
    problem = Problem(MECH, HARD)
    plan = get_strategy(name).plan(problem)
    step = problem.options.lattice_dt
    moving = 0
    for sp in plan.segments:
        if sp.constant:
            continue
        assert np.allclose(np.diff(sp.knot_t), step, rtol=0, atol=1e-12), name
        t = np.arange(int(round(sp.knot_t[-1] / 1e-3)) + 1) * 1e-3
        d, _ = sp.delta_at(t)
        acc = np.diff(d, 2) / 1e-6                        # at t[1:-1]
        inside = np.abs(np.remainder(t[1:-1] / step + 0.5, 1.0) - 0.5) > 1e-6   # not a knot
        moving += int(np.any(acc != 0.0))
        piece = np.floor(t[1:-1] / step + 1e-9).astype(int)
        for k in np.unique(piece[inside]):
            a = acc[inside & (piece == k)]
            assert np.ptp(a) <= 1e-6 * max(1.0, np.abs(a).max()), (name, sp.index, k)
    assert moving, name


def test_a_combined_delta_and_phi_move_follows_the_checked_straight_path():
    from rrr_redundancy.strategies import Reconfiguration
    rec = Reconfiguration(1, (0.5, 0.4), 0.1, 0.4, 0.2, -0.5, 0.0, False, 3.0, 15.0, 3.0, 15.0)
    from rrr_redundancy.strategies.plan import _common_profile
    prof = _common_profile(0.1, 0.4, 0.2, -0.5, 3.0, 15.0, 3.0, 15.0)
    t = np.linspace(0.0, prof.duration, 801)
    d, v, p = rec.at(t)
    sd = (d - 0.1) / 0.3
    sp = (p - 0.2) / -0.7
    np.testing.assert_allclose(sd, sp, atol=1e-12)        # one straight segment in (delta, phi)
    assert d[-1] == pytest.approx(0.4) and p[-1] == pytest.approx(-0.5)
    assert DeltaActuator().within_limits(t, d, tol=1e-6)
    assert DeltaActuator(stroke=(-1, 1)).within_limits(t, p, tol=1e-6)   # 3 rad/s, 15 rad/s^2
    # the faster axis is slowed, the slower one (0.7 rad, trapezoidal) is time-optimal
    assert prof.duration == pytest.approx(0.7 / 3.0 + 3.0 / 15.0)


def test_one_orientation_per_segment_turns_at_the_held_vertices():
    tri = polygon([(0.5, 0.42), (0.7, 0.42), (0.6, 0.25)],
                  [0.0, math.radians(10.0), math.radians(-5.0)], 1.5)
    for name in ('none', 'single', 'discrete'):
        res = run(MECH, tri, name)
        recs = [sp.reconfiguration for sp in res.plan.segments[1:]]
        assert all(r is not None for r in recs)
        assert [round(math.degrees(r.phi_to), 6) for r in recs] == [10.0, -5.0]
        tl = res.timeline
        assert np.max(np.abs(np.diff(tl.pose[:, 2]))) < math.radians(1.0)   # no jump
    with pytest.raises(StrategyError, match='need one orientation'):
        run(MECH, tri, 'continuous_optimal')


def test_bad_strategy_and_trajectory_input_is_refused_with_the_field():
    with pytest.raises(ValueError, match=r"unknown strategy option\(s\) \['foo'\]"):
        run(MECH, CENTRAL, 'single', foo=1)
    with pytest.raises(ValueError, match='actuator.error must be a number'):
        DeltaActuator(error='x')
    with pytest.raises(ValueError, match='options.initial_delta must be a finite number'):
        StrategyOptions(initial_delta='a')
    with pytest.raises(ValueError, match=r'options.phi_bounds must be \(min, max\)'):
        StrategyOptions(phi_bounds=(0, 1, 2))
    with pytest.raises(ValueError, match='options.det_min must be a finite number'):
        StrategyOptions(det_min=True)
    with pytest.raises(ValueError, match='time_quantum must be a positive number'):
        polygon([(0, 0), (1, 0), (0, 1)], 0.0, 1.5, time_quantum=-1)
    with pytest.raises(ValueError, match='time_quantum must be a positive number'):
        polygon([(0, 0), (1, 0), (0, 1)], 0.0, 1.5, time_quantum=math.nan)
    with pytest.raises(ValueError, match='side must be "before" or "after"'):
        CENTRAL.vertex_pose(1, side='befor')


def test_closed_must_be_a_boolean_in_yaml(tmp_path):
    from rrr_redundancy.trajectories import load_trajectories
    p = tmp_path / 't.yaml'
    p.write_text('trajectories:\n  a: {vertices: [[0, 0], [1, 0], [0, 1]], closed: "false"}\n')
    with pytest.raises(ValueError, match="closed must be true or false, got 'false'"):
        load_trajectories(p)


def test_a_move_to_a_stroke_end_never_leaves_the_stroke():
    """d0 + s (d1 - d0) at s = 1 missed d1 by an ulp: a design search failed on it."""
    from rrr_redundancy.actuator import RestToRestMove
    from rrr_redundancy.strategies.plan import between
    lo, hi = -0.35039549166466477, -0.004519549794373551
    s = np.linspace(0.0, 1.0, 1001)
    for a, b in ((hi, lo), (lo, hi), (0.1, 0.1)):
        x = between(a, b, s)
        assert x[0] == a and x[-1] == b and np.all((x >= min(a, b)) & (x <= max(a, b)))
    move = RestToRestMove(hi, lo, 3.0, 15.0)
    pos, _, _ = move.at(np.linspace(0.0, move.duration, 777))
    assert np.all((pos >= lo) & (pos <= hi)) and pos[0] == hi
    mech = Mechanism.paper(prismatic=(PrismaticActuator(1, -0.5439, (lo, hi)),))
    problem = Problem(mech, polygon([(0.39, 0.67), (0.45, 0.30), (0.18, 0.51)], 0.0, 1.5),
                      options=StrategyOptions(initial_delta=hi))
    problem.move_is_safe((0.6, 0.35), 0.0, 0.0, lo, hi)      # raised ValueError before


@pytest.mark.parametrize('name', ['continuous', 'continuous_optimal', 'semi_continuous',
                                  'semi_continuous_optimal'])
def test_a_plan_starts_exactly_at_the_current_delta(name):
    """A start within switch_tol of delta was a jump that verify_plan did not see."""
    traj = polygon([(0.39, 0.67), (0.45, 0.30), (0.18, 0.51)], 0.0, 1.5)
    problem = Problem(Mechanism.paper(working_mode=('right',) * 3), traj)
    free = get_strategy(name).plan(problem)
    current = free.segments[0].delta_start + 8e-5          # within switch_tol (0.1 mm)
    plan = get_strategy(name).plan(problem, 0, current)
    first = plan.segments[0]
    start = first.reconfiguration.delta_from if first.reconfiguration else first.delta_start
    assert start == current
    verify_plan(problem, plan, current)
    with pytest.raises(StrategyError, match='not at the current delta'):
        verify_plan(problem, plan, current + 1e-6)
