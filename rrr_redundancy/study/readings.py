"""
The readings of the paper's strategy 3, "discrete optimization in case of necessity", scored.

Section III-A.3 and IV of Kotlarski et al. (ICRA 2010) leave two things open, which
:class:`~rrr_redundancy.strategies.StrategyOptions` exposes as ``on_demand_trigger`` (the
thresholds checked over the whole upcoming ``"segment"`` or at its start ``"vertex"`` only) and
``on_demand_target`` (reconfigure to the upcoming ``"segment"``'s optimum or to the one delta
optimal over the ``"rest"`` of the trajectory). :func:`score_readings` runs the four
combinations on the nine (trajectory, phi) cases of Table II and scores each against the
paper's columns 2 (``discrete``) and 3 (``discrete_on_demand``); :func:`best_reading` picks
one, :func:`readings_table` prints them.

Print the tables with ``rrr-study readings [--det-min D] [--gamma-max-mm G]``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Iterable, List, Optional, Sequence, Tuple

import numpy as np

from .paper import PAPER_STRATEGIES, PAPER_TABLE, PHIS_DEG, TRAJECTORIES
from .table import finite_or_none
from ..strategies import Problem, run_problem, StrategyError, StrategyOptions
from ..trajectories import load_trajectories

__all__ = ['READINGS', 'best_reading', 'case_table', 'paper_differs', 'readings_table',
           'score_readings']

#: the readings (on_demand_trigger, on_demand_target); the first is the historical one
READINGS: Tuple[Tuple[str, str], ...] = (('segment', 'segment'), ('segment', 'rest'),
                                         ('vertex', 'segment'), ('vertex', 'rest'))
#: Table II's columns of the strategies compared here
_COL2 = PAPER_STRATEGIES.index('discrete')
_COL3 = PAPER_STRATEGIES.index('discrete_on_demand')


def _cells(res, baseline_singular):
    """Return the (dxy, dphi) cells of a run as Table II prints them (eta %, or mm / deg)."""
    if res is None or res.singular:
        return (None, None)
    if baseline_singular:
        return (finite_or_none(res.max_dxy_mm), finite_or_none(res.max_dphi_deg))
    return (finite_or_none(res.eta_dxy_pct), finite_or_none(res.eta_dphi_pct))


def _cell_difference(a, b, absolute):
    """Return |a - b| in points: eta points, or percent of ``b`` for absolute cells."""
    if absolute:
        return 100.0 * abs(a - b) / abs(b)
    return abs(a - b)


def paper_differs(name: str, phi: float, same_tol: float = 0.05) -> bool:
    """
    Return True if the paper's column 3 differs from its column 2 for (name, phi deg).

    A cell differs if the two printed values are more than ``same_tol`` points apart (eta
    points; for the absolute cells of t_II at -40 deg, percent of the column 2 value).
    """
    base, etas = PAPER_TABLE[(name, float(phi))]
    absolute = math.isinf(base[0])
    return any(_cell_difference(etas[_COL3][i], etas[_COL2][i], absolute) > same_tol
               for i in range(2))


def _run(mech, traj, options, strategy, baseline):
    try:
        return run_problem(Problem(mech, traj, options=options), strategy, baseline), None
    except StrategyError as exc:
        return None, str(exc)


def score_readings(mech, trajectories_path, names: Sequence[str] = TRAJECTORIES,
                   phis_deg: Iterable[float] = PHIS_DEG,
                   readings: Sequence[Tuple[str, str]] = READINGS,
                   det_min: Optional[float] = None, gamma_max: Optional[float] = None,
                   options: Optional[StrategyOptions] = None,
                   same_tol: float = 0.05) -> List[dict]:
    """
    Run each reading of ``discrete_on_demand`` on every (trajectory, phi) and score it.

    Parameters
    ----------
    mech : Mechanism
        The mechanism of the study (``Mechanism.from_yaml(config_file('mechanism.yaml'))``).
    trajectories_path : path
        ``config/trajectories.yaml`` (t_I, t_II, t_III).
    names, phis_deg : sequences
        The trajectories and orientations (deg); Table II's nine cases by default.
    readings : sequence of (trigger, target)
        Values of ``on_demand_trigger`` and ``on_demand_target``; :data:`READINGS` by default.
    det_min, gamma_max : float, optional
        The thresholds lambda_1,min on |det A| and lambda_2,max on gamma (m; the paper's 0.75
        mm is 0.75e-3), passed to every run; ``options``' values (0.01, 0.75e-3) if None.
    options : StrategyOptions, optional
        Base settings for every run (the readings and thresholds replace their fields).
    same_tol : float
        Two cells closer than this (points) count as equal in the pattern score (c).

    Returns
    -------
    list of dict
        One JSON-able record per reading, in ``readings`` order, with the score:

        * ``mean_abs_diff_col3``: (a) the mean |eta ours - eta paper| in points against
          Table II's column 3 over the cells where the 3RRR is finite in the paper (16 cells
          on the nine cases: t_II at -40 deg, absolute in the paper, is left out);
          ``max_abs_diff_col3`` its maximum;
        * ``mean_abs_diff_col2``: (b) the same against column 2 (``discrete``);
        * ``pattern_matches``: (c) the number of cases (of ``cases``) where "column 3 differs
          from column 2" holds for us exactly when it holds in the paper; ours is our
          reading's run against our ``discrete`` run, the paper's :func:`paper_differs`, both
          with ``same_tol`` (the paper's pattern: t_II and t_III at 0 deg);
        * ``switches``: the reconfigurations over all cases, the initial one excluded;
        * ``missing``: cells of (a) not available (the run refused or singular);
        * ``cases``: per case the cells (eta %, or mm / deg for t_II at -40 deg), the
          paper's, our ``discrete`` cells, the deltas per segment (m), switches, whether the
          reading differs from ``discrete`` and whether the paper's column does, and the
          reason of a refusal.

    """
    options = options or StrategyOptions()
    thresholds = {k: v for k, v in (('det_min', det_min), ('gamma_max', gamma_max))
                  if v is not None}
    options = dataclasses.replace(options, **thresholds)
    base_traj = load_trajectories(trajectories_path, names=list(names))
    cases = []
    for name in names:
        for phi in phis_deg:
            traj = base_traj[name].with_phi(math.radians(phi))
            none, _ = _run(mech, traj, options, 'none', None)
            baseline = None if none is None else (none.max_dxy_mm, none.max_dphi_deg)
            disc, _ = _run(mech, traj, options, 'discrete', baseline)
            runs = {}
            for trig, target in readings:
                opts = dataclasses.replace(options, on_demand_trigger=trig,
                                           on_demand_target=target)
                runs[(trig, target)] = _run(mech, traj, opts, 'discrete_on_demand', baseline)
            cases.append((name, float(phi), none, disc, runs))
    return [_score(reading, cases, same_tol, options) for reading in readings]


def _score(reading, cases, same_tol, options):
    out_cases, d3, d2, matches, switches, missing = [], [], [], 0, 0, 0
    for name, phi, none, disc, runs in cases:
        res, refused = runs[reading]
        paper = PAPER_TABLE.get((name, phi))
        base_singular = none is None or none.singular
        ours = _cells(res, base_singular)
        ours2 = _cells(disc, base_singular)
        case = {'trajectory': name, 'phi_deg': phi,
                'dxy': ours[0], 'dphi': ours[1], 'absolute': base_singular,
                'discrete_dxy': ours2[0], 'discrete_dphi': ours2[1],
                'deltas': None if res is None else [float(d) for d in res.deltas],
                'switches': None if res is None else int(res.switches),
                'refused': refused}
        if res is not None:
            switches += res.switches
        if None not in ours and None not in ours2:
            case['differs'] = any(_cell_difference(a, b, base_singular) > same_tol
                                  for a, b in zip(ours, ours2))
        else:
            case['differs'] = None
        if paper is not None:
            p_abs = math.isinf(paper[0][0])
            case['paper_dxy'], case['paper_dphi'] = paper[1][_COL3]
            case['paper_discrete_dxy'], case['paper_discrete_dphi'] = paper[1][_COL2]
            case['paper_differs'] = paper_differs(name, phi, same_tol)
            if case['differs'] is not None and case['differs'] == case['paper_differs']:
                matches += 1
            if not p_abs:
                for i, cell in enumerate(ours):
                    if cell is None or base_singular:
                        missing += 1
                        continue
                    d3.append(abs(cell - paper[1][_COL3][i]))
                    d2.append(abs(cell - paper[1][_COL2][i]))
        out_cases.append(case)
    return {
        'on_demand_trigger': reading[0], 'on_demand_target': reading[1],
        'det_min': options.det_min, 'gamma_max': options.gamma_max, 'same_tol': same_tol,
        'mean_abs_diff_col3': finite_or_none(np.mean(d3)) if d3 else None,
        'max_abs_diff_col3': finite_or_none(np.max(d3)) if d3 else None,
        'mean_abs_diff_col2': finite_or_none(np.mean(d2)) if d2 else None,
        'pattern_matches': matches, 'cases_compared': len(out_cases),
        'switches': switches, 'missing': missing, 'cases': out_cases,
    }


def _rank(record):
    mean3 = record['mean_abs_diff_col3']
    reading = (record['on_demand_trigger'], record['on_demand_target'])
    order = READINGS.index(reading) if reading in READINGS else len(READINGS)
    return (record['missing'], -record['pattern_matches'],
            math.inf if mean3 is None else round(mean3, 6), record['switches'], order)


def best_reading(records: Sequence[dict]) -> dict:
    """
    Return the record of the best reading.

    Ranked by, in order: the fewest ``missing`` cells (a reading that refuses or runs into a
    singularity where the paper has a value loses), the most ``pattern_matches`` (c), the
    smallest ``mean_abs_diff_col3`` (a), the fewest ``switches`` (what the strategy is for);
    a tie after all four goes to the earlier of :data:`READINGS` (the historical reading
    ('segment', 'segment') first). Column 2's score (b) is reported, not ranked: it says how
    far a reading merely copies ``discrete``.
    """
    if not records:
        raise ValueError('records is empty: no reading to choose from')
    return min(records, key=_rank)


def _fmt(v, digits=1):
    return 'n/a' if v is None else f'{v:.{digits}f}'


def readings_table(records: Sequence[dict]) -> str:
    """Return the scores of the readings as Markdown (points; best marked)."""
    best = best_reading(records)
    lines = ['| trigger | target | (a) mean abs diff col 3 [points] | max [points] | '
             '(b) mean abs diff col 2 [points] | (c) pattern matches | switches | missing | '
             'best |', '|---|---|---:|---:|---:|---:|---:|---:|---|']
    for r in records:
        lines.append(f"| {r['on_demand_trigger']} | {r['on_demand_target']} | "
                     f"{_fmt(r['mean_abs_diff_col3'])} | {_fmt(r['max_abs_diff_col3'])} | "
                     f"{_fmt(r['mean_abs_diff_col2'])} | {r['pattern_matches']} / "
                     f"{r['cases_compared']} | {r['switches']} | {r['missing']} | "
                     f"{'yes' if r is best else ''} |")
    return '\n'.join(lines)


def case_table(records: Sequence[dict]) -> str:
    """Return column 3 per case, paper / ours for each reading (eta %, absolute in brackets)."""
    def cell(v, absolute):
        if v is None:
            return 'n/a'
        return f'({v:.2f})' if absolute else f'{v:+.1f}'
    head = ['trajectory', 'phi', 'value', 'paper col 2', 'paper col 3', 'ours discrete'] + [
        f"{r['on_demand_trigger']}/{r['on_demand_target']}" for r in records]
    lines = ['| ' + ' | '.join(head) + ' |', '|---|---:|---|' + '---:|' * (len(head) - 3)]
    for i, case in enumerate(records[0]['cases']):
        paper = PAPER_TABLE.get((case['trajectory'], case['phi_deg']))
        p_abs = paper is not None and math.isinf(paper[0][0])
        for key in ('dxy', 'dphi'):
            row = [case['trajectory'], f"{case['phi_deg']:+.0f}", key,
                   cell(case.get(f'paper_discrete_{key}'), p_abs),
                   cell(case.get(f'paper_{key}'), p_abs),
                   cell(case[f'discrete_{key}'], case['absolute'])]
            for r in records:
                c = r['cases'][i]
                row.append('refused' if c['refused'] else cell(c[key], c['absolute']))
            lines.append('| ' + ' | '.join(row) + ' |')
    return '\n'.join(lines)
