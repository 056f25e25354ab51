"""
Two complete suites in two namespaces on one domain at the same time, without crosstalk.

Each suite (planner, manager, kinematics, mock) runs as four processes with ``-r
__ns:=/bed_a`` or ``/bed_b``; every topic and service of the nodes is relative, so each
suite talks only to itself. Each is watched by a monitor in its own namespace.
"""

from conftest import _require_ros_env, start_suite
import numpy as np
import pytest

DURATION = 1.5
NAMESPACES = ('/bed_a', '/bed_b')
#: what moves the robot: each must have exactly its own suite's publisher, and the root none
COMMANDS = ('ee_trajectory', 'task_trajectory', 'actuator_trajectory', 'joint_states')


@pytest.fixture(scope='module')
def beds(ros_context, tmp_path_factory):
    """Start both suites and a monitor in each namespace; yield {namespace: session}."""
    _require_ros_env()
    from rclpy.experimental import EventsExecutor

    from rrr_redundancy.testing.monitor import Monitor, Session
    from rrr_redundancy.testing.processes import ProcessGroup
    groups = {ns: ProcessGroup(log_dir=str(tmp_path_factory.mktemp(ns[1:])), namespace=ns)
              for ns in NAMESPACES}
    executor = EventsExecutor(context=ros_context)  # one for both monitors: both are spun
    sessions = {}
    try:
        for ns, group in groups.items():
            start_suite(group, DURATION)
        for ns, group in groups.items():
            mon = Monitor(f'monitor_{ns[1:]}', context=ros_context, namespace=ns,
                          record_commands=True)
            executor.add_node(mon)
            sessions[ns] = Session(mon, executor, check=group.check_alive)
            sessions[ns].group = group
        for s in sessions.values():
            s.wait_ready(timeout=60.0)
        yield sessions
    finally:
        executor.shutdown()
        for s in sessions.values():
            s.mon.destroy_node()
        for group in groups.values():
            group.stop()


def _done_after(session, n0):
    """Whether the planner of ``session`` showed a run and its end after state ``n0``."""
    states = [st for _, st in session.mon.rec.planner_states[n0:]]
    return any(st.startswith('running') for st in states) and 'done' in states


def _graph_is_each_suites_own(mon):
    for name in COMMANDS:
        if mon.count_publishers(f'/{name}') != 0:
            return False
        for ns in NAMESPACES:
            pubs = mon.get_publishers_info_by_topic(f'{ns}/{name}')
            if [p.node_namespace for p in pubs] != [ns]:
                return False
    return True


def test_each_command_topic_has_its_own_suite_only(beds):
    # one publisher per command topic, in its namespace; none in the root (bounded wait:
    # discovery of a process's every endpoint takes a while)
    session = beds['/bed_a']
    session.spin_until(lambda: _graph_is_each_suites_own(session.mon), 20.0,
                       'each command topic published by its own suite only')


def test_a_run_in_one_namespace_moves_nothing_in_the_other(beds):
    a, b = beds['/bed_a'], beds['/bed_b']
    b.mon.rec.clear()
    b.mon.recording = True
    rec = a.run(timeout=60.0)                    # start to done in /bed_a, recorded
    assert any(st.startswith('running') for _, st in rec.planner_states)
    assert len(rec.commands.values) > 100
    assert b.mon.planner_state == 'idle' and b.mon.manager_state.startswith('idle'), \
        (b.mon.planner_state, b.mon.manager_state)
    moved = b.mon.rec.commands.values
    assert len(moved) == 0 or float(np.abs(moved - moved[0]).max()) <= 1e-12  # (IK rounding)
    assert b.diagnostics('kinematics').get('refused') == '0', b.diagnostics('kinematics')


def test_both_run_at_once(beds):
    n0 = {}
    for ns, s in beds.items():
        s.wait_idle(30.0)
        s.mon.rec.clear()
        s.mon.recording = True
        n0[ns] = len(s.mon.rec.planner_states)
    for s in beds.values():
        ok, msg = s.start()
        assert ok, msg
    for ns, s in beds.items():
        s.spin_until(lambda s=s, ns=ns: _done_after(s, n0[ns]), 60.0, f'the run in {ns}')
    for s in beds.values():
        s.spin_for(0.3)
        assert not s.mon.manager_state.startswith('fault'), s.mon.manager_state
        assert s.diagnostics('kinematics').get('refused') == '0', s.diagnostics('kinematics')
