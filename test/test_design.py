"""The design optimization of the redundant actuator (rrr_redundancy.design, rrr-design)."""

import json
import math

import numpy as np
import pytest
from rrr_redundancy.config import config_file
from rrr_redundancy.design import (CoverageCriterion, default_region, Design, LocalMap,
                                   PAPER_DESIGN, pareto_front, search, TaskCriterion)
from rrr_redundancy.design.cli import main, paper_tasks
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.strategies import Problem, StrategyOptions
from rrr_redundancy.strategies.constant import _rest_optimum

BASE = Mechanism.from_yaml(config_file('mechanism.yaml'))
TASKS = paper_tasks()


def strategy_single(design):
    """Return the largest over the tasks of SingleOptimization's own optimum (mm)."""
    mech = design.mechanism(BASE)
    worst = 0.0
    for task in TASKS:
        pb = Problem(mech, task, options=StrategyOptions(initial_delta=design.initial_delta))
        lo, hi = pb.safe_interval(task.vertex_pose(0), design.initial_delta)
        worst = max(worst, _rest_optimum(pb, 0, lo, hi).gamma * 1e3)
    return worst


@pytest.mark.parametrize('design', [PAPER_DESIGN, Design(0.9119, (-0.3798, 0.2306)),
                                    Design(-0.4, (-0.2, 0.45)), Design(0.2, (-0.1, 0.1))])
def test_the_fast_single_criterion_is_the_strategy_s_own_optimum(design):
    fast = TaskCriterion(BASE, TASKS, 'single', clearance=0.0)(design)
    assert fast == pytest.approx(strategy_single(design), rel=1e-4)


def test_the_paper_design_scores_its_table_ii_runs():
    """Under discrete, the criterion is the largest gamma of the study's nine runs."""
    from rrr_redundancy.strategies import run_problem
    value = TaskCriterion(BASE, TASKS, 'discrete')(PAPER_DESIGN)
    runs = [run_problem(Problem(BASE, t), 'discrete').max_gamma_mm for t in TASKS]
    assert value == pytest.approx(max(runs), rel=1e-12)
    assert 3.0 < value < 3.3        # t_III at -40 deg dominates (docs/study.md)


def test_bad_designs_are_refused_by_name():
    with pytest.raises(ValueError, match='design.stroke must be a finite interval of positive '
                                         r'length .* got \(0.2, 0.2\)'):
        Design(0.0, (0.2, 0.2))
    with pytest.raises(ValueError, match=r'design.chains must be .* got \(1, 4\)'):
        Design(0.0, (-0.1, 0.1), (1, 4))
    with pytest.raises(ValueError, match='design.alpha must be a finite number'):
        Design(math.nan, (-0.1, 0.1))
    far = Design(0.0, (4.0, 5.0))           # the rail starts 4 m off: nothing to reach
    criterion = TaskCriterion(BASE, TASKS, 'single')
    with pytest.raises(ValueError, match='the rail of chain 1 cannot reach the platform'):
        criterion.check(far)
    assert criterion(far) == math.inf       # a search passes over it
    with pytest.raises(ValueError, match='the strategies plan one rail'):
        criterion(Design(0.0, (-0.1, 0.1), (1, 2)))


def test_coverage_counts_what_a_brute_force_check_counts():
    cov = CoverageCriterion(BASE, default_region(TASKS), step=0.05, n_phi=3, clearance=0.0)
    design = Design(0.3, (-0.3, 0.2), (1, 3))
    covered = cov.covered(design)
    mech = design.mechanism(BASE)
    grid = np.linspace(-0.3, 0.2, 11)
    for n in np.random.default_rng(0).choice(len(cov.poses), 12, replace=False):
        ok = False
        for a in grid:
            for b in grid:
                ev = mech.evaluate(tuple(cov.poses[n]), (a, b))
                ok |= bool(ev.reachable and cov.sign * ev.det_a >= 0.01 and ev.gamma <= 1e-3)
        assert ok == covered[n]
    assert cov(design) == pytest.approx(1.0 - covered.mean())


def test_search_is_seeded_and_its_front_is_non_dominated():
    criterion = TaskCriterion(BASE, TASKS, 'single')
    with LocalMap(1) as m:
        a = search(criterion, m, budget=120, seed=3, caps=(0.2, 1.2))
    with LocalMap(2) as m:
        b = search(criterion, m, budget=120, seed=3, caps=(0.2, 1.2))
    assert a.evaluated == b.evaluated >= 120
    assert a.archive == b.archive and a.pareto == b.pareto and a.best == b.best
    # the fast single path: the front is re-scored by the full runs (within 1e-4 of it)
    assert a.best[1] <= a.paper[1] and a.best == min(a.pareto, key=lambda p: p[1])
    assert a.best[1] == pytest.approx(min(v for _, v in a.archive), rel=1e-4)
    front = a.pareto
    assert front == pareto_front(front) and front
    finite = [(d, v) for d, v in a.archive if math.isfinite(v)]
    for f, fv in front:                  # no design is shorter or as short and better
        assert not any(d.length <= f.length and v < fv * (1 - 1e-4) for d, v in finite)
    lengths = [f.length for f, _ in front]
    assert lengths == sorted(lengths) and [v for _, v in front] == sorted(
        (v for _, v in front), reverse=True)


class Nothing:
    """A criterion no design meets."""

    name = 'impossible'

    def __call__(self, design):
        return math.inf


def test_a_criterion_no_design_meets_says_so():
    with LocalMap(1) as m:
        res = search(Nothing(), m, budget=60, seed=0, caps=(1.2,))
    assert res.evaluated >= 60 and not res.feasible
    assert f'no design of the {res.evaluated} evaluated meets' in res.message
    rec = res.record()
    assert rec['best']['criterion'] is None and rec['pareto'] == []


def test_rrr_design_writes_the_json_and_figures(tmp_path, capsys):
    assert main(['--out', str(tmp_path), '--budget', '60', '--seed', '1', '--workers', '1',
                 '--strategy', 'single', '--caps', '1.2']) == 0
    rec = json.loads((tmp_path / 'design.json').read_text())
    assert rec['evaluated'] >= 60 and rec['criterion'] == 'tasks_max_gamma_mm'
    assert rec['paper_design'] == {'alpha_deg': 0.0, 'stroke': [-0.5, 0.5], 'chains': [1],
                                   'length_m': 1.0, 'criterion': rec['paper_design'][
                                       'criterion']}
    assert set(rec['best']) == {'alpha_deg', 'stroke', 'chains', 'length_m', 'criterion'}
    assert rec['best_by_chains'] == [rec['best']]
    assert rec['pareto'] and rec['best']['criterion'] <= rec['paper_design']['criterion']
    assert (tmp_path / 'design_front.png').stat().st_size > 1000
    assert (tmp_path / 'design_coverage.png').stat().st_size > 1000
    assert 'best (' in capsys.readouterr().out
    assert main(['--out', str(tmp_path), '--chains', '12']) == 2
    assert 'plans one rail' in capsys.readouterr().err


def test_a_dask_cluster_gives_the_local_result():
    """The same seed gives the same result on 2 Dask workers as in this process."""
    distributed = pytest.importorskip('distributed')
    from rrr_redundancy.design import DaskMap
    criterion = TaskCriterion(BASE, TASKS, 'single')
    with LocalMap(1) as m:
        local = search(criterion, m, budget=60, seed=5, caps=(0.7,))
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host='127.0.0.1', dashboard_address=None)
    try:
        with DaskMap(cluster.scheduler_address) as m:
            remote = search(criterion, m, budget=60, seed=5, caps=(0.7,))
    finally:
        cluster.close()
    assert remote.archive == local.archive and remote.best == local.best
    assert remote.pareto == local.pareto and remote.evaluated == local.evaluated


def test_a_rail_that_crosses_the_platform_s_way_is_infeasible():
    from rrr_redundancy.design.criteria import swept_region
    from rrr_redundancy.design.space import rail_clearance
    region = swept_region(BASE, np.vstack([t.sample(0.01).pose for t in TASKS]))
    assert region.shape[1] == 2 and len(region) >= 3
    assert rail_clearance(PAPER_DESIGN, BASE, region) > 0.1       # 1.04 m against ~0.89 m
    # the best design of the first search, against the hull of E only: 5.5 cm clear of E's
    # path, 0.2 mm from a platform joint
    through = Design(math.radians(47.1), (-0.648, 0.454))
    assert rail_clearance(through, BASE, default_region(TASKS)) > 0.05
    assert rail_clearance(through, BASE, region) < 0.01
    criterion = TaskCriterion(BASE, TASKS, 'single')
    assert criterion(through) == math.inf and math.isfinite(criterion(PAPER_DESIGN))
    loose = TaskCriterion(BASE, TASKS, 'single', clearance=0.0)
    assert loose(through) != criterion(through)
    with pytest.raises(ValueError, match='clearance must be a number >= 0'):
        TaskCriterion(BASE, TASKS, 'single', clearance=-1.0)
