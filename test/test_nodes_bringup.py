"""The all-in-one executable (rrr_bringup) runs a trajectory; the launch files compile."""

import ast
from pathlib import Path

from conftest import close_session, make_session
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize('name', ['mock.launch.py', 'testbed.launch.py'])
def test_launch_files_compile(name):
    path = ROOT / 'launch' / name
    src = path.read_text(encoding='utf-8')
    tree = ast.parse(src, filename=str(path))
    compile(tree, str(path), 'exec')
    funcs = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert [f.name for f in funcs] == ['generate_launch_description']
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert not top, 'launch/launch_ros must be imported inside generate_launch_description'


def test_all_in_one_runs_a_trajectory(ros_context, process_group):
    import sys
    cmd_args = ['-p', 'duration:=0.6', '-p', 'rate_hz:=200.0']
    process_group.procs.append(__import__('subprocess').Popen(
        [sys.executable, '-m', 'rrr_redundancy.nodes.bringup', '--ros-args', *cmd_args],
        env=process_group.env, stdin=__import__('subprocess').DEVNULL,
        stdout=__import__('subprocess').DEVNULL, stderr=__import__('subprocess').DEVNULL,
        start_new_session=True))
    process_group.names.append('rrr_bringup')
    session = make_session(ros_context, process_group, 'bringup_monitor')
    try:
        session.wait_ready(timeout=30.0)
        rec = session.run(timeout=30.0)
        assert any(s[1] == 'done' for s in rec.planner_states)
        assert 'strategy=discrete' in session.mon.manager_state
        assert session.mon.manager_state.startswith('done')
        assert len(rec.measured) > 50
    finally:
        close_session(session)
