"""
The study's runs and tables: every strategy on every trajectory, beside the paper's Table II.

:func:`run_study` runs t_I, t_II, t_III at phi in {-40, 0, 40} deg with the 3RRR baseline, the
five strategies of the paper, the optimal continuous variants and the orientation variant;
the functions below turn its JSON records into the Markdown tables of the report, and
:func:`write_outputs` writes ``table.json``, ``table.csv`` and ``table.md``. Values in mm and
degrees, as in the paper.
"""

from __future__ import annotations

import csv
import json
import math
import pathlib
from typing import Optional

import numpy as np

from .paper import PAPER_STRATEGIES, PAPER_TABLE, PHIS_DEG, TRAJECTORIES
from ..mechanism import Mechanism
from ..strategies import Problem, run_problem, StrategyError, StrategyOptions
from ..trajectories import load_trajectories

__all__ = ['JSON_KEYS', 'STUDY_STRATEGIES', 'eta_differences', 'finite_or_none', 'json_ready',
           'markdown_table',
           'paper_comparison_table', 'run_study', 'write_outputs']

#: the columns of the study: the 3RRR baseline, the paper's five, the optimal variants
STUDY_STRATEGIES = ('none',) + PAPER_STRATEGIES + ('continuous_optimal',
                                                   'semi_continuous_optimal')
JSON_KEYS = ('trajectory', 'phi_deg', 'strategy', 'max_dxy_mm', 'max_dphi_deg', 'eta_dxy_pct',
             'eta_dphi_pct', 'switches', 'reconfiguration_time_s', 'min_abs_det_a', 'singular',
             'deltas')


def run_study(mech: Mechanism, trajectories_path, strategies=STUDY_STRATEGIES,
              names=TRAJECTORIES, phis_deg=PHIS_DEG, options: Optional[StrategyOptions] = None,
              orientation=True, progress=None):
    """
    Run every strategy on every trajectory and orientation.

    Returns ``(records, results)``: the JSON records (a list of dicts, see ``JSON_KEYS``) and
    the full :class:`RunResult` objects keyed by (trajectory, phi_deg or None, strategy).
    ``progress`` (a :class:`~rrr_redundancy.study.cli.Progress`) is told of every run.
    """
    options = options or StrategyOptions()
    base_traj = load_trajectories(trajectories_path, names=list(names))
    records, results = [], {}
    for name in names:
        for phi in phis_deg:
            traj = base_traj[name].with_phi(math.radians(phi))
            problem = Problem(mech, traj, options=options)
            baseline = None
            for strat in strategies:
                if progress:
                    progress.step(f'{name} {phi:+.0f} deg {strat}')
                res = _run_one(problem, strat, baseline, records)
                if res is not None:
                    results[(name, phi, strat)] = res
                    if strat == 'none':
                        baseline = (res.max_dxy_mm, res.max_dphi_deg)
        if orientation:
            if progress:
                progress.step(f'{name} discrete_orientation')
            traj = base_traj[name].with_phi(0.0)
            problem = Problem(mech, traj, options=options)
            base = results.get((name, 0.0, 'none'))
            res = _run_one(problem, 'discrete_orientation',
                           None if base is None else (base.max_dxy_mm, base.max_dphi_deg),
                           records)
            if res is not None:
                results[(name, None, 'discrete_orientation')] = res
    return records, results


def _run_one(problem, strategy, baseline, records):
    try:
        res = run_problem(problem, strategy, baseline)
    except StrategyError as exc:
        phi = float(np.degrees(problem.trajectory.phi[0]))
        records.append({'trajectory': problem.trajectory.name, 'phi_deg': phi,
                        'strategy': strategy, 'max_dxy_mm': None, 'max_dphi_deg': None,
                        'eta_dxy_pct': None, 'eta_dphi_pct': None, 'switches': None,
                        'reconfiguration_time_s': None, 'min_abs_det_a': None,
                        'singular': None, 'deltas': None, 'refused': str(exc)})
        return None
    records.append(res.record())
    return res


# ------------------------------------------------------------------------------ tables

def fmt(v, digits=2, signed=False):
    """Return a table cell: 'n/a' for None, 'inf', else ``digits`` decimals (``signed``: +/-)."""
    if v is None:
        return 'n/a'
    if isinstance(v, float) and math.isinf(v):
        return 'inf'
    return f'{v:+.{digits}f}' if signed else f'{v:.{digits}f}'


def _lookup(records):
    return {(r['trajectory'], r['phi_deg'], r['strategy']): r for r in records}


def markdown_table(records, strategies=STUDY_STRATEGIES, paper=True) -> str:
    """Return the Table II analogue (eta in %, absolute in parentheses where the 3RRR is inf)."""
    rec = _lookup(records)
    others = [s for s in strategies if s != 'none']
    head = ['trajectory', 'phi [deg]', 'value', '3RRR [mm/deg]'] + others
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * 3 + '---:|' * (1 + len(others))]
    names = sorted({r['trajectory'] for r in records}, key=lambda n: (len(n), n))
    for name in names:
        for phi in PHIS_DEG:
            base = rec.get((name, phi, 'none'))
            if base is None:
                continue
            for key, label in (('dxy', 'dxy_m'), ('dphi', 'dphi_m')):
                absolute = base['max_dxy_mm'] if key == 'dxy' else base['max_dphi_deg']
                cells = [name, f'{phi:+.0f}', label, fmt(absolute)]
                for s in others:
                    r = rec.get((name, phi, s))
                    if r is None or r.get('refused'):
                        cells.append('refused')
                    elif r[f'eta_{key}_pct'] is None:
                        v = r['max_dxy_mm'] if key == 'dxy' else r['max_dphi_deg']
                        cells.append(f'({fmt(v)})')
                    else:
                        cells.append(fmt(r[f'eta_{key}_pct'], 1, signed=True))
                lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def paper_comparison_table(records) -> str:
    """Return ours beside the paper's Table II, cell by cell (strategies 1 to 5)."""
    rec = _lookup(records)
    head = ['trajectory', 'phi', 'value', '3RRR paper', '3RRR ours', 'resid. %'] + [
        f'{i + 1} paper / ours' for i in range(5)]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * 3 + '---:|' * (len(head) - 3)]
    for (name, phi), (base_p, etas) in PAPER_TABLE.items():
        base = rec.get((name, phi, 'none'))
        if base is None:
            continue
        for idx, (label, key) in enumerate((('dxy_m', 'dxy'), ('dphi_m', 'dphi'))):
            ours_b = base['max_dxy_mm'] if key == 'dxy' else base['max_dphi_deg']
            resid = 'n/a' if math.isinf(base_p[idx]) or ours_b is None or math.isinf(ours_b) \
                else f'{100 * (ours_b / base_p[idx] - 1):+.1f}'
            cells = [name, f'{phi:+.0f}', label, fmt(base_p[idx]), fmt(ours_b), resid]
            for s, pv in zip(PAPER_STRATEGIES, etas):
                r = rec.get((name, phi, s))
                if r is None or r.get('refused'):
                    ours = 'refused'
                elif r[f'eta_{key}_pct'] is None:
                    ours = f'({fmt(r["max_dxy_mm"] if key == "dxy" else r["max_dphi_deg"])})'
                else:
                    ours = fmt(r[f'eta_{key}_pct'], 1, signed=True)
                paper_v = f'({fmt(pv[idx])})' if math.isinf(base_p[idx]) else \
                    fmt(pv[idx], 1, signed=True)
                cells.append(f'{paper_v} / {ours}')
            lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def eta_differences(records):
    """
    Return per paper strategy column the mean and max |eta ours - eta paper| (points).

    Over the 16 finite cells (t_II at -40 deg, where the paper gives absolute values, is
    compared separately in the tables). A refused or singular run counts as missing.
    """
    rec = _lookup(records)
    out = {}
    for n, s in enumerate(PAPER_STRATEGIES):
        diffs, missing = [], 0
        for (name, phi), (base_p, etas) in PAPER_TABLE.items():
            if math.isinf(base_p[0]):
                continue
            r = rec.get((name, phi, s))
            for k, key in enumerate(('dxy', 'dphi')):
                ours = None if r is None else r.get(f'eta_{key}_pct')
                if ours is None or (isinstance(ours, float) and not math.isfinite(ours)):
                    missing += 1
                else:
                    diffs.append(abs(ours - etas[n][k]))
        out[s] = (float(np.mean(diffs)) if diffs else math.nan,
                  float(np.max(diffs)) if diffs else math.nan, missing)
    return out


def eta_difference_table(records) -> str:
    """Return :func:`eta_differences` as Markdown."""
    lines = ['| paper column | strategy | mean abs eta difference [points] | max [points] | '
             'cells missing (singular or refused) |', '|---:|---|---:|---:|---:|']
    for n, (s, (mean, mx, miss)) in enumerate(eta_differences(records).items()):
        lines.append(f'| {n + 1} | {s} | {mean:.1f} | {mx:.1f} | {miss} |')
    return '\n'.join(lines)


def switches_table(records, strategies=STUDY_STRATEGIES) -> str:
    """Return switches, reconfiguration time and min |det A| per run."""
    head = ['trajectory', 'phi [deg]', 'strategy', 'switches', 'reconf. time [s]',
            'min abs det A', 'deltas [m]']
    lines = ['| ' + ' | '.join(head) + ' |', '|---|---:|---|---:|---:|---:|---|']
    for r in records:
        if r['strategy'] == 'none':
            continue
        if r.get('refused'):
            lines.append(f"| {r['trajectory']} | {fmt(r['phi_deg'], 0)} | {r['strategy']} | "
                         f"refused: {r['refused']} | | | |")
            continue
        deltas = ', '.join(f'{d:+.3f}' for d in r['deltas']) if r['deltas'] else 'moving'
        lines.append(f"| {r['trajectory']} | {fmt(r['phi_deg'], 0)} | {r['strategy']} | "
                     f"{r['switches']} | {r['reconfiguration_time_s']:.3f} | "
                     f"{r['min_abs_det_a']:.4f} | {deltas} |")
    return '\n'.join(lines)


def gamma_table(records, strategies=STUDY_STRATEGIES) -> str:
    """Return the criterion itself: the largest gamma of each run (mm)."""
    rec = _lookup(records)
    head = ['trajectory', 'phi [deg]'] + list(strategies)
    lines = ['| ' + ' | '.join(head) + ' |', '|---|---:|' + '---:|' * len(strategies)]
    names = sorted({r['trajectory'] for r in records}, key=lambda n: (len(n), n))
    for name in names:
        for phi in PHIS_DEG:
            cells = [name, f'{phi:+.0f}']
            for s in strategies:
                r = rec.get((name, phi, s))
                cells.append('refused' if r is None or r.get('refused') else
                             fmt(r.get('max_gamma_mm'), 3))
            lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def finite_or_none(v):
    """Return ``v`` as a float, None if it is None or not finite (a JSON-able cell)."""
    return None if v is None or not math.isfinite(v) else float(v)


def json_ready(v):
    """
    Return a JSON-able copy of ``v``: the study's convention for every JSON it writes.

    numpy scalars become Python numbers, NaN becomes None and an infinite float the string
    ``'Infinity'`` or ``'-Infinity'``; dicts, lists and tuples are copied recursively.
    """
    if isinstance(v, dict):
        return {k: json_ready(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_ready(x) for x in v]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, (np.floating, float)):
        v = float(v)
        if math.isnan(v):
            return None
        if math.isinf(v):
            return 'Infinity' if v > 0 else '-Infinity'
    return v


def write_outputs(out: pathlib.Path, records):
    """Write table.json, table.csv and table.md into ``out``."""
    out.mkdir(parents=True, exist_ok=True)

    with open(out / 'table.json', 'w', encoding='utf-8') as fh:
        json.dump(json_ready(records), fh, indent=1)
    keys = list(JSON_KEYS) + ['max_gamma_mm', 'initial_delta', 'phis_deg', 'refused']
    with open(out / 'table.csv', 'w', newline='', encoding='utf-8') as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction='ignore')
        w.writeheader()
        for r in records:
            row = dict(r)
            for k in ('deltas', 'phis_deg'):
                if row.get(k) is not None:
                    row[k] = ' '.join(f'{v:.6f}' for v in row[k])
            w.writerow(row)
    with open(out / 'table.md', 'w', encoding='utf-8') as fh:
        fh.write('## Table II analogue (eta in %; absolute mm/deg in parentheses)\n\n')
        fh.write(markdown_table(records) + '\n\n## Beside the paper\n\n')
        fh.write(paper_comparison_table(records) + '\n\n')
        fh.write(eta_difference_table(records) + '\n\n## Largest gamma of each run [mm]\n\n')
        fh.write(gamma_table(records) + '\n\n## Switches\n\n')
        fh.write(switches_table(records) + '\n')
