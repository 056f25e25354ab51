"""The accuracy report (rrr-accuracy-report)."""

import re
import subprocess
import sys

from rrr_redundancy.study import report


def test_report_prints_workspace_and_pose_tables(capsys):
    assert report.main(['--grid', '0.02']) == 0
    out = capsys.readouterr().out
    assert '## Workspace' in out and '## Sample poses' in out
    # one row per (phi, delta) of the workspace table and one per sample pose
    rows = [ln for ln in out.splitlines() if ln.startswith('|') and '---' not in ln]
    assert len(rows) == 2 + 9 + len(report.SAMPLE_POSES)
    # centre of the workspace: |det A| = 0.4545 at delta = 0
    assert re.search(r'\(0\.600, 0\.346, \+0\) \| +0\.4545 \|', out)


def test_report_runs_as_a_module_and_refuses_a_bad_grid():
    done = subprocess.run([sys.executable, '-m', 'rrr_redundancy.study.report', '--grid', '-1'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and '--grid must be positive' in done.stderr
