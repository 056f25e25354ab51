"""
The paper's study: Table II and Figs. 3 to 5, and the optimal continuous variants beyond it.

``rrr-study`` (or ``python -m rrr_redundancy.study``) runs t_I, t_II, t_III at phi in {-40, 0, 40}
deg with the 3RRR baseline, the five strategies of the paper, the optimal continuous variants
and the orientation variant, prints the Table II analogue as Markdown, and writes
``table.csv``, ``table.json``, ``table.md`` and the figures ``fig3_workspace.png``,
``fig4_t_I_phi0.png`` and ``fig5_orientation.png`` into the output folder.
``rrr-study reconstruct`` reruns the fit of the triangles to the 3RRR column (see
:mod:`rrr_redundancy.reconstruct`) and prints its residuals.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import pathlib
import sys
import time
from typing import List, Optional

import numpy as np

from .config import config_file
from .mechanism import Mechanism
from .strategies import Problem, run_problem, StrategyError, StrategyOptions
from .trajectories import load_trajectories

__all__ = ['PAPER_STRATEGIES', 'PAPER_TABLE', 'STUDY_STRATEGIES', 'Progress', 'main', 'run_study']

TRAJECTORIES = ('t_I', 't_II', 't_III')
PHIS_DEG = (-40.0, 0.0, 40.0)
#: the paper's strategies 1 to 5, in Table II's column order
PAPER_STRATEGIES = ('single', 'discrete', 'discrete_on_demand', 'continuous', 'semi_continuous')
STUDY_STRATEGIES = ('none',) + PAPER_STRATEGIES + ('continuous_optimal',
                                                   'semi_continuous_optimal')
JSON_KEYS = ('trajectory', 'phi_deg', 'strategy', 'max_dxy_mm', 'max_dphi_deg', 'eta_dxy_pct',
             'eta_dphi_pct', 'switches', 'reconfiguration_time_s', 'min_abs_det_a', 'singular',
             'deltas')
#: Table II of the paper: 3RRR (mm, deg) and eta (%) of strategies 1..5; for t_II at -40 deg the
#: 3RRR is singular and the strategies' absolute errors are given instead (inf: singular too)
PAPER_TABLE = {
    ('t_I', -40.0): ((1.70, 0.52), [(-47.7, -56.8), (-47.7, -56.8), (-47.7, -56.8),
                                    (-47.6, -51.0), (-47.9, -49.4)]),
    ('t_I', 0.0): ((0.77, 0.36), [(-4.7, -19.0), (-7.1, -30.9), (-7.1, -30.9), (-3.6, -13.9),
                                  (-6.8, -27.8)]),
    ('t_I', 40.0): ((1.05, 0.56), [(7.0, -6.8), (7.0, -6.8), (7.0, -6.8), (5.2, -6.5),
                                   (6.0, -7.2)]),
    ('t_II', -40.0): ((math.inf, math.inf), [(0.47, 0.12), (0.47, 0.12), (0.47, 0.12),
                                             (math.inf, math.inf), (0.47, 0.12)]),
    ('t_II', 0.0): ((2.24, 1.50), [(-78.1, -84.4), (-77.7, -84.4), (-78.1, -84.4), (2.5, 2.8),
                                   (-78.9, -84.3)]),
    ('t_II', 40.0): ((0.87, 0.54), [(-5.9, -13.4), (-5.9, -13.4), (-5.9, -13.4), (-6.3, -13.4),
                                    (-6.3, -13.4)]),
    ('t_III', -40.0): ((1.93, 0.63), [(-15.5, -11.5), (-15.5, -11.5), (-15.5, -11.5),
                                      (-13.5, -10.2), (-13.9, -10.2)]),
    ('t_III', 0.0): ((0.81, 0.41), [(-3.1, -15.9), (-3.1, -19.4), (9.4, -29.3), (-2.4, -12.8),
                                    (-2.4, -12.8)]),
    ('t_III', 40.0): ((0.88, 0.53), [(19.0, 16.2), (18.7, 11.7), (18.7, 11.7), (3.3, 2.4),
                                     (15.8, 10.9)]),
}


class Progress:
    """A progress bar on stderr when it is a terminal; a few plain lines otherwise."""

    def __init__(self, total: int, label: str = '', stream=None):
        self.total = max(int(total), 1)
        self.done = 0
        self.label = label
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, 'isatty') and self.stream.isatty()
        self.t0 = time.perf_counter()
        self._last_quarter = -1

    def step(self, what: str = '', n: int = 1):
        """Advance by ``n`` and show ``what`` is being done."""
        self.done = min(self.done + n, self.total)
        frac = self.done / self.total
        if self.tty:
            width = 30
            bar = '#' * int(round(width * frac)) + '.' * (width - int(round(width * frac)))
            self.stream.write(f'\r{self.label} [{bar}] {self.done}/{self.total} '
                              f'{time.perf_counter() - self.t0:5.1f} s {what[:40]:<40}')
            if self.done == self.total:
                self.stream.write('\n')
            self.stream.flush()
        else:
            quarter = int(frac * 4)
            if quarter != self._last_quarter:
                self._last_quarter = quarter
                self.stream.write(f'{self.label} {int(frac * 100):3d}% ({self.done}/{self.total})'
                                  f' {what}\n')
                self.stream.flush()


def _mechanism(args) -> Mechanism:
    return Mechanism.from_yaml(args.mechanism or config_file('mechanism.yaml'))


def run_study(mech: Mechanism, trajectories_path, strategies=STUDY_STRATEGIES,
              names=TRAJECTORIES, phis_deg=PHIS_DEG, options: Optional[StrategyOptions] = None,
              orientation=True, progress: Optional[Progress] = None):
    """
    Run every strategy on every trajectory and orientation.

    Returns ``(records, results)``: the JSON records (a list of dicts, see ``JSON_KEYS``) and
    the full :class:`RunResult` objects keyed by (trajectory, phi_deg or None, strategy).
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

def _fmt(v, digits=2, signed=False):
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
                cells = [name, f'{phi:+.0f}', label, _fmt(absolute)]
                for s in others:
                    r = rec.get((name, phi, s))
                    if r is None or r.get('refused'):
                        cells.append('refused')
                    elif r[f'eta_{key}_pct'] is None:
                        v = r['max_dxy_mm'] if key == 'dxy' else r['max_dphi_deg']
                        cells.append(f'({_fmt(v)})')
                    else:
                        cells.append(_fmt(r[f'eta_{key}_pct'], 1, signed=True))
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
            cells = [name, f'{phi:+.0f}', label, _fmt(base_p[idx]), _fmt(ours_b), resid]
            for s, pv in zip(PAPER_STRATEGIES, etas):
                r = rec.get((name, phi, s))
                if r is None or r.get('refused'):
                    ours = 'refused'
                elif r[f'eta_{key}_pct'] is None:
                    ours = f'({_fmt(r["max_dxy_mm"] if key == "dxy" else r["max_dphi_deg"])})'
                else:
                    ours = _fmt(r[f'eta_{key}_pct'], 1, signed=True)
                paper_v = f'({_fmt(pv[idx])})' if math.isinf(base_p[idx]) else \
                    _fmt(pv[idx], 1, signed=True)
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
            lines.append(f"| {r['trajectory']} | {_fmt(r['phi_deg'], 0)} | {r['strategy']} | "
                         f"refused: {r['refused']} | | | |")
            continue
        deltas = ', '.join(f'{d:+.3f}' for d in r['deltas']) if r['deltas'] else 'moving'
        lines.append(f"| {r['trajectory']} | {_fmt(r['phi_deg'], 0)} | {r['strategy']} | "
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
                             _fmt(r.get('max_gamma_mm'), 3))
            lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def write_outputs(out: pathlib.Path, records):
    """Write table.json, table.csv and table.md into ``out``."""
    out.mkdir(parents=True, exist_ok=True)

    def clean(v):
        if isinstance(v, float) and math.isinf(v):
            return 'Infinity' if v > 0 else '-Infinity'
        return v
    with open(out / 'table.json', 'w', encoding='utf-8') as fh:
        json.dump([{k: clean(v) for k, v in r.items()} for r in records], fh, indent=1)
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


# ------------------------------------------------------------------------------ CLI

def _cmd_run(args) -> int:
    mech = _mechanism(args)
    tpath = args.trajectories or config_file('trajectories.yaml')
    n = len(args.trajectory) * (len(PHIS_DEG) * len(STUDY_STRATEGIES) + 1)
    progress = Progress(n, 'rrr-study')
    t0 = time.perf_counter()
    options = StrategyOptions(homogenization=args.homogenization)
    records, results = run_study(mech, tpath, names=args.trajectory, progress=progress,
                                 options=options)
    t_study = time.perf_counter() - t0
    out = pathlib.Path(args.out)
    write_outputs(out, records)
    if not args.no_figures:
        from . import figures
        figures.make_all(mech, tpath, results, out, names=args.trajectory)
    print(f'# Study: {mech!r}\n')
    print(f'trajectories: {tpath} (reconstructions, see docs/study.md)\n')
    print('## Table II analogue (eta in %; absolute mm/deg in parentheses)\n')
    print(markdown_table(records))
    print('\n## Against the paper: eta differences per strategy column\n')
    print(eta_difference_table(records))
    print('\n## Orientation variant (Fig. 5; eta against the 3RRR at phi = 0)\n')
    for r in records:
        if r['strategy'] == 'discrete_orientation' and not r.get('refused'):
            print(f"- {r['trajectory']}: max dxy {_fmt(r['max_dxy_mm'])} mm "
                  f"({_fmt(r['eta_dxy_pct'], 1, True)} %), max dphi {_fmt(r['max_dphi_deg'])} "
                  f"deg ({_fmt(r['eta_dphi_pct'], 1, True)} %), phi per segment "
                  f"{[round(p, 1) for p in r['phis_deg']]} deg, deltas "
                  f"{[round(d, 3) for d in r['deltas']]} m")
    print(f'\nwrote {out}/table.md, table.csv, table.json'
          + ('' if args.no_figures else ' and the figures')
          + f' ({t_study:.1f} s for the runs, {time.perf_counter() - t0:.1f} s in all)')
    return 0


def _cmd_reconstruct(args) -> int:
    from . import reconstruct
    names = args.trajectory
    seeds = list(range(args.seed, args.seed + args.seeds))
    modes = args.working_mode
    runs = [(name, wm, seed) for name in names for wm in modes for seed in seeds]
    prog = Progress(len(runs) * args.maxiter, 'reconstruct')
    rows: List = []
    for n, (name, wm, seed) in enumerate(runs):
        def tick(gen, maxiter, what=f'{name} {wm} seed {seed}'):
            prog.step(f'{what} generation {gen}')
        rows.append(reconstruct.fit_triangle(name, wm, seed, maxiter=args.maxiter,
                                             progress=tick))
        prog.done = (n + 1) * args.maxiter - 1
        prog.step(f'{name} {wm} seed {seed} done')
    print('| trajectory | mode | seed | objective | vertices [m] | residuals dxy/dphi % at '
          '-40, 0, +40 deg |')
    print('|---|---|---:|---:|---|---|')
    for r in rows:
        res = '; '.join('singular' if a is None else f'{a:+.2f}/{b:+.2f}'
                        for a, b in (r.residual_pct[p] for p in reconstruct.PHIS_DEG))
        print(f'| {r.name} | {r.working_mode} | {r.seed} | {r.objective:.3g} | '
              f'{np.round(r.vertices, 5).tolist()} | {res} |')
    print('\nchosen (every finite 3RRR cell within 2 %, then the best agreement with the '
          "paper's single and discrete columns):\n")
    for name in names:
        pick = reconstruct.choose([r for r in rows if r.name == name])
        if pick is None:
            print(f'- {name}: no fit within 2 %; try more seeds (--seeds) or --maxiter')
            continue
        res, verts, score = pick
        print(f'- {name}: seed {res.seed}, {res.working_mode} mode, max residual '
              f'{reconstruct.max_residual(res):.2f} %, mean |eta difference| to the single and '
              f'discrete columns {score:.1f} points; vertices {np.round(verts, 5).tolist()}')
    return 0


def main(argv=None) -> int:
    """Entry point of ``rrr-study``; returns the exit code."""
    parser = argparse.ArgumentParser(prog='rrr-study',
                                     description=__doc__.strip().split('\n')[0])
    sub = parser.add_subparsers(dest='command')
    parser.add_argument('--mechanism', help='mechanism YAML (default: config/mechanism.yaml)')
    parser.add_argument('--trajectories', help='trajectories YAML (default: the package config)')
    parser.add_argument('--out', default='out/study', help='output folder (default out/study)')
    parser.add_argument('--trajectory', nargs='+', default=list(TRAJECTORIES),
                        help='trajectory names (default: t_I t_II t_III)')
    parser.add_argument('--no-figures', action='store_true', help='skip the PNG figures')
    parser.add_argument('--homogenization', choices=['paper', 'rigid'], default='paper',
                        help='reading of eq. 7 (default: as printed)')
    rec = sub.add_parser('reconstruct', help='refit the triangles to the 3RRR column')
    rec.add_argument('--trajectory', nargs='+', default=list(TRAJECTORIES))
    rec.add_argument('--working-mode', nargs='+', default=['right'], choices=['left', 'right'])
    rec.add_argument('--seed', type=int, default=0)
    rec.add_argument('--seeds', type=int, default=4, help='how many seeds from --seed on')
    rec.add_argument('--maxiter', type=int, default=500)
    args = parser.parse_args(argv)
    if args.command == 'reconstruct':
        return _cmd_reconstruct(args)
    return _cmd_run(args)


if __name__ == '__main__':
    sys.exit(main())
