"""
The figures of ``rrr-study sensitivity`` (matplotlib, headless), one per sweep.

From the records of :mod:`.sensitivity`; mm, degrees and percent, as in the paper.
"""

from __future__ import annotations

import math
import pathlib
from typing import Dict, List

import numpy as np

from .figures import _pyplot, COLORS
from .paper import PAPER_STRATEGIES, PAPER_TABLE
from .readings import best_reading
from .sensitivity import (DET_MINS, DYNAMICS, GAMMA_MAXS_MM, record_cases, record_index,
                          record_values)

__all__ = ['sensitivity_figures']


def _save(plt, fig, path):
    """Lay out, write (110 dpi) and close a figure."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _label(case):
    return f'{case[0]} {case[1]:+.0f}'


def _joint_errors(results, path):
    plt = _pyplot()
    sweeps = [s for s in ('prismatic_error', 'encoder_error') if results.get(s)]
    fig, axes = plt.subplots(2, len(sweeps), figsize=(5.2 * len(sweeps), 6.4), squeeze=False)
    for c, sweep in enumerate(sweeps):
        recs = [r for r in results[sweep] if r['strategy'] == 'discrete'
                and r['eta_dxy_pct'] is not None]
        for case in record_cases(recs):
            rows = [r for r in recs if (r['trajectory'], r['phi_deg']) == case]
            x = [r['value'] for r in rows]
            for k, what in enumerate(('dxy', 'dphi')):
                axes[k, c].plot(x, [r[f'eta_{what}_pct'] for r in rows], 'o-', ms=3,
                                label=_label(case))
        base = 40.0 if sweep == 'prismatic_error' else 0.025
        unit = 'um' if sweep == 'prismatic_error' else 'deg'
        for k, what in enumerate(('dxy', 'dphi')):
            ax = axes[k, c]
            ax.axhline(0.0, color='k', lw=0.6)
            ax.set_ylabel(f'eta {what} [%] (discrete)', fontsize=8)
            ax.set_xlabel(f'factor on {base:g} {unit}', fontsize=8)
            ax.tick_params(labelsize=7)
        axes[0, c].set_title(sweep.replace('_', ' '), fontsize=9)
    axes[0, 0].legend(fontsize=6, ncol=3)
    _save(plt, fig, path)


def _thresholds(records, path):
    plt = _pyplot()
    grid = np.full((len(DET_MINS), len(GAMMA_MAXS_MM)), np.nan)
    best = {}
    for i, d in enumerate(DET_MINS):
        for j, g in enumerate(GAMMA_MAXS_MM):
            recs = [r for r in records if r['det_min'] == d and r['gamma_max_mm'] == g]
            if not recs:
                continue
            cur = next(r for r in recs if (r['on_demand_trigger'], r['on_demand_target'])
                       == ('segment', 'segment'))
            grid[i, j] = np.nan if cur['mean_abs_diff_col3'] is None else \
                cur['mean_abs_diff_col3']
            b = best_reading(recs)
            best[(i, j)] = f"{b['on_demand_trigger'][0]}/{b['on_demand_target'][0]}"
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    im = ax.imshow(grid, cmap='viridis_r', aspect='auto')
    for (i, j), text in best.items():
        ax.text(j, i, f'{grid[i, j]:.1f}\n{text}', ha='center', va='center', fontsize=7,
                color='w')
    ax.set_xticks(range(len(GAMMA_MAXS_MM)), [f'{g:g}' for g in GAMMA_MAXS_MM])
    ax.set_yticks(range(len(DET_MINS)), [f'{d:g}' for d in DET_MINS])
    ax.set_xlabel('lambda_2,max [mm]', fontsize=8)
    ax.set_ylabel('lambda_1,min (abs det A)', fontsize=8)
    ax.set_title('discrete_on_demand: mean abs eta difference to column 3 [points] of the '
                 'segment/segment reading;\nbest reading (trigger/target initials)', fontsize=8)
    fig.colorbar(im, ax=ax)
    _save(plt, fig, path)


def _bars(ax, cases, series, ylabel):
    width = 0.8 / max(len(series), 1)
    for n, (label, values, color) in enumerate(series):
        x = np.arange(len(cases)) + (n - (len(series) - 1) / 2) * width
        v = np.array([np.nan if (y is None or not math.isfinite(y)) else y for y in values])
        ax.bar(x, v, width, label=label, color=color)
    ax.set_xticks(range(len(cases)), [_label(c) for c in cases], fontsize=7, rotation=30)
    ax.set_ylabel(ylabel, fontsize=8)
    ax.legend(fontsize=6, ncol=4)


def _dynamics(records, path):
    plt = _pyplot()
    cases = record_cases(records)
    idx = record_index(records)
    shades = ('0.75', '0.5', '0.25')
    series = []
    for s in ('continuous', 'continuous_optimal'):
        for (f, _), shade in zip(DYNAMICS, shades):
            values = [idx.get((*c, s, f), {}).get('max_gamma_mm') for c in cases]
            series.append((f'{s} {f:g}x', values,
                           shade if s == 'continuous' else COLORS['continuous_optimal']))
    series.append(('unlimited', [idx.get((*c, 'pointwise_optimum', 'unlimited'), {}).get(
        'max_gamma_mm') for c in cases], 'tab:red'))
    fig, ax = plt.subplots(figsize=(10, 3.6))
    _bars(ax, cases, series, 'largest gamma [mm]')
    ax.set_title('v/a limits of the delta actuator at 1, 3, 10 times 3 m/s, 15 m/s^2, and '
                 'unlimited (t_III -40: continuous leaves the workspace)', fontsize=8)
    _save(plt, fig, path)


def _time_law(records, path):
    plt = _pyplot()
    cases = record_cases(records)
    idx = record_index(records)
    laws = record_values(records)
    fig, axes = plt.subplots(2, 1, figsize=(10, 5.6))
    for ax, s in zip(axes, ('continuous', 'continuous_optimal')):
        series = [(law, [idx.get((*c, s, law), {}).get('max_gamma_mm') for c in cases], color)
                  for law, color in zip(laws, ('tab:blue', 'tab:orange', 'tab:green'))]
        _bars(ax, cases, series, f'{s}: largest gamma [mm]')
    _save(plt, fig, path)


def _family(records, path):
    plt = _pyplot()
    cases = record_cases(records)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for ax, (k, what) in zip(axes, enumerate(('dxy', 'dphi'))):
        for n, s in enumerate(PAPER_STRATEGIES):
            off = (n - 2) * 0.15
            for c, case in enumerate(cases):
                paper = PAPER_TABLE.get(case)
                if paper is None or math.isinf(paper[0][0]):
                    continue
                vals = [r[f'eta_{what}_pct'] for r in records
                        if (r['trajectory'], r['phi_deg']) == case and r['strategy'] == s
                        and r[f'eta_{what}_pct'] is not None]
                if vals:
                    ax.vlines(c + off, min(vals), max(vals), color=COLORS[s], lw=2.5,
                              label=s if c == 0 else None)
                ax.plot(c + off, paper[1][n][k], 'k_', ms=7)
        ax.axhline(0.0, color='k', lw=0.5)
        ax.set_xticks(range(len(cases)), [_label(c) for c in cases], fontsize=7, rotation=30)
        ax.set_ylabel(f'eta {what} [%]', fontsize=8)
        ax.set_title(f'{what}: range over the fitted family (bars), paper (black ticks)',
                     fontsize=8)
    axes[0].legend(fontsize=6)
    _save(plt, fig, path)


def sensitivity_figures(results: Dict[str, List[dict]], out) -> List[pathlib.Path]:
    """Write one PNG per sweep present in ``results`` into ``out``; return their paths."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    if results.get('prismatic_error') or results.get('encoder_error'):
        written.append(out / 'sens_joint_errors.png')
        _joint_errors(results, written[-1])
    for sweep, draw in (('thresholds', _thresholds), ('dynamics', _dynamics),
                        ('time_law', _time_law), ('family', _family)):
        if results.get(sweep):
            written.append(out / f'sens_{sweep}.png')
            draw(results[sweep], written[-1])
    return written
