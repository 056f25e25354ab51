"""
rrr-analyze: analyse recorded runs (rosbag2 bags with MCAP storage) into the paper's metrics.

    rrr-analyze BAG [BAG ...] [--out DIR]

For each bag: ``DIR/<bag>.md`` (the report) and ``DIR/<bag>_run<k>.png`` (the Fig. 4
analogue of each run; a second bag of the same name gets ``<bag>_2``); with several bags,
``DIR/comparison.md`` sets all runs side by side (Table II from measurements). The reports
are also printed. Exit status 0 when every bag was read and had at least one run, 1 when one
had none, 2 when a path is not a bag (one line on stderr) or the options are wrong.
"""

from __future__ import annotations

import argparse
import os
import sys


def parse(argv=None):
    """Parse the command line."""
    p = argparse.ArgumentParser(prog='rrr-analyze', description=__doc__.split('\n\n')[0])
    p.add_argument('bags', nargs='+', metavar='BAG', help='bag directory or .mcap file')
    p.add_argument('--out', default='.', help='directory for the reports and figures')
    return p.parse_args(argv)


def _stem(path: str) -> str:
    return os.path.basename(os.path.normpath(path)).replace('.mcap', '') or 'bag'


def main(argv=None, out=sys.stdout) -> int:
    """Analyse the bags; write and print the reports (console script rrr-analyze)."""
    args = parse(argv)
    try:
        from .bag import read_bag
        from .report import comparison, figure, markdown
        from .run import analyze_bag, BagError
    except ImportError as exc:           # the bags extra of the package is not installed
        print(f'rrr-analyze: {exc} (pip install mcap mcap-ros2-support matplotlib)',
              file=sys.stderr)
        return 2
    analyses = []
    for path in args.bags:
        try:
            analyses.append(analyze_bag(path, read_bag(path)))
        except BagError as exc:
            print(f'rrr-analyze: {exc}', file=sys.stderr)
            return 2
    os.makedirs(args.out, exist_ok=True)
    status = 0
    stems = []
    for a in analyses:
        stem, k = _stem(a.path), 2
        while stem in stems:                 # two bags of one name: reports side by side
            stem, k = f'{_stem(a.path)}_{k}', k + 1
        stems.append(stem)
        figs = []
        for run in a.runs:
            name = f'{stem}_run{run.index}.png'
            figure(run, os.path.join(args.out, name), f'{stem}, run {run.index}: '
                   f'{run.strategy}')
            figs.append(name)
        text = markdown(a, figs)
        with open(os.path.join(args.out, f'{stem}.md'), 'w', encoding='utf-8') as f:
            f.write(text + '\n')
        print(text, file=out)
        if not a.runs:
            status = 1
    if len(analyses) > 1:
        table = comparison(analyses)
        with open(os.path.join(args.out, 'comparison.md'), 'w', encoding='utf-8') as f:
            f.write('# Comparison of the runs\n\n' + table + '\n')
        print('\n## Comparison\n\n' + table, file=out)
    return status


if __name__ == '__main__':
    raise SystemExit(main())
