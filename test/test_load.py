"""
The node benchmark's CI version: 30 s of back-to-back runs, every node its own process.

Runs ``benchmarks/bench_nodes.py --seconds 30`` (the soak runs it for 10 minutes, see
docs/reliability.md) and allows no loss at all: no fault, nothing refused by the manager,
kinematics or the mock, every trajectory published reached its subscriber, no sample dropped
as already past, the mock never beyond its actuator limits. It bounds the lead time: its p1
above zero (at most one trajectory in a hundred arrives at the mock after its first point;
the soak counts them, docs/reliability.md), and the resident memory of each node: at most
5 MB of growth over the loop and 3 MB per minute (the soak grows 0.1 MB per minute, 0.6 MB
in its first minute; keeping one 1.5 s trajectory of every run, 144 kB of samples, would be
4 MB per minute). CPU is a figure, printed, not asserted: it is the benchmark's to judge
(docs/nodes.md).
"""

import json
import os
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_thirty_seconds_back_to_back_lose_nothing(tmp_path):
    if not os.environ.get('ROS_DOMAIN_ID'):
        pytest.skip('ROS_DOMAIN_ID is not set: run the node tests with scripts/run-tests.sh')
    out = tmp_path / 'nodes.json'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.run([sys.executable, str(ROOT / 'benchmarks' / 'bench_nodes.py'),
                           '--seconds', '30', '--json', str(out)], cwd=ROOT / 'benchmarks',
                          env=env, capture_output=True, text=True, timeout=240)
    report = proc.stdout + proc.stderr[-3000:]
    assert proc.returncode == 0 and out.exists(), report
    res = json.loads(out.read_text(encoding='utf-8'))
    assert res['runs'] >= 5 and res['faults'] == 0, report
    assert res['refused'] == {'manager': 0, 'kinematics': 0, 'mock': 0}, report
    assert res['not_received'] == {'kinematics': 0, 'mock': 0}, report
    assert res['dropped_samples'] == 0, report
    assert res['limit_events'] == 0, report
    nodes = ('trajectory_planner', 'redundancy_manager', 'kinematics', 'mock_driver')
    assert all(res['rss_growth_mb'][n] <= 5.0 for n in nodes), report
    assert all(res['rss_growth_mb_per_minute'][n] <= 3.0 for n in nodes), report
    assert res['lead_ms']['p1'] > 0.0, report
