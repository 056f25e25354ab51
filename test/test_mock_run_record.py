"""
``rrr-mock-run --record`` and ``rrr-analyze`` as a newcomer runs them: two commands, one report.

Both run as their own processes (``python -m``, the console scripts' modules) on the test
session's domain; the mock run starts the node processes and the bag recorder itself, or,
with ``--in-process``, runs them all in its own process.
"""

import os
import re
import subprocess
import sys

import pytest


def _run(args, timeout):
    env = dict(os.environ, MPLBACKEND='Agg')
    return subprocess.run([sys.executable, '-m', *args], capture_output=True, text=True,
                          timeout=timeout, env=env, stdin=subprocess.DEVNULL)


def _row(text, name):
    """Return the value cell of the Markdown table row that starts with ``name``."""
    m = re.search(r'^\| ' + re.escape(name) + r'[^|]*\| ([^|]*) \|', text, re.M)
    assert m, f'no row {name!r} in:\n{text}'
    return m.group(1)


@pytest.mark.parametrize('mode', [[], ['--in-process']], ids=['processes', 'in-process'])
def test_a_mock_run_recorded_and_analysed(tmp_path, mode):
    bag = tmp_path / 'runs' / 't_I_discrete'
    run = _run(['rrr_redundancy.testing.run_mock', *mode, '--record', str(bag), '--log-dir',
                str(tmp_path / 'logs')], 180)
    assert run.returncode == 0, run.stdout + run.stderr
    assert f'recorded: {bag}' in run.stdout
    assert sorted(os.listdir(bag)) == ['metadata.yaml', 't_I_discrete.mcap']
    out = tmp_path / 'reports'
    ana = _run(['rrr_redundancy.analysis.cli', str(bag), '--out', str(out)], 120)
    assert ana.returncode == 0, ana.stdout + ana.stderr
    report = (out / 't_I_discrete.md').read_text(encoding='utf-8')
    assert (out / 't_I_discrete_run1.png').stat().st_size > 10_000
    # the measured numbers of the report are those rrr-mock-run printed for the run
    for name in ('max translational error', 'max rotational error', 'min abs det A'):
        assert _row(report, name).split(' / ')[1] == _row(run.stdout, name).split(' / ')[1]
    assert _row(report, 'switches').split(' / ') == _row(run.stdout, 'switches').split(' / ')
    if mode:
        return
    # a bag is never written over
    again = _run(['rrr_redundancy.testing.run_mock', '--record', str(bag)], 60)
    assert again.returncode == 2
    assert again.stderr.strip() == f'rrr-mock-run: --record {bag}: exists; a bag is ' \
                                   f'written into a new directory'
