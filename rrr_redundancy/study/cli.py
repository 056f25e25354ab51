"""
``rrr-study``: the study's command line (``python -m rrr_redundancy.study`` too).

``rrr-study`` runs the study of :mod:`.table`, prints the Table II analogue as Markdown, and
writes ``table.csv``, ``table.json``, ``table.md`` and the figures ``fig3_workspace.png``,
``fig4_t_I_phi0.png`` and ``fig5_orientation.png`` into the output folder.
``rrr-study reconstruct`` reruns the fit of the triangles to the 3RRR column (see
:mod:`.reconstruct`) and prints its residuals.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time
from typing import List

import numpy as np

from . import reconstruct
from .paper import PHIS_DEG, TRAJECTORIES
from .table import (eta_difference_table, fmt, markdown_table, run_study, STUDY_STRATEGIES,
                    write_outputs)
from ..config import config_file
from ..mechanism import Mechanism
from ..strategies import StrategyOptions

__all__ = ['Progress', 'main']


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
        from . import figures           # matplotlib: only when figures are drawn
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
            print(f"- {r['trajectory']}: max dxy {fmt(r['max_dxy_mm'])} mm "
                  f"({fmt(r['eta_dxy_pct'], 1, True)} %), max dphi {fmt(r['max_dphi_deg'])} "
                  f"deg ({fmt(r['eta_dphi_pct'], 1, True)} %), phi per segment "
                  f"{[round(p, 1) for p in r['phis_deg']]} deg, deltas "
                  f"{[round(d, 3) for d in r['deltas']]} m")
    print(f'\nwrote {out}/table.md, table.csv, table.json'
          + ('' if args.no_figures else ' and the figures')
          + f' ({t_study:.1f} s for the runs, {time.perf_counter() - t0:.1f} s in all)')
    return 0


def _cmd_reconstruct(args) -> int:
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
    parser = argparse.ArgumentParser(
        prog='rrr-study', description='The study of Kotlarski et al., ICRA 2010: Table II, '
        'Figs. 3 to 5.')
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
