"""
Reports of analysed bags: Markdown, the Fig. 4 analogue of a measured run, and Table II.

:func:`markdown` writes one bag's report (its runs, each with measured against predicted
metrics, per segment errors and actuator tracking, and what could not be computed);
:func:`figure` draws one run as the paper's Fig. 4 (delta, then the measured errors with
their first-order bound, reconfigurations shaded); :func:`comparison` sets the runs of
several bags side by side, one row per run: Table II from measurements. Millimetres and
degrees here only.
"""

from __future__ import annotations

import math
from typing import Iterable, List

import numpy as np

from .run import BagAnalysis, RunAnalysis


def _mm(v) -> str:
    return '-' if v is None or not math.isfinite(v) else f'{v * 1e3:.4f}'


def _deg(v) -> str:
    return '-' if v is None or not math.isfinite(v) else f'{math.degrees(v):.5f}'


def _num(v, fmt='.3f') -> str:
    return '-' if v is None or not math.isfinite(float(v)) else format(float(v), fmt)


def run_table(run: RunAnalysis) -> str:
    """Return the measured-against-predicted table of a run."""
    s, p = run.summary, run.prediction
    src = f' ({p.source})' if p else ''
    rows = [
        ('strategy', run.strategy or '-', ''),
        ('completed', 'yes' if run.completed else 'NO', run.fault),
        (f'switches (predicted{src} / executed)',
         f'{_num(p.switches, ".0f") if p else "-"} / {s.switches}', ''),
        ('reconfiguration time [s] (predicted / executed)',
         f'{_num(p.reconfiguration_time) if p else "-"} / {s.reconfiguration_time:.3f}',
         'executed: waits at the vertices where delta moved, settling included'),
        ('max translational error [mm] (predicted / measured)',
         f'{_mm(p.max_dxy) if p else "-"} / {_mm(s.max_dxy)}',
         f'measured: {run.measured_from} against the setpoint in effect'),
        ('max rotational error [deg] (predicted / measured)',
         f'{_deg(p.max_dphi) if p else "-"} / {_deg(s.max_dphi)}', ''),
        ('measured / first-order bound, worst sample (xy, phi)',
         f'{s.max_ratio_xy:.3f}, {s.max_ratio_phi:.3f}',
         'bound: first order in the joint resolution, at the setpoint'),
        ('min abs det A (predicted / commanded)',
         f'{_num(p.min_abs_det_a, ".4f") if p else "-"} / {_num(s.min_abs_det_a, ".4f")}', ''),
        ('pose held during reconfigurations (max deviation) [m]',
         f'{max([w.pose_spread for w in s.windows] or [0.0]):.1e}', ''),
        ('measured poses at a setpoint', f'{s.matched} ({s.unmatched} not)', ''),
        ('run time [s] (motion + reconfigurations)', f'{s.duration:.3f}', ''),
    ]
    out = ['| quantity | value | note |', '|---|---|---|']
    out += [f'| {a} | {b} | {c} |' for a, b, c in rows]
    return '\n'.join(out)


def segment_table(run: RunAnalysis) -> str:
    """Return the per-segment maximal errors of a run, measured and predicted."""
    out = ['| segment | measured poses | max dxy [mm] (predicted / measured) | '
           'max dphi [deg] (predicted / measured) |', '|---|---|---|---|']
    for g in run.segments:
        out.append(f'| {g.segment} | {g.samples} | {_mm(g.predicted_dxy)} / {_mm(g.max_dxy)} '
                   f'| {_deg(g.predicted_dphi)} / {_deg(g.max_dphi)} |')
    return '\n'.join(out)


def tracking_table(run: RunAnalysis) -> str:
    """Return the tracking errors of the actuators (rad for theta, m for delta)."""
    out = ['| actuator | samples | max abs error | rms error |', '|---|---|---|---|']
    for tr in run.tracking:
        unit = 'mm' if tr.joint == 'delta' else 'mrad'
        out.append(f'| {tr.joint} | {tr.samples} | {tr.max_abs * 1e3:.4f} {unit} | '
                   f'{tr.rms * 1e3:.4f} {unit} |')
    return '\n'.join(out)


def markdown(analysis: BagAnalysis, figures: Iterable[str] = ()) -> str:
    """Return the Markdown report of one bag; ``figures``: one image path per run."""
    figs = list(figures)
    lines = [f'# Run analysis: `{analysis.path}`', '']
    n = sum(analysis.topics.values())
    lines.append(f'{len(analysis.runs)} run(s); {n} messages on {len(analysis.topics)} '
                 f'topics.')
    lines.append('')
    if analysis.problems:
        lines += ['## What could not be read or computed', '']
        lines += [f'- {p}' for p in analysis.problems] + ['']
    for k, run in enumerate(analysis.runs):
        lines += [f'## Run {run.index}: {run.strategy or "strategy unknown"}', '',
                  run_table(run), '', '### Per segment', '', segment_table(run), '']
        if run.tracking:
            lines += ['### Actuator tracking (measured minus commanded in effect)', '',
                      tracking_table(run), '']
        if k < len(figs):
            lines += [f'![run {run.index}]({figs[k]})', '']
        if run.problems:
            lines += [f'- {p}' for p in run.problems] + ['']
    return '\n'.join(lines)


def comparison(analyses: List[BagAnalysis]) -> str:
    """Return one row per run of several bags: Table II from measurements."""
    out = ['| bag | run | strategy | completed | switches (pred. / exec.) | '
           'reconf. time [s] (pred. / exec.) | max dxy [mm] (pred. / meas.) | '
           'max dphi [deg] (pred. / meas.) | min abs det A (pred. / cmd.) |',
           '|---|---|---|---|---|---|---|---|---|']
    for a in analyses:
        if not a.runs:
            out.append(f'| `{a.path}` | - | - | no run | - | - | - | - | - |')
        for r in a.runs:
            s, p = r.summary, r.prediction
            out.append(
                f'| `{a.path}` | {r.index} | {r.strategy or "-"} | '
                f'{"yes" if r.completed else "NO"} | '
                f'{_num(p.switches, ".0f") if p else "-"} / {s.switches} | '
                f'{_num(p.reconfiguration_time) if p else "-"} / '
                f'{s.reconfiguration_time:.3f} | '
                f'{_mm(p.max_dxy) if p else "-"} / {_mm(s.max_dxy)} | '
                f'{_deg(p.max_dphi) if p else "-"} / {_deg(s.max_dphi)} | '
                f'{_num(p.min_abs_det_a, ".4f") if p else "-"} / '
                f'{_num(s.min_abs_det_a, ".4f")} |')
    return '\n'.join(out)


def figure(run: RunAnalysis, path: str, title: str = ''):
    """Draw a run as Fig. 4: delta (top), measured errors and their bound (bottom), PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    s = run.series
    fig, (ax_d, ax_e) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax in (ax_d, ax_e):
        for a, b in s.reconfigurations:
            ax.axvspan(a, b, color='0.85', lw=0)
    ax_d.plot(s.t_delta, s.delta_cmd * 1e3, '-', color='tab:red', lw=1.2,
              label='delta commanded')
    if len(s.t_meas):
        ax_d.plot(s.t_meas, s.delta_meas * 1e3, '.', color='k', ms=1.5,
                  label='delta measured')
    ax_d.set_ylabel('delta [mm]')
    ax_d.legend(fontsize=7, loc='best')
    if len(s.t_err):
        ax_e.plot(s.t_err, s.dxy * 1e3, '-', color='red', lw=1.0, label='dxy measured')
        ax_e.plot(s.t_err, s.bound_xy * 1e3, '--', color='red', lw=0.8,
                  label='dxy first-order bound')
    ax_e.set_ylabel('dxy [mm]')
    ax2 = ax_e.twinx()
    if len(s.t_err):
        ax2.plot(s.t_err, np.degrees(s.dphi), '-', color='salmon', lw=0.8,
                 label='dphi measured')
        ax2.plot(s.t_err, np.degrees(s.bound_phi), ':', color='salmon', lw=0.8,
                 label='dphi first-order bound')
    ax2.set_ylabel('dphi [deg]')
    h1, l1 = ax_e.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax_e.legend(h1 + h2, l1 + l2, fontsize=7, loc='upper left', ncol=2)
    ax_e.set_xlabel('t [s] from the start (reconfigurations shaded)')
    fig.suptitle(title or f'run {run.index}: {run.strategy}', fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
