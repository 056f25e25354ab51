"""
The benchmarks' results as data: ``--json FILE`` writes them, ``--render FILE`` prints them.

Every benchmark that the docs quote builds a dict of its figures and a ``tables(figures)``
that returns its Markdown text. With ``--json`` the figures are also written to a file,
with where they come from (:func:`provenance`: the commit checked out when the benchmark
started, ``+changes`` for a tree with changes, the machine and the UTC time); with
``--render`` a file written so is printed again and nothing runs. The docs' tables of a
committed run in ``benchmarks/results/`` are that text between
``<!-- generated: benchmarks/<script>.py --render <file> -->`` and ``<!-- end generated -->``,
which test/test_docs_benchmarks.py checks.
"""

import json
import os
import subprocess
import time


def machine() -> str:
    """Return the cores and the CPU model of this machine."""
    model = ''
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as fh:
            for line in fh:
                if line.startswith('model name'):
                    model = ' '.join(line.split(':', 1)[1].split())
                    break
    except OSError:
        pass
    return f'{os.cpu_count()} cores' + (f' ({model})' if model else '')


def commit() -> str:
    """Return the short commit of this checkout, with ``+changes`` if it has any."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        rev = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=here, text=True,
                             capture_output=True, timeout=10).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--untracked-files=no'],
                               cwd=here, text=True, capture_output=True,
                               timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    return (rev or 'unknown') + ('+changes' if dirty else '')


def provenance() -> dict:
    """Return the commit, the machine and the UTC time, read now (call it at the start)."""
    return {'commit': commit(), 'machine': machine(),
            'utc': time.strftime('%Y-%m-%d %H:%M', time.gmtime())}


def add_arguments(parser):
    """Add ``--json FILE`` and ``--render FILE.json`` to a benchmark's ``parser``."""
    parser.add_argument('--json', help='also write the figures to this JSON file')
    parser.add_argument('--render', metavar='FILE.json',
                        help='print the tables of a run written by --json, and run nothing')


def render(args, tables) -> bool:
    """Print ``tables`` of the file of ``--render``, if given; return whether it was."""
    if not args.render:
        return False
    with open(args.render, encoding='utf-8') as fh:
        print(tables(json.load(fh)), end='')
    return True


def write(args, figures: dict):
    """Write ``figures`` to the file of ``--json``, if given."""
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as fh:
            json.dump(figures, fh, indent=1)
            fh.write('\n')
