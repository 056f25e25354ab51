"""The semi-continuous strategies as Section III-A.5 defines them."""

import math

import numpy as np
import pytest
from rrr_redundancy.config import config_file
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.strategies import get_strategy, Problem, run, verify_plan
from rrr_redundancy.trajectories import load_trajectories

MECH = Mechanism.from_yaml(config_file('mechanism.yaml'))
TRAJ = load_trajectories(config_file('trajectories.yaml'))
CASES = [('t_I', 0.0), ('t_II', 0.0), ('t_II', -40.0), ('t_III', 40.0), ('t_III', -40.0)]


def discrete_target(problem, k, delta_before):
    """Return the strategy-2 optimum of segment k, from the delta the robot has at vertex k."""
    lo, hi = problem.safe_interval(problem.trajectory.vertex_pose(k), delta_before)
    return problem.optimize_segment(k, lo, hi).delta


@pytest.mark.parametrize('name', ['semi_continuous', 'semi_continuous_optimal'])
@pytest.mark.parametrize('traj,phi', CASES)
def test_every_vertex_reconfigures_to_the_discrete_segment_optimum(name, traj, phi):
    problem = Problem(MECH, TRAJ[traj].with_phi(math.radians(phi)))
    plan = get_strategy(name).plan(problem)
    before = problem.options.initial_delta
    for sp in plan.segments:
        want = discrete_target(problem, sp.index, before)
        if abs(want - before) <= problem.options.switch_tol:
            assert sp.reconfiguration is None and sp.delta_start == before
        else:
            rec = sp.reconfiguration
            assert rec is not None and rec.vertex == sp.index
            assert rec.delta_from == pytest.approx(before, abs=1e-9)
            assert rec.delta_to == want and sp.delta_start == want
        # the pose is held during the move and delta is at rest at both of its ends
        assert sp.knot_velocity[0] == pytest.approx(0.0, abs=1e-9)
        assert sp.knot_velocity[-1] == pytest.approx(0.0, abs=1e-9)
        before = float(sp.knot_delta[-1])


@pytest.mark.parametrize('traj,phi', CASES)
def test_semi_continuous_optimal_is_safe_and_no_worse_than_discrete(traj, phi):
    """From the same starts the optimal motion can only lower the maximum of gamma."""
    problem = Problem(MECH, TRAJ[traj].with_phi(math.radians(phi)))
    plan = get_strategy('semi_continuous_optimal').plan(problem)
    verify_plan(problem, plan)
    semi = run(MECH, problem.trajectory, 'semi_continuous_optimal')
    disc = run(MECH, problem.trajectory, 'discrete')
    assert semi.max_gamma_mm <= disc.max_gamma_mm * (1 + 1e-6)


def test_semi_continuous_starts_each_segment_where_discrete_does_not_where_tracking_is():
    """t_II at 0 deg: the vertex targets are discrete's deltas, not the pointwise optimum."""
    traj = TRAJ['t_II'].with_phi(0.0)
    semi = run(MECH, traj, 'semi_continuous')
    disc = run(MECH, traj, 'discrete')
    cont = run(MECH, traj, 'continuous')
    assert semi.plan.segments[0].delta_start == pytest.approx(disc.deltas[0], abs=1e-12)
    assert abs(cont.plan.segments[0].delta_start - disc.deltas[0]) > 1e-3
    assert semi.switches >= 1 and semi.eta_dxy_pct < -70.0


def test_the_segment_motion_starts_exactly_at_its_fixed_start():
    problem = Problem(MECH, TRAJ['t_I'].with_phi(0.0))
    lat = problem.lattice(0)
    start = 0.123456789
    g_star, delta, velocity = lat.solve_segment(problem, 1, start)
    k0, k1 = lat.k_vertex[1], lat.k_vertex[2]
    assert delta.shape == velocity.shape == (k1 - k0 + 1,)
    assert delta[0] == start and velocity[0] == 0.0 and velocity[-1] == 0.0
    # every step a motion within the limits: |a| <= a_max over each lattice step
    acc = np.diff(velocity) / lat.dt
    assert np.all(np.abs(acc) <= problem.actuator.a_max * (1 + 1e-9))
    assert np.all(np.abs(velocity) <= problem.actuator.v_max * (1 + 1e-9))
    gamma = problem.feasible_gamma(lat.pose[k0:k1 + 1], delta)
    assert float(np.max(gamma)) == pytest.approx(g_star, rel=1e-12)


def test_the_tracker_stays_in_the_stroke_when_it_stops_at_a_vertex_at_its_end():
    """
    A member of t_I's fitted family, -40 deg: delta reaches -0.5 m just before vertex 1.

    The forced stop at the vertex braked more gently than a_max over its last step, which the
    stopping-distance rule did not count: delta ended 0.8 um beyond the stroke and the plan
    failed with a ValueError.
    """
    from rrr_redundancy.trajectories import polygon
    traj = polygon([[0.59836, 0.28182], [0.18013, 0.51246], [0.39498, 0.66742]],
                   math.radians(-40.0), 1.5, name='t_I member')
    for name in ('continuous', 'semi_continuous'):
        plan = get_strategy(name).plan(Problem(MECH, traj))
        lo, hi = MECH.prismatic[0].stroke
        for sp in plan.segments:
            assert lo <= sp.knot_delta.min() and sp.knot_delta.max() <= hi
    assert min(sp.knot_delta.min() for sp in plan.segments) < -0.499
