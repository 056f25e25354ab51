#!/usr/bin/env python3
"""
Speed of the strategies and the study; prints a Markdown table.

    python benchmarks/bench_strategies.py [--repeat 20] [--no-study]

1. One segment's delta optimization (coarse scan + Brent over 101 poses), as the redundancy
   manager does it online at a vertex, alone and with the safe-interval check at the vertex;
   over every segment of t_I, t_II, t_III at -40, 0, 40 deg (target <= 20 ms).
2. Planning time per strategy (median over the 9 trajectory x orientation problems).
3. The whole study (``rrr-study``) with and without the figures (target <= 60 s).
"""

import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from rrr_redundancy import study  # noqa: E402
from rrr_redundancy.config import config_file  # noqa: E402
from rrr_redundancy.mechanism import Mechanism  # noqa: E402
from rrr_redundancy.strategies import get_strategy, Problem, STRATEGIES  # noqa: E402
from rrr_redundancy.trajectories import load_trajectories  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--repeat', type=int, default=20)
    parser.add_argument('--no-study', action='store_true')
    args = parser.parse_args(argv)
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    trajs = load_trajectories(config_file('trajectories.yaml'))
    problems = [Problem(mech, t.with_phi(math.radians(p)))
                for t in trajs.values() for p in (-40.0, 0.0, 40.0)]
    seg_times, vertex_times = [], []
    for pb in problems:
        lo, hi = pb.stroke
        plan = get_strategy('discrete').plan(pb)
        for k in range(len(pb.trajectory.segments)):
            current = plan.segments[max(k - 1, 0)].delta_start   # delta arriving at vertex k
            for _ in range(args.repeat):
                pb._segment_poses.clear()
                t0 = time.perf_counter()
                pb.optimize_segment(k, lo, hi)
                seg_times.append(time.perf_counter() - t0)
                pb._segment_poses.clear()
                t0 = time.perf_counter()
                a, b = pb.safe_interval(pb.trajectory.vertex_pose(k), current)
                pb.optimize_segment(k, a, b)
                vertex_times.append(time.perf_counter() - t0)
    seg = np.array(seg_times) * 1e3
    ver = np.array(vertex_times) * 1e3
    print('## Strategy benchmark\n')
    print(f"### one segment's delta optimization ({len(seg)} runs over 27 segments)\n")
    print('| what | median [ms] | p95 [ms] | max [ms] |')
    print('|---|---:|---:|---:|')
    for name, v in (('optimize_segment (scan 41 + Brent, 101 poses)', seg),
                    ('safe interval at the vertex + optimize_segment', ver)):
        print(f'| {name} | {np.median(v):.2f} | {np.percentile(v, 95):.2f} | {v.max():.2f} |')
    print('\n### planning time per strategy (median over the 9 problems, fresh problem)\n')
    print('| strategy | median [ms] | max [ms] |')
    print('|---|---:|---:|')
    for name in STRATEGIES:
        ts = []
        for pb in problems:
            fresh = Problem(mech, pb.trajectory)
            t0 = time.perf_counter()
            try:
                get_strategy(name).plan(fresh)
            except ValueError:
                continue
            ts.append(time.perf_counter() - t0)
        ts = np.array(ts) * 1e3
        print(f'| {name} | {np.median(ts):.1f} | {ts.max():.1f} |')
    if not args.no_study:
        print('\n### the whole study\n')
        print('| run | wall time [s] |')
        print('|---|---:|')
        devnull = open(os.devnull, 'w')
        for label, extra in (('rrr-study --no-figures', ['--no-figures']),
                             ('rrr-study (with the figures)', [])):
            with tempfile.TemporaryDirectory() as out:
                saved, sys.stdout = sys.stdout, devnull
                saved_err, sys.stderr = sys.stderr, devnull
                t0 = time.perf_counter()
                try:
                    study.main(['--out', out] + extra)
                finally:
                    sys.stdout, sys.stderr = saved, saved_err
                print(f'| {label} | {time.perf_counter() - t0:.1f} |')
        devnull.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
