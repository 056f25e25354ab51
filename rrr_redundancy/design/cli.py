"""
``rrr-design``: the design optimization of the redundant actuator from the command line.

    rrr-design --out DIR [--budget N] [--seed S] [--scheduler ADDRESS] [--workers N]
               [--criterion tasks|coverage] [--strategy discrete] [--metric max_gamma|mean_eta]
               [--tasks FILE] [--chains 1 [2 3 12 ...]] [--caps 0.1 0.2 ...]
               [--clearance 0.05] [--no-figures]

Writes ``DIR/design.json`` (see :meth:`.search.DesignResult.record`), ``design_front.png``
and ``design_coverage.png``, and prints a summary. Exit status 0 when the search ran (also
when no design meets the criterion: the JSON says so), 2 on bad options.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys

from .criteria import CoverageCriterion, default_region, TaskCriterion
from .executors import make_mapper
from .search import CAPS, search
from .space import CLEARANCE, PAPER_DESIGN
from ..config import config_file
from ..mechanism import Mechanism
from ..trajectories import load_trajectories

__all__ = ['main', 'paper_tasks']

#: the orientations of the paper's tasks (deg)
PHIS_DEG = (-40.0, 0.0, 40.0)


def paper_tasks(path=None):
    """Return the paper's nine tasks: t_I, t_II, t_III at -40, 0 and 40 deg."""
    trajs = load_trajectories(path or config_file('trajectories.yaml'),
                              names=['t_I', 't_II', 't_III'])
    return [t.with_phi(math.radians(p)) for t in trajs.values() for p in PHIS_DEG]


def _chain_set(text):
    try:
        chains = tuple(int(c) for c in text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'chains: digits 1 to 3 such as 1 or 12, got '
                                         f'{text!r}') from None
    if not chains or len(set(chains)) != len(chains) or any(c not in (1, 2, 3) for c in chains):
        raise argparse.ArgumentTypeError(f'chains: 1 to 3 different digits of 1, 2, 3, got '
                                         f'{text!r}')
    return chains


def _parser():
    p = argparse.ArgumentParser(prog='rrr-design', description=(
        'Design optimization of the redundant actuator: rail direction, stroke and chains.'))
    p.add_argument('--out', default='out/design', help='output folder (default out/design)')
    p.add_argument('--budget', type=int, default=2000, help='designs to evaluate (default 2000)')
    p.add_argument('--seed', type=int, default=0, help='seed of the search (default 0)')
    p.add_argument('--scheduler', help='address of a Dask distributed scheduler '
                   '(default: the local cores)')
    p.add_argument('--workers', type=int, help='local worker processes (default: all cores)')
    p.add_argument('--criterion', choices=['tasks', 'coverage'], default='tasks')
    p.add_argument('--strategy', default='discrete', help='strategy of the tasks criterion')
    p.add_argument('--metric', choices=list(TaskCriterion.METRICS), default='max_gamma')
    p.add_argument('--tasks', help="trajectories YAML (default: the paper's t_I, t_II, t_III "
                   'at -40, 0, 40 deg); a file is used as it is, phi included')
    p.add_argument('--mechanism', help='mechanism YAML (default: config/mechanism.yaml)')
    p.add_argument('--chains', nargs='+', type=_chain_set, default=[(1,)],
                   help='chain sets to search, e.g. 1 2 3 12 (default 1)')
    p.add_argument('--caps', nargs='+', type=float, default=list(CAPS),
                   help='caps on the stroke length, m (default ' +
                   ' '.join(f'{c:g}' for c in CAPS) + ')')
    p.add_argument('--gamma-max-mm', type=float, default=1.0,
                   help='coverage: largest gamma served well, mm (default 1)')
    p.add_argument('--det-min', type=float, default=0.01,
                   help='coverage: smallest abs det A served (default 0.01)')
    p.add_argument('--clearance', type=float, default=CLEARANCE,
                   help='least distance of a rail from the region the end-effector works in, '
                   f'm (default {CLEARANCE:g}; 0: none)')
    p.add_argument('--no-figures', action='store_true', help='skip the PNG figures')
    return p


def main(argv=None) -> int:
    """Entry point of ``rrr-design``; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        base = Mechanism.from_yaml(args.mechanism or config_file('mechanism.yaml'))
        tasks = (list(load_trajectories(args.tasks).values()) if args.tasks else
                 paper_tasks())
        coverage = CoverageCriterion(base, default_region(tasks), det_min=args.det_min,
                                     gamma_max=args.gamma_max_mm * 1e-3,
                                     clearance=args.clearance)
        if args.criterion == 'coverage':
            criterion = coverage
        else:
            if any(len(c) != 1 for c in args.chains):
                raise ValueError('--chains: the tasks criterion plans one rail (the strategies '
                                 'handle one); use --criterion coverage for 2 or 3 rails')
            criterion = TaskCriterion(base, tasks, args.strategy, args.metric,
                                      clearance=args.clearance)
        mapper = make_mapper(args.workers, args.scheduler)
    except (ValueError, OSError) as exc:
        print(f'rrr-design: {exc}', file=sys.stderr)
        return 2
    try:
        with mapper:
            result = search(criterion, mapper, args.budget, args.seed, args.chains, args.caps)
    except ValueError as exc:
        print(f'rrr-design: {exc}', file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    record = result.record()
    record['run'] = {'scheduler': args.scheduler, 'workers': args.workers,
                     'evaluations_per_s': result.evaluated / max(result.seconds, 1e-9)}
    (out / 'design.json').write_text(json.dumps(record, indent=1))
    written = []
    if not args.no_figures:
        from .figures import write_figures       # matplotlib: only when figures are drawn
        written = write_figures(result, coverage, out)
    best, value = result.best
    print(f'# rrr-design: {result.evaluated} designs, criterion {result.criterion}, '
          f'{result.seconds:.1f} s\n')
    print(f'- paper design ({PAPER_DESIGN}): {result.paper[1]:.4g}')
    if result.feasible:
        print(f'- best ({best}): {value:.4g}')
        print(f'- Pareto front: {len(result.pareto)} designs from '
              f'{result.pareto[0][0].length:.3f} m ({result.pareto[0][1]:.4g}) to '
              f'{result.pareto[-1][0].length:.3f} m ({result.pareto[-1][1]:.4g})')
    else:
        print(f'- {result.message}')
    print(f'\nwrote {out / "design.json"}' + ''.join(f', {p.name}' for p in written))
    return 0
