"""Tests of the readings of ``discrete_on_demand`` (trigger and target) and their scores."""

import json
import math

import numpy as np
import pytest
from rrr_redundancy.config import config_file
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.strategies import (get_strategy, Problem, run, SingleOptimization,
                                       StrategyOptions)
from rrr_redundancy.study.readings import (best_reading, case_table, paper_differs, READINGS,
                                           readings_table, score_readings)
from rrr_redundancy.trajectories import polygon

RIGHT = ('right',) * 3
MECH = Mechanism.paper(working_mode=RIGHT)
#: near the centre of the workspace; at delta = 0, gamma is 0.611 mm at vertex 0 and rises
#: along segment 0 to 0.663 mm at vertex 1
CENTRAL = polygon([(0.5, 0.42), (0.7, 0.42), (0.6, 0.25)], 0.0, 1.5, name='central')
#: the 3RRR gets close to a type-2 singularity on segment 0 (|det A| 0.03 at vertex 1)
HARD = polygon([(0.58063, 0.34713), (0.09131, 0.37301), (0.3634, 0.63037)], 0.0, 1.5,
               name='hard')
#: the same triangle at -40 deg: the 3RRR crosses a type-2 singularity inside segment 0,
#: its start vertex is comfortable (|det A| 0.50, gamma 0.61 mm)
SINGULAR = polygon([(0.58063, 0.34713), (0.09131, 0.37301), (0.3634, 0.63037)],
                   math.radians(-40.0), 1.5, name='singular')


def on_demand(tri, trigger, target, **overrides):
    return run(MECH, tri, 'discrete_on_demand', on_demand_trigger=trigger,
               on_demand_target=target, **overrides)


def test_the_default_reading_is_the_historical_one():
    o = StrategyOptions()
    assert (o.on_demand_trigger, o.on_demand_target) == READINGS[0] == ('segment', 'segment')
    for tri in (CENTRAL, HARD):
        a = run(MECH, tri, 'discrete_on_demand')
        b = on_demand(tri, 'segment', 'segment')
        assert a.deltas == b.deltas and a.max_dxy_mm == b.max_dxy_mm


@pytest.mark.parametrize('reading', READINGS, ids='/'.join)
def test_no_reconfiguration_when_no_threshold_can_fire(reading):
    # HARD reconfigures with the paper's thresholds, never with these
    assert any(s.reconfiguration is not None for s in on_demand(HARD, *reading).plan.segments)
    for tri in (CENTRAL, HARD):
        res = on_demand(tri, *reading, gamma_max=1.0, det_min=0.0)
        assert res.deltas == [0.0, 0.0, 0.0]
        assert all(s.reconfiguration is None for s in res.plan.segments)


def test_the_triggers_differ_when_only_the_rest_of_the_segment_violates():
    # 0.64 mm: exceeded along segment 0 (up to 0.663 mm) but not at its start (0.611 mm)
    seg = on_demand(CENTRAL, 'segment', 'segment', gamma_max=0.64e-3)
    ver = on_demand(CENTRAL, 'vertex', 'segment', gamma_max=0.64e-3)
    assert seg.plan.segments[0].reconfiguration is not None and seg.deltas[0] != 0.0
    assert ver.plan.segments[0].reconfiguration is None and ver.deltas[0] == 0.0
    # the vertex trigger fires at vertex 1 instead (0.663 mm there)
    assert ver.plan.segments[1].reconfiguration is not None and ver.deltas[1] != 0.0
    # violated at the start vertex itself (0.60 mm < 0.611 mm): both fire there, same target
    seg = on_demand(CENTRAL, 'segment', 'segment', gamma_max=0.60e-3)
    ver = on_demand(CENTRAL, 'vertex', 'segment', gamma_max=0.60e-3)
    assert seg.plan.segments[0].reconfiguration is not None
    assert ver.plan.segments[0].reconfiguration is not None
    assert ver.deltas[0] == seg.deltas[0]


def test_the_det_threshold_triggers_too():
    # |det A| falls to 0.03 along segment 0 of HARD at delta = 0 (0.45 at its start)
    seg = on_demand(HARD, 'segment', 'segment', gamma_max=1.0, det_min=0.1)
    ver = on_demand(HARD, 'vertex', 'segment', gamma_max=1.0, det_min=0.1)
    assert seg.deltas[0] != 0.0 and ver.deltas[0] == 0.0 and ver.deltas[1] != 0.0


def test_the_vertex_trigger_never_holds_an_infeasible_segment():
    # nothing can fire at the start vertex, but the held delta crosses a singularity
    assert run(MECH, SINGULAR, 'none').singular
    for reading in READINGS:
        res = on_demand(SINGULAR, *reading, gamma_max=1.0, det_min=0.0)
        assert not res.singular and math.isfinite(res.max_dxy_mm)
        assert res.plan.segments[0].reconfiguration is not None and res.deltas[0] != 0.0


@pytest.mark.parametrize('trigger', ('segment', 'vertex'))
def test_the_segment_target_is_the_discrete_optimum(trigger):
    disc = run(MECH, HARD, 'discrete')
    res = on_demand(HARD, trigger, 'segment', gamma_max=1e-5)      # fires at every vertex
    np.testing.assert_allclose(res.deltas, disc.deltas, rtol=0, atol=1e-12)


@pytest.mark.parametrize('trigger', ('segment', 'vertex'))
def test_the_rest_target_is_the_single_optimum_over_the_remaining_segments(trigger):
    for tri in (CENTRAL, HARD):
        options = StrategyOptions(gamma_max=1e-5, on_demand_trigger=trigger,
                                  on_demand_target='rest')         # fires at every vertex
        problem = Problem(MECH, tri, options=options)
        plan = get_strategy('discrete_on_demand').plan(problem)
        deltas = [s.delta_start for s in plan.segments]
        assert deltas[0] == run(MECH, tri, 'single').deltas[0]
        for k in (1, 2):
            single = SingleOptimization().plan(problem, start_segment=k,
                                               current_delta=deltas[k - 1])
            assert single.segments[0].delta_start == pytest.approx(deltas[k], abs=1e-12)


def test_bad_reading_values_are_refused_with_the_field():
    with pytest.raises(ValueError, match=r'options.on_demand_trigger must be one of '
                                         r"\['segment', 'vertex'\], got 'middle'"):
        StrategyOptions(on_demand_trigger='middle')
    with pytest.raises(ValueError, match=r'options.on_demand_target must be one of '
                                         r"\['segment', 'rest'\], got None"):
        StrategyOptions(on_demand_target=None)
    with pytest.raises(ValueError, match=r"options.on_demand_target .* got 'all'"):
        run(MECH, CENTRAL, 'discrete_on_demand', on_demand_target='all')


def test_the_paper_pattern_of_column_3():
    differs = {(n, p) for n in ('t_I', 't_II', 't_III') for p in (-40.0, 0.0, 40.0)
               if paper_differs(n, p)}
    assert differs == {('t_II', 0.0), ('t_III', 0.0)}
    # t_II at 0 deg differs by 0.4 points only (dxy -77.7 against -78.1)
    assert not paper_differs('t_II', 0.0, same_tol=0.5)


def test_score_readings_records_and_tables():
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    records = score_readings(mech, config_file('trajectories.yaml'), names=('t_II',),
                             phis_deg=(40.0,), gamma_max=0.8e-3)
    json.dumps(records, allow_nan=False)
    assert [(r['on_demand_trigger'], r['on_demand_target']) for r in records] == list(READINGS)
    for r in records:
        assert r['gamma_max'] == 0.8e-3 and r['det_min'] == 0.01
        assert r['cases_compared'] == 1 and r['missing'] == 0
        case = r['cases'][0]
        assert case['paper_dxy'] == -5.9 and case['paper_differs'] is False
        assert r['mean_abs_diff_col3'] == pytest.approx(
            (abs(case['dxy'] + 5.9) + abs(case['dphi'] + 13.4)) / 2)
    assert best_reading(records) in records
    assert len(readings_table(records).splitlines()) == 2 + len(READINGS)
    assert len(case_table(records).splitlines()) == 2 + 2


def test_best_reading_ranks_and_breaks_ties_by_the_reading_order():
    def rec(reading, missing=0, matches=5, mean=3.0, switches=4):
        return {'on_demand_trigger': reading[0], 'on_demand_target': reading[1],
                'missing': missing, 'pattern_matches': matches, 'mean_abs_diff_col3': mean,
                'switches': switches}
    a, b, c, d = READINGS
    assert best_reading([rec(a, missing=1, matches=9), rec(b)])['on_demand_target'] == 'rest'
    assert best_reading([rec(a, matches=5), rec(c, matches=6)]) == rec(c, matches=6)
    assert best_reading([rec(a, mean=4.0), rec(d, mean=3.9)]) == rec(d, mean=3.9)
    assert best_reading([rec(a, switches=5), rec(b, switches=4)]) == rec(b, switches=4)
    assert best_reading([rec(d), rec(b), rec(a)]) == rec(a)
    with pytest.raises(ValueError, match='records is empty'):
        best_reading([])
