#!/usr/bin/env python3
"""
Speed of the design optimization; prints Markdown tables.

    python benchmarks/bench_design.py [--repeat 20] [--budget 240]

1. One design scored on the paper's nine tasks: under ``single`` (target <= 50 ms), under
   ``discrete`` (the default criterion) and by the coverage of the tasks' region.
2. Scaling: one search of ``--budget`` designs under ``discrete`` with 1 and 2 local worker
   processes: wall time and evaluations per second (the results are identical, checked).

Runs BLAS single-threaded (the core's kernels do not use it; the Newton steps do).
"""

import os

for _var in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')

import argparse  # noqa: E402, I100
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from rrr_redundancy.config import config_file  # noqa: E402
from rrr_redundancy.design import (CoverageCriterion, default_region, Design,  # noqa: E402
                                   LocalMap, PAPER_DESIGN, search, TaskCriterion)
from rrr_redundancy.design.cli import paper_tasks  # noqa: E402
from rrr_redundancy.mechanism import Mechanism  # noqa: E402


def _times(fn, designs, repeat):
    out = []
    for _ in range(repeat):
        for d in designs:
            t0 = time.perf_counter()
            fn(d)
            out.append(time.perf_counter() - t0)
    return np.array(out) * 1e3


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--repeat', type=int, default=20)
    parser.add_argument('--budget', type=int, default=240)
    args = parser.parse_args(argv)
    base = Mechanism.from_yaml(config_file('mechanism.yaml'))
    tasks = paper_tasks()
    rng = np.random.default_rng(0)
    designs = [PAPER_DESIGN] + [Design.from_vector(
        (rng.uniform(-1.5, 1.5), rng.uniform(-0.3, 0.3), rng.uniform(0.2, 1.0)), (1,))
        for _ in range(4)]
    rows = [('tasks under single (9 runs)', TaskCriterion(base, tasks, 'single'), args.repeat),
            ('tasks under discrete (9 runs)', TaskCriterion(base, tasks, 'discrete'),
             max(args.repeat // 4, 1)),
            ("coverage of the tasks' region", CoverageCriterion(base, default_region(tasks)),
             max(args.repeat // 4, 1))]
    print("### One design (the paper's and 4 random ones)\n")
    print('| criterion | median [ms] | p99 [ms] | calls |')
    print('|---|---:|---:|---:|')
    for label, crit, rep in rows:
        t = _times(crit, designs, rep)
        print(f'| {label} | {np.median(t):.1f} | {np.percentile(t, 99):.1f} | {len(t)} |')
    print(f'\ntarget: single <= 50 ms: '
          f'{"met" if np.median(_times(rows[0][1], designs, 3)) <= 50 else "NOT met"}\n')
    print(f'### Scaling: a search of {args.budget} designs under discrete\n')
    print('| local workers | wall [s] | evaluations | evaluations/s |')
    print('|---:|---:|---:|---:|')
    results = []
    for workers in (1, 2):
        with LocalMap(workers) as m:
            t0 = time.perf_counter()
            res = search(rows[1][1], m, budget=args.budget, seed=0, caps=(0.4, 1.2))
            wall = time.perf_counter() - t0
        results.append(res.archive)
        print(f'| {workers} | {wall:.1f} | {res.evaluated} | {res.evaluated / wall:.1f} |')
    print(f'\nidentical results with 1 and 2 workers: {results[0] == results[1]}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
