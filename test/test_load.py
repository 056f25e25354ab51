"""
The load benchmark's CI versions: 30 s and 15 s at 1 kHz, every node its own process.

Runs ``benchmarks/bench_load.py --duration 30`` (the full version runs 10 minutes, see
docs/reliability.md) and checks: nothing unsafe in the audit of every actuator setpoint;
every pose setpoint got its actuator setpoint or was refused by kinematics with a reason
(nothing vanished), and refusals stay below 0.5 % (on two cores a CPU-overload episode can
delay the stream past ``max_stamp_age``: those setpoints are refused, see
docs/reliability.md); resident memory growth of each node at most 5 MB from the first to the
last window. The counters observer (no per-setpoint recording, continuous strategy): every
pose setpoint of the run is accounted for exactly. Latency is a time and is not asserted
here: on the saturated 2-core machine its median moves with the scheduler from window to
window (a fresh-clone run: 4.5, 15.6, 15.7, 34.7, 47.5, 22.4 ms, nothing lost). The report
prints it; ``bench_load.py`` over 10 minutes judges it (docs/reliability.md).
"""

import json
import os
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _bench_load(tmp_path, *args):
    """Run bench_load.py with ``args``; return (its JSON figures, a report, its exit code)."""
    if not os.environ.get('ROS_DOMAIN_ID'):
        pytest.skip('ROS_DOMAIN_ID is not set: run the node tests with scripts/run-tests.sh')
    out = tmp_path / 'load.json'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.run([sys.executable, str(ROOT / 'benchmarks' / 'bench_load.py'),
                           '--window', '5', '--json', str(out), *args],
                          env=env, capture_output=True, text=True, timeout=180)
    assert out.exists(), proc.stderr[-3000:]
    return (json.loads(out.read_text(encoding='utf-8')), proc.stdout + proc.stderr[-2000:],
            proc.returncode)


def test_thirty_seconds_at_one_kilohertz(tmp_path):
    res, report, returncode = _bench_load(tmp_path, '--duration', '30')
    assert res['audit'] == [], report
    total = sum(w['pose_setpoints'] for w in res['windows'])
    assert res['lost'] <= (res['refused'] or 0), report          # nothing vanished
    assert res['lost'] <= 0.005 * total, report
    assert all(v <= 5.0 for v in res['rss_growth_mb'].values()), report
    assert len(res['windows']) >= 6, report                      # 30 s in 5 s windows
    assert returncode in (0, 1), report           # 1: something was refused (checked above)


def test_the_counters_observer_accounts_for_every_setpoint(tmp_path):
    """``--observer counters``, continuous strategy, 15 s: the exact tally adds up."""
    res, report, returncode = _bench_load(tmp_path, '--duration', '15', '--observer',
                                          'counters', '--strategy', 'continuous')
    acc = res['accounts']
    assert acc['pose_setpoints'] >= 10_000, report       # 1 kHz for 15 s, warm-up included
    assert acc['vanished_before_kinematics'] == 0, report
    assert acc['vanished_before_driver'] == 0, report
    assert acc['not_published_by_kinematics'] <= acc['kinematics_refusals'], report
    assert res['lost'] == acc['not_published_by_kinematics'], report
    assert res['lost'] <= 0.005 * acc['pose_setpoints'], report
    assert returncode in (0, 1), report
