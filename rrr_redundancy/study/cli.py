"""
``rrr-study``: the study's command line (``python -m rrr_redundancy.study`` too).

``rrr-study`` runs the study of :mod:`.table`, prints the Table II analogue as Markdown, and
writes ``table.csv``, ``table.json``, ``table.md`` and the figures ``fig3_workspace.png``,
``fig4_t_I_phi0.png`` and ``fig5_orientation.png`` into the output folder. Subcommands:

* ``reconstruct`` reruns the fit of the triangles to the 3RRR column (:mod:`.reconstruct`),
  prints its residuals and, with ``--family-out``, writes the fitted families;
* ``readings`` scores the readings of strategy 3 against Table II (:mod:`.readings`);
* ``montecarlo`` checks the first-order error model by forward kinematics (:mod:`.montecarlo`);
* ``sensitivity`` reruns Table II with its assumptions changed (:mod:`.sensitivity`).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time
from typing import List

import numpy as np

from . import montecarlo, readings, reconstruct, sensitivity
from .paper import PHIS_DEG, TRAJECTORIES
from .table import (eta_difference_table, fmt, json_ready, markdown_table, run_study,
                    STUDY_STRATEGIES, write_outputs)
from ..config import config_file
from ..mechanism import Mechanism
from ..strategies import StrategyOptions
from ..trajectories import load_trajectories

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
    if args.family_out:
        configured = load_trajectories(args.trajectories or config_file('trajectories.yaml'))
        families = {name: reconstruct.family_members(
            [r for r in rows if r.name == name and r.working_mode == modes[0]])
            for name in names}
        header = FAMILY_HEADER.format(mode=modes[0], seeds=args.seeds, maxiter=args.maxiter)
        pathlib.Path(args.family_out).write_text(reconstruct.family_yaml(
            families, {n: t.vertices[:-1] for n, t in configured.items()}, header))
        print(f'\nwrote {args.family_out}: ' + ', '.join(
            f'{n} {len(m)} member(s)' for n, m in families.items()))
    return 0


FAMILY_HEADER = """The fitted families of the reconstructed trajectories: every triangle that
`rrr-study reconstruct` found with every finite 3RRR cell of Table II within 2 % (and t_II
singular at -40 deg), all-{mode} working mode, {seeds} seeds per trajectory, maxiter {maxiter}.
Near-identical fits (within 2 mm, up to the start vertex) are one member. `rrr-study
sensitivity` reruns Table II on each member (docs/study.md). Regenerate with
`rrr-study reconstruct --seeds {seeds} --family-out config/trajectory_family.yaml`."""


def _cmd_readings(args) -> int:
    mech = _mechanism(args)
    tpath = args.trajectories or config_file('trajectories.yaml')
    gamma_max = None if args.gamma_max_mm is None else args.gamma_max_mm * 1e-3
    records = readings.score_readings(mech, tpath, names=args.trajectory, det_min=args.det_min,
                                      gamma_max=gamma_max)
    print(readings.readings_table(records) + '\n')
    print(readings.case_table(records))
    best = readings.best_reading(records)
    print(f"\nbest: on_demand_trigger={best['on_demand_trigger']!r}, "
          f"on_demand_target={best['on_demand_target']!r}")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'readings.json').write_text(json.dumps(json_ready(records), indent=1))
    print(f'wrote {out}/readings.json')
    return 0


def _cmd_sensitivity(args) -> int:
    from .sensitivity_figures import sensitivity_figures   # matplotlib: only here
    from .sensitivity_tables import markdown

    mech = _mechanism(args)
    tpath = args.trajectories or config_file('trajectories.yaml')
    family = args.family or config_file('trajectory_family.yaml')
    t0 = time.perf_counter()
    results = sensitivity.run_sensitivity(mech, tpath, sweeps=args.sweep,
                                          names=args.trajectory, family_path=family,
                                          workers=args.workers)
    elapsed = time.perf_counter() - t0
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'sensitivity.json').write_text(json.dumps(json_ready(results), indent=1))
    text = markdown(results)
    (out / 'sensitivity.md').write_text(text)
    written = [] if args.no_figures else sensitivity_figures(results, out)
    print(text)
    print(f'wrote {out}/sensitivity.json, sensitivity.md' +
          ''.join(f', {p.name}' for p in written) + f' ({elapsed:.1f} s for the sweeps)')
    return 0


def _common(parser, defaults=True):
    """Add the options every command takes; without defaults for the subcommands' copies."""
    def d(value):
        return value if defaults else argparse.SUPPRESS
    parser.add_argument('--mechanism', default=d(None),
                        help='mechanism YAML (default: config/mechanism.yaml)')
    parser.add_argument('--trajectories', default=d(None),
                        help='trajectories YAML (default: the package config)')
    parser.add_argument('--out', default=d('out/study'),
                        help='output folder (default out/study)')
    parser.add_argument('--trajectory', nargs='+', default=d(list(TRAJECTORIES)),
                        help='trajectory names (default: t_I t_II t_III)')
    parser.add_argument('--no-figures', action='store_true', default=d(False),
                        help='skip the PNG figures')


def main(argv=None) -> int:
    """Entry point of ``rrr-study``; returns the exit code."""
    parser = argparse.ArgumentParser(
        prog='rrr-study', description='The study of Kotlarski et al., ICRA 2010: Table II, '
        'Figs. 3 to 5, and the experiments on its claims.')
    _common(parser)
    parser.add_argument('--homogenization', choices=['paper', 'rigid'], default='paper',
                        help='reading of eq. 7 (default: as printed)')
    common = argparse.ArgumentParser(add_help=False)
    _common(common, defaults=False)      # given after the subcommand, they win
    sub = parser.add_subparsers(dest='command')
    rec = sub.add_parser('reconstruct', parents=[common],
                         help='refit the triangles to the 3RRR column')
    rec.add_argument('--working-mode', nargs='+', default=['right'], choices=['left', 'right'])
    rec.add_argument('--seed', type=int, default=0)
    rec.add_argument('--seeds', type=int, default=4, help='how many seeds from --seed on')
    rec.add_argument('--maxiter', type=int, default=500)
    rec.add_argument('--family-out', help='write the fitted families (YAML) to this file')
    rd = sub.add_parser('readings', parents=[common],
                        help="score strategy 3's readings against Table II")
    rd.add_argument('--det-min', type=float, help='lambda_1,min on |det A| (default 0.01)')
    rd.add_argument('--gamma-max-mm', type=float, help='lambda_2,max on gamma, mm (default 0.75)')
    mc = sub.add_parser('montecarlo', parents=[common],
                        help='check the first-order error model (eq. 5)')
    montecarlo.add_arguments(mc)
    sens = sub.add_parser('sensitivity', parents=[common],
                          help='Table II with its assumptions changed')
    sens.add_argument('--sweep', nargs='+', default=list(sensitivity.SWEEPS),
                      choices=list(sensitivity.SWEEPS), help='the sweeps (default: all)')
    sens.add_argument('--family', help='families YAML (default: config/trajectory_family.yaml)')
    sens.add_argument('--workers', type=int, help='processes (default: all local cores)')
    args = parser.parse_args(argv)
    commands = {'reconstruct': _cmd_reconstruct, 'readings': _cmd_readings,
                'montecarlo': montecarlo.command, 'sensitivity': _cmd_sensitivity}
    if args.command is not None and args.homogenization != 'paper':
        parser.error(f'--homogenization {args.homogenization} applies to the Table II run '
                     f'only, not to {args.command}')
    if args.command == 'reconstruct' and args.mechanism:
        parser.error("reconstruct fits the paper's Table I geometry (Mechanism.paper()); "
                     '--mechanism does not apply')
    return commands.get(args.command, _cmd_run)(args)
