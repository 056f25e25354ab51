"""
The Markdown tables of ``rrr-study sensitivity``, from the records of :mod:`.sensitivity`.

eta in % against the 3RRR (negative is better), maximal errors in mm and deg, gamma in mm.
"""

from __future__ import annotations

import math
from typing import Dict, List

from .paper import PAPER_STRATEGIES, PAPER_TABLE
from .readings import best_reading
from .sensitivity import (DYNAMICS, GAMMA_MAXS_MM, record_cases, record_index, record_values,
                          value_key)
from .table import fmt

__all__ = ['markdown']


def _failed(r) -> bool:
    """Whether a run was refused or ran into a singularity (infinite errors)."""
    return bool(r.get('refused')) or not math.isfinite(r['max_dxy_mm'])


def _eta_cell(r, what='dxy'):
    if r is None or r.get('refused'):
        return 'refused'
    if _failed(r):
        return 'singular'
    eta = r[f'eta_{what}_pct']
    if eta is None:             # the 3RRR is singular: the absolute error
        v = r['max_dxy_mm'] if what == 'dxy' else r['max_dphi_deg']
        return f'({fmt(v)})'
    return fmt(eta, 1, signed=True)


def joint_error_tables(records: List[dict], label: str) -> str:
    """Summary per factor, then ``discrete`` per case (eta dxy / dphi)."""
    idx = record_index(records)
    values = record_values(records)
    cases = record_cases(records)
    lines = [f'| {label} | eta > 0 (of dxy and dphi, strategies 1-5) | largest eta [%] | '
             'mean eta dxy [%] | mean eta dphi [%] | runs refused or singular (left out) |',
             '|---:|---:|---:|---:|---:|---:|']
    for v in values:
        runs = [r for r in records if value_key(r['value']) == v and r['strategy'] in
                PAPER_STRATEGIES]
        failed = sum(1 for r in runs if _failed(r))
        etas = [(r['eta_dxy_pct'], r['eta_dphi_pct']) for r in runs
                if not _failed(r) and r['eta_dxy_pct'] is not None]
        flat = [e for pair in etas for e in pair]
        pos = sum(1 for e in flat if e > 0.05)
        lines.append(f'| {v:g} | {pos} / {len(flat)} | {max(flat):+.1f} | '
                     f'{sum(p[0] for p in etas) / len(etas):+.1f} | '
                     f'{sum(p[1] for p in etas) / len(etas):+.1f} | {failed} |')
    head = ['trajectory', 'phi [deg]'] + [f'{v:g}' for v in values]
    lines += ['', f'`discrete`, eta dxy / dphi [%] per {label}:', '',
              '| ' + ' | '.join(head) + ' |', '|---|---:|' + '---:|' * len(values)]
    for name, phi in cases:
        cells = [f"{_eta_cell(idx.get((name, phi, 'discrete', v)))} / "
                 f"{_eta_cell(idx.get((name, phi, 'discrete', v)), 'dphi')}" for v in values]
        lines.append(f'| {name} | {phi:+.0f} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def thresholds_table(records: List[dict]) -> str:
    """Per (lambda_1, lambda_2): the best reading, its score and the current reading's."""
    pairs: Dict[tuple, List[dict]] = {}
    for r in records:
        pairs.setdefault((r['det_min'], r['gamma_max_mm']), []).append(r)
    lines = ['| lambda_1 (abs det A) | lambda_2 [mm] | best reading (trigger/target) | its (a) '
             '[points] | its (c) | switches | segment/segment (a) [points] | its switches |',
             '|---:|---:|---|---:|---:|---:|---:|---:|']
    for (det_min, gamma_max), recs in pairs.items():
        best = best_reading(recs)
        cur = next(r for r in recs if (r['on_demand_trigger'], r['on_demand_target'])
                   == ('segment', 'segment'))
        lines.append(f"| {det_min:g} | {gamma_max:g} | {best['on_demand_trigger']}/"
                     f"{best['on_demand_target']} | {fmt(best['mean_abs_diff_col3'], 1)} | "
                     f"{best['pattern_matches']} / {best['cases_compared']} | "
                     f"{best['switches']} | {fmt(cur['mean_abs_diff_col3'], 1)} | "
                     f"{cur['switches']} |")
    return '\n'.join(lines)


def dynamics_table(records: List[dict]) -> str:
    """Largest gamma and eta dxy per case for each v/a factor, and unlimited."""
    idx = record_index(records)
    cols = [(s, f) for s in ('continuous', 'continuous_optimal') for f, _ in DYNAMICS]
    head = ['trajectory', 'phi [deg]'] + [f'{s} {f:g}x' for s, f in cols] + ['unlimited']
    out = []
    for what, label in (('gamma', 'largest gamma [mm]'), ('dxy', 'eta dxy [%]'),
                        ('dphi', 'eta dphi [%]')):
        out += ['', f'{label}:', '', '| ' + ' | '.join(head) + ' |',
                '|---|---:|' + '---:|' * (len(cols) + 1)]
        for name, phi in record_cases(records):
            cells = [idx.get((name, phi, s, f)) for s, f in cols]
            cells.append(idx.get((name, phi, 'pointwise_optimum', 'unlimited')))
            if what == 'gamma':
                text = ['refused' if c is None or c.get('refused') else
                        fmt(c['max_gamma_mm'], 3) for c in cells]
            else:
                text = [_eta_cell(c, what) for c in cells]
            out.append(f'| {name} | {phi:+.0f} | ' + ' | '.join(text) + ' |')
    return '\n'.join(out[1:])


def time_law_table(records: List[dict]) -> str:
    """Largest gamma per case, strategy and time law."""
    idx = record_index(records)
    laws = record_values(records)
    strategies = []
    for r in records:
        if r['strategy'] not in strategies:
            strategies.append(r['strategy'])
    head = ['trajectory', 'phi [deg]'] + [f'{s} {law}' for s in strategies for law in laws]
    lines = ['| ' + ' | '.join(head) + ' |', '|---|---:|' + '---:|' * (len(head) - 2)]
    for name, phi in record_cases(records):
        cells = []
        for s in strategies:
            for law in laws:
                c = idx.get((name, phi, s, law))
                cells.append('refused' if c is None or c.get('refused') else
                             fmt(c['max_gamma_mm'], 3))
        lines.append(f'| {name} | {phi:+.0f} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def family_table(records: List[dict]) -> str:
    """Per Table II cell: the paper's value and the range over the family's members."""
    head = ['trajectory', 'phi [deg]', 'value', 'members', '3RRR paper', '3RRR min..max'] + [
        f'{n + 1} paper / min..max' for n in range(len(PAPER_STRATEGIES))]
    lines = ['| ' + ' | '.join(head) + ' |', '|---|---:|---|---:|' + '---:|' * (len(head) - 4)]
    for name, phi in record_cases(records):
        paper = PAPER_TABLE.get((name, phi))
        recs = [r for r in records if (r['trajectory'], r['phi_deg']) == (name, phi)]
        members = len({value_key(r['value']) for r in recs})
        for k, what in enumerate(('dxy', 'dphi')):
            key = 'max_dxy_mm' if what == 'dxy' else 'max_dphi_deg'
            base = [r[key] for r in recs if r['strategy'] == 'none']
            cells = [name, f'{phi:+.0f}', f'{what}_m', str(members),
                     fmt(paper[0][k]) if paper else 'n/a', _range(base, 2)]
            for n, s in enumerate(PAPER_STRATEGIES):
                vals = [(r[key] if r[f'eta_{what}_pct'] is None else r[f'eta_{what}_pct'])
                        for r in recs if r['strategy'] == s and not r.get('refused')]
                pv = paper[1][n][k] if paper else None
                absolute = paper is not None and math.isinf(paper[0][0])
                if pv is None:
                    ptext = 'n/a'
                else:
                    ptext = f'({fmt(pv)})' if absolute else fmt(pv, 1, signed=True)
                cells.append(f'{ptext} / {_range(vals, 2 if absolute else 1)}')
            lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def _range(vals, digits):
    vals = [v for v in vals if v is not None]
    if not vals:
        return 'n/a'
    lo, hi = min(vals), max(vals)
    return f'{fmt(lo, digits)}..{fmt(hi, digits)}'


def markdown(results: Dict[str, List[dict]]) -> str:
    """Return every sweep's tables as one Markdown document."""
    parts = []
    sections = {
        'prismatic_error': ("The extra actuator's error (factor on 40 um)",
                            lambda r: joint_error_tables(r, 'factor on 40 um')),
        'encoder_error': ("The rotary encoders' error (factor on 0.025 deg)",
                          lambda r: joint_error_tables(r, 'factor on 0.025 deg')),
        'thresholds': ('The thresholds of discrete_on_demand (lambda_2 in '
                       f'{", ".join(f"{g:g}" for g in GAMMA_MAXS_MM)} mm)', thresholds_table),
        'dynamics': ("The actuator's dynamics (factor on 3 m/s and 15 m/s^2)", dynamics_table),
        'time_law': ('The time law of the segments (largest gamma [mm])', time_law_table),
        'family': ("Table II over each trajectory's fitted family (eta %; absolute in "
                   'brackets)', family_table),
    }
    for sweep, records in results.items():
        title, table = sections[sweep]
        parts.append(f'## {title}\n\n{table(records) if records else "(no records)"}\n')
    return '\n'.join(parts)
