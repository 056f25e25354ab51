"""The Markdown report and JSON of the Monte Carlo check, and its command line."""

from __future__ import annotations

import json
import math
import pathlib
import sys
import time

from .run import run_montecarlo
from .settings import DEFAULT_STRATEGIES, DISTRIBUTIONS
from ..paper import TRAJECTORIES
from ..table import json_ready
from ...config import config_file
from ...mechanism import Mechanism


# ------------------------------------------------------------------------- tables

def _f(v, digits=4, signed=False):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 'n/a'
    if isinstance(v, float) and math.isinf(v):
        return 'inf'
    return f'{v:+.{digits}f}' if signed else f'{v:.{digits}f}'


def _at(w):
    if not w:
        return 'n/a'
    d = w['delta_m']
    d = f'{d:+.3f}' if isinstance(d, float) else str([round(v, 3) for v in d])
    t = '' if w.get('t_s') is None else f", t {w['t_s']:.3f} s"
    return (f"({w['x_m']:.4f}, {w['y_m']:.4f}, {w['phi_deg']:+.0f} deg), delta {d}, "
            f"abs det A {w['abs_det_a']:.4f}{t}")


def markdown_table(records) -> str:
    """
    Return the per-run table of the ratios exact / first-order (Markdown).

    Corners: ``run`` = max exact / max bound over the run, ``pointwise`` = max over poses of
    exact / bound, ``vs linear`` = the dxy ratio against the linear model's own max; uniform:
    p99 of the per-sample ratio; near |det A| = 0.01: the corner ratios at the pose of the
    band nearest 0.01 over its valid samples (with the fraction that failed) and the largest
    over the band's complete poses (``run`` poses, or the synthetic ``probe``); failures:
    samples of the run's poses without a solution in the nominal assembly mode, the poses
    concerned (left out of the ratios), and Newton failures left unchecked, if any.
    """
    head = ['trajectory', 'phi [deg]', 'strategy', 'poses', 'samples', 'bound dxy [mm]',
            'bound dphi [deg]', 'run dxy', 'run dphi', 'pointwise dxy', 'pointwise dphi',
            'dxy vs linear', 'p99 dxy', 'p99 dphi', 'band: source (poses)',
            'band: dxy / dphi at 0.01; max over complete poses', 'failures']
    lines = ['| ' + ' | '.join(head) + ' |', '|---|---:|---|' + '---:|' * (len(head) - 4)
             + '---|']
    for r in records:
        cells = [r['trajectory'], f"{r['phi_deg']:+.0f}", r['strategy']]
        if r.get('refused'):
            lines.append('| ' + ' | '.join(cells + ['refused'] + [''] * (len(head) - 4))
                         + ' |')
            continue
        c = r.get('corners') or r.get('uniform')
        u = r.get('uniform') or {}
        b = r['band']
        f = r['failures']
        sing = ' (singular)' if r.get('singular') else ''
        if b['source'] is None:
            near = 'none'
        else:
            fail = max(b['failed_fraction_at_0p01'].values())
            near = (f"{_f(b['ratio_dxy_at_0p01'])} / {_f(b['ratio_dphi_at_0p01'])}"
                    + (f' ({100 * fail:.0f} % failed)' if fail else '')
                    + f"; complete max {_f(b['max_ratio_dxy'])} / {_f(b['max_ratio_dphi'])}")
        cells += [str(r['n_poses']), str(r['samples']), _f(c['bound_max_dxy_mm'], 3) + sing,
                  _f(c['bound_max_dphi_deg'], 3), _f(c['run_ratio_dxy']),
                  _f(c['run_ratio_dphi']), _f(c['max_pointwise_ratio_dxy']),
                  _f(c['max_pointwise_ratio_dphi']), _f(c['max_ratio_dxy_linear']),
                  _f(u.get('p99_ratio_dxy')), _f(u.get('p99_ratio_dphi')),
                  f"{b['source'] or 'none'} ({b['n_poses']})", near,
                  f"{f['no_solution']} ({f['poses_affected']} poses)"
                  + (f" +{f['non_converged']}/{f['mode_changed']}/{f['far']} unchecked"
                     if f['non_converged'] + f['mode_changed'] + f['far'] else '')]
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def markdown_where(records) -> str:
    """Return where each run's exact error exceeds its first-order bound most (Markdown)."""
    lines = ['| trajectory | phi [deg] | strategy | dxy excess % | at | dphi excess % | at | '
             'second order dxy / dphi % of bound |', '|---|---:|---|---:|---|---:|---|---:|']
    for r in records:
        if r.get('refused'):
            continue
        c = r.get('corners') or r.get('uniform')
        lines.append(f"| {r['trajectory']} | {r['phi_deg']:+.0f} | {r['strategy']} | "
                     f"{_f(c['excess_dxy_pct'], 2, True)} | {_at(c['where_dxy'])} | "
                     f"{_f(c['excess_dphi_pct'], 2, True)} | {_at(c['where_dphi'])} | "
                     f"{_f(c['second_order_dxy_pct'], 2)} / "
                     f"{_f(c['second_order_dphi_pct'], 2)} |")
    return '\n'.join(lines)


def headline(records) -> dict:
    """Return the worst ratios over all runs (corners): whole runs and near |det A| = 0.01."""
    out = {}
    ok = [r for r in records if not r.get('refused')]
    for key in ('dxy', 'dphi', 'dxy_linear'):
        field = 'max_ratio_dxy_linear' if key == 'dxy_linear' else f'max_pointwise_ratio_{key}'
        where = 'where_dxy_linear' if key == 'dxy_linear' else f'where_{key}'
        best = None
        for r in ok:
            c = r.get('corners') or r.get('uniform')
            v = c[field]
            if v is not None and not math.isnan(v) and (best is None or v > best[0]):
                best = (v, r, c[where])
        if best:
            out[key] = {'ratio': best[0], 'trajectory': best[1]['trajectory'],
                        'phi_deg': best[1]['phi_deg'], 'strategy': best[1]['strategy'],
                        'where': best[2]}
        band_best = None
        bfield = {'dxy': 'max_ratio_dxy', 'dphi': 'max_ratio_dphi',
                  'dxy_linear': 'max_ratio_dxy_linear'}[key]
        for r in ok:
            b = r['band']
            if b['source'] is not None and not math.isnan(b[bfield]) and (
                    band_best is None or b[bfield] > band_best[0]):
                band_best = (b[bfield], r, b['source'],
                             b['where_max_dphi' if key == 'dphi' else 'where_max_dxy'])
        if band_best:
            out[f'band_{key}'] = {'ratio': band_best[0], 'trajectory': band_best[1]['trajectory'],
                                  'phi_deg': band_best[1]['phi_deg'],
                                  'strategy': band_best[1]['strategy'], 'source': band_best[2],
                                  'where': band_best[3]}
    return out


def markdown_report(records, seconds=None) -> str:
    """Return the whole report: headline, :func:`markdown_table` and :func:`markdown_where`."""
    h = headline(records)
    lines = ['## Monte Carlo check of the first-order maximal pose error (eq. 5)', '',
             'exact = forward kinematics of the perturbed joints (Newton from the nominal '
             'pose), first-order = |J| dtheta; ratios exact / first-order from the box '
             'corners unless stated (rrr_redundancy/study/montecarlo.py). A failed sample '
             'has no solution in the nominal assembly mode near the pose (past the fold of a '
             'type-2 singularity); poses with failures are counted and left out of the '
             'ratios. Band: abs det A in [0.005, 0.02] (run poses, or a synthetic probe line '
             'towards the nearest singularity).', '']
    for key, label in (('dxy', 'dxy'), ('dphi', 'dphi'),
                       ('dxy_linear', 'dxy against the linear max over the corners')):
        if key in h:
            v = h[key]
            lines.append(f"- worst pointwise ratio, {label}: {v['ratio']:.4f} "
                         f"({100 * (v['ratio'] - 1):+.2f} %), {v['trajectory']} "
                         f"{v['phi_deg']:+.0f} deg {v['strategy']}, at {_at(v['where'])}")
        if f'band_{key}' in h:
            v = h[f'band_{key}']
            lines.append(f'- worst ratio with abs det A in the band, {label}: '
                         f"{v['ratio']:.4f} ({100 * (v['ratio'] - 1):+.2f} %), "
                         f"{v['trajectory']} {v['phi_deg']:+.0f} deg {v['strategy']} "
                         f"({v['source']} poses), at {_at(v['where'])}")
    if seconds is not None:
        lines.append(f'- {len(records)} runs in {seconds:.1f} s')
    lines += ['', markdown_table(records), '', '### Where the exact error exceeds the bound '
              'most (corners)', '', markdown_where(records)]
    return '\n'.join(lines)


def add_arguments(parser):
    """
    Add the options of the Monte Carlo command to an argparse ``parser``.

    ``--samples`` (uniform samples per run, default 100000), ``--poses`` (checked poses per
    run, default 200), ``--seed`` (default 0), ``--workers`` (default: every core),
    ``--strategy`` (default none discrete continuous_optimal), ``--distribution`` (default
    corners uniform). The caller's parser provides ``--out``, ``--mechanism``,
    ``--trajectories`` and ``--trajectory``.
    """
    parser.add_argument('--samples', type=int, default=100000,
                        help='uniform joint-error samples per run (default 100000)')
    parser.add_argument('--poses', type=int, default=200,
                        help='poses checked per run, at most (default 200)')
    parser.add_argument('--seed', type=int, default=0, help='base seed (default 0)')
    parser.add_argument('--workers', type=int, default=None,
                        help='worker processes (default: every local core)')
    parser.add_argument('--strategy', nargs='+', default=list(DEFAULT_STRATEGIES),
                        help='strategies (default: ' + ' '.join(DEFAULT_STRATEGIES) + ')')
    parser.add_argument('--distribution', nargs='+', default=list(DISTRIBUTIONS),
                        choices=list(DISTRIBUTIONS),
                        help='joint-error samples: box corners and/or uniform (default both)')
    return parser


def command(args) -> int:
    """
    Run :func:`run_montecarlo` from parsed arguments; print the report, write the files.

    Writes ``montecarlo.json`` (the records) and ``montecarlo.md`` (the report) into
    ``args.out``; returns the exit code (0).
    """
    mech = Mechanism.from_yaml(getattr(args, 'mechanism', None)
                               or config_file('mechanism.yaml'))
    tpath = getattr(args, 'trajectories', None) or config_file('trajectories.yaml')
    names = getattr(args, 'trajectory', None) or list(TRAJECTORIES)
    t0 = time.perf_counter()

    def progress(what):
        sys.stderr.write(f'montecarlo: {what} done ({time.perf_counter() - t0:.1f} s)\n')
        sys.stderr.flush()
    records = run_montecarlo(mech, tpath, names=names, strategies=args.strategy,
                             samples=args.samples, seed=args.seed, poses=args.poses,
                             workers=args.workers, distributions=args.distribution,
                             progress=progress)
    seconds = time.perf_counter() - t0
    report = markdown_report(records, seconds)
    out = pathlib.Path(getattr(args, 'out', None) or 'out/study')
    out.mkdir(parents=True, exist_ok=True)
    with open(out / 'montecarlo.json', 'w', encoding='utf-8') as fh:
        json.dump(json_ready(records), fh, indent=1)
    with open(out / 'montecarlo.md', 'w', encoding='utf-8') as fh:
        fh.write(report + '\n')
    print(report)
    print(f'\nwrote {out}/montecarlo.json and montecarlo.md ({seconds:.1f} s)')
    return 0
