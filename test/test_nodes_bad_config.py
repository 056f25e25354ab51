"""
Bad configuration, parameters and commands, sent from another process (this one).

The whole suite runs (planner, manager, kinematics, mock driver, each its own process). Each
case: the reason in the parameter or service response, the node keeps running, and the
actuator trajectory in effect during the last run passes the audit, sample by sample.
"""

import math
import subprocess
import sys

from conftest import close_session, make_session, start_suite
import pytest

DURATION = 0.6
BAD_TRAJECTORIES = {
    'missing_key': ('trajectories:\n  t_I:\n    phi: 0.0\n', 'missing key'),
    'wrong_type': ('trajectories:\n  t_I:\n    vertices: "three corners"\n', 'vertices'),
    'crossing': ('trajectories:\n  t_I:\n    vertices: [[0.3, 0.3], [0.6, 0.6], [0.6, 0.3], '
                 '[0.3, 0.6]]\n', 'crosses itself'),
    'outside': ('trajectories:\n  t_I:\n    vertices: [[0.3, 0.3], [1.8, 0.3], [0.5, 0.8]]\n',
                'leaves the workspace'),
    'not_yaml': ('trajectories: [unclosed\n', 'not valid YAML'),
    'absent_file': (None, 'No such file'),
}


@pytest.fixture(scope='module')
def suite(ros_context, process_group):
    """Start the four nodes; yield the session (recording commands all along)."""
    traj = start_suite(process_group, DURATION)
    session = make_session(ros_context, process_group, name='bad_config_monitor',
                           record_commands=True)
    session.traj = traj
    try:
        session.wait_ready(timeout=30.0)
        yield session
    finally:
        close_session(session)


@pytest.mark.parametrize('case', list(BAD_TRAJECTORIES))
def test_bad_trajectory_file_is_refused(suite, tmp_path, case):
    session = suite
    text, words = BAD_TRAJECTORIES[case]
    path = tmp_path / f'{case}.yaml'
    if text is not None:
        path.write_text(text, encoding='utf-8')
    res = session.set_parameters('trajectory_planner', {'trajectories_file': str(path)})
    assert len(res) == 1 and not res[0][0], res
    assert words in res[0][1], res
    session.spin_for(0.1)
    session.check()
    assert session.mon.planner_state == 'idle'


@pytest.mark.parametrize('node, values, words', [
    ('trajectory_planner', {'publish_rate_hz': 'fast'}, 'type'),
    ('trajectory_planner', {'publish_rate_hz': 1e6}, 'publish_rate_hz'),
    ('trajectory_planner', {'phi': math.nan}, 'phi'),
    ('kinematics', {'det_hard': -1.0}, 'det_hard'),
    ('kinematics', {'v_max': [1.0, 2.0, 3.0]}, 'v_max'),
    ('kinematics', {'theta_min': 'low'}, 'type'),
    ('redundancy_manager', {'strategy': 'teleport'}, 'teleport'),
    ('redundancy_manager', {'strategy': 3}, 'type'),
    ('redundancy_manager', {'v_max': 5.0}, 'read-only'),
    ('mock_driver', {'fault_stuck_joint': 'theta_9'}, 'theta_9'),
])
def test_bad_parameter_is_refused_with_a_reason(suite, node, values, words):
    session = suite
    res = session.set_parameters(node, values)
    assert len(res) == 1 and not res[0][0], res
    assert words in res[0][1].replace('read_only', 'read-only').replace('readonly',
                                                                        'read-only') or \
        words == 'type' and 'type' in res[0][1].lower(), res
    session.spin_for(0.05)
    session.check()


def test_commands_during_a_run(suite):
    """Start while running, hold while holding, a strategy change during a reconfiguration."""
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    from rrr_redundancy.runtime.summary import analyze
    from rrr_redundancy.actuator import DeltaActuator
    session = suite
    answers = {}

    def during(s):
        s.spin_until(lambda: (s.mon.manager_state or '').startswith('reconfiguring'), 10.0,
                     'a reconfiguration')
        answers['strategy'] = s.set_parameters('redundancy_manager', {'strategy': 'single'})
        answers['pending'] = s.mon.manager_state
        answers['start'] = s.start()
        s.spin_until(lambda: (s.mon.planner_state or '').startswith('running'), 10.0,
                     'running')
        answers['start_running'] = s.start()
        answers['hold'] = s.hold(True)
        answers['hold_again'] = s.hold(True)
        s.spin_for(0.3)
        answers['resume'] = s.hold(False)
        answers['resume_again'] = s.hold(False)

    rec = session.run(timeout=30.0, during=during)
    assert answers['strategy'] == [(True, '')]
    session.spin_until(lambda: 'strategy=single' in (session.mon.manager_state or ''), 5.0,
                       'the change at the next vertex')
    for key in ('start', 'start_running'):
        ok, msg = answers[key]
        assert not ok and 'cannot start' in msg, (key, msg)
    assert answers['hold'][0] and not answers['hold_again'][0]
    assert 'already held' in answers['hold_again'][1]
    assert answers['resume'][0] and not answers['resume_again'][0]
    assert 'not held' in answers['resume_again'][1]
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    summary = analyze(rec, mech, DeltaActuator.for_mechanism(mech), session.traj.vertex_times)
    assert summary.completed
    for w in summary.windows:
        assert w.pose_spread <= 1e-9 and w.within_limits and w.settled_at_start, w
    session.set_parameters('redundancy_manager', {'strategy': 'discrete'})


def test_nothing_unsafe_was_commanded(suite):
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    from rrr_redundancy.runtime.audit import audit_commands
    session = suite
    rec = session.mon.rec                         # the last run, rebuilt as in effect
    cmds = [(int(t), *q) for t, q in zip(rec.commands.t_ns, rec.commands.values)]
    assert len(cmds) > 500
    # every pose sent for a stamp: a change that reached kinematics within its lead leaves
    # the samples before the lead on the trajectory it replaced (as the controller has them)
    poses = {}
    for tt, vv in rec.task_chunks:
        for t, v in zip(tt.tolist(), vv[:, :3].tolist()):
            poses.setdefault(int(t), []).append(tuple(v))
    bad = audit_commands(cmds, Mechanism.from_yaml(config_file('mechanism.yaml')), 2e-3,
                         [(-2 * math.pi, 2 * math.pi)] * 3, [20.0, 20.0, 20.0, 3.0], 5e-3,
                         0.1, poses=poses)
    assert bad == []
    session.check()


@pytest.mark.parametrize('node, text, override, words', [
    ('kinematics', 'geometry: {}\n', None, 'mech.yaml'),
    ('kinematics', '[1, 2\n', None, 'mech.yaml'),
    ('redundancy_manager', 'geometry: {}\n', None, 'mech.yaml'),
    ('kinematics', None, 'det_hard:=fast', "expecting type 'DOUBLE'"),
    ('mock_driver', None, 'update_rate_hz:=1e9', 'out of range'),
    ('trajectory_planner', None, 'trajectory:=t_IV', "no trajectory named ['t_IV']"),
    ('hardware_interface', None, "joints:=['j1', 'j2', 'j3', ' ']", 'needs the 4 distinct'),
])
def test_bad_start_up_configuration_stops_the_node_with_a_message(tmp_path, node, text,
                                                                  override, words):
    """A node started on a malformed mechanism YAML or parameter exits 2 naming it."""
    import os
    args = []
    if text is not None:
        path = tmp_path / 'mech.yaml'
        path.write_text(text, encoding='utf-8')
        args = ['-p', f'mechanism_file:={path}']
    if override is not None:
        args = ['-p', override]
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.run([sys.executable, '-m', f'rrr_redundancy.nodes.{node}',
                           '--ros-args', *args], env=env, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert words in proc.stderr and 'Traceback' not in proc.stderr, proc.stderr[-2000:]


PARAMS_FILES = {
    'malformed': ('{node}:\n  ros__parameters:\n    x: [1, 2\n', 'not valid YAML'),
    'unknown_node': ('{node}_typo:\n  ros__parameters:\n    x: 1\n', 'unknown node name'),
    'missing': (None, 'No such file'),
}


@pytest.mark.parametrize('case', list(PARAMS_FILES))
@pytest.mark.parametrize('node', ['trajectory_planner', 'redundancy_manager', 'kinematics',
                                  'mock_driver', 'hardware_interface', 'visualizer'])
def test_a_bad_params_file_stops_every_node_with_one_line(tmp_path, node, case):
    """A bad file: rcl would report it in several lines, or ignore an unknown node name."""
    import os
    text, words = PARAMS_FILES[case]
    path = tmp_path / 'params.yaml'
    if text is not None:
        path.write_text(text.format(node=node), encoding='utf-8')
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.run([sys.executable, '-m', f'rrr_redundancy.nodes.{node}',
                           '--ros-args', '--params-file', str(path)], env=env,
                          capture_output=True, text=True, timeout=60)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert len(lines) == 1 and words in lines[0] and str(path) in lines[0], proc.stderr
