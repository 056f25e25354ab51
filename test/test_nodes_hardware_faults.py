"""
The hardware interface stopped (SIGSTOP) and killed mid-run, with the whole suite around it.

kinematics -> /actuator_trajectory -> hardware_interface -> the mock's JTC, every node its
own process. The monitor audits what reaches the JTC (what the robot is commanded), and the
measured positions. The hardware interface's state watchdog (0.5 s here) runs on the steady
clock: a pause longer than it is a fault of the interface, which stops what it sent
smoothly and deactivates; kinematics then finds the robot not tracking its command and
holds the suite (docs/reliability.md). Only activating the interface again and the
documented resets resume the run.
"""

import os
import signal

import pytest
from test_nodes_faults import (_audit, _finish_after_reset, _manager, _mock_params, _now,
                               _start_and_wait_for, _still_tl, DURATION, held_and_still,
                               MANAGER, running_suite)

JTC_TOPIC = 'joint_trajectory_controller/joint_trajectory'
MS = 1_000_000


@pytest.fixture
def hw_suite(ros_context, tmp_path):
    """Start the five nodes (own group per test), the interface active; yield them."""
    def start(group):
        group.start('mock_driver', _mock_params(), extra=())    # on the JTC's topic
        group.start('hardware_interface', {'state_timeout': 0.5})
        group.start('kinematics', {})
        group.start('redundancy_manager', {'strategy': 'discrete', **MANAGER})
        group.start('trajectory_planner', {'duration': DURATION})
    yield from running_suite(ros_context, tmp_path, start, ready=_activate,
                             name='hw_fault_monitor', commands_topic=JTC_TOPIC)


def _activate(session):
    """Configure (if it is not) and activate the interface: fresh states, the JTC there."""
    if session.lifecycle_state('hardware_interface', 30.0) == 'unconfigured':
        assert session.lifecycle('hardware_interface', 'configure', timeout=30.0)
    session.spin_until(lambda: session.lifecycle('hardware_interface', 'activate'), 30.0,
                       'hardware_interface active')


@pytest.mark.parametrize('pause', [0.2, 1.0, 5.0])
def test_hardware_interface_paused_mid_run(hw_suite, pause):
    """
    The interface stops (SIGSTOP) for ``pause`` s in segment 1, then goes on (SIGCONT).

    0.2 s: the JTC runs on the preview it has, and the backlog released at once is old and
    refused (or continues what is in effect): the run completes. 1 and 5 s: what the JTC
    has runs out and the robot stops at its end; kinematics finds delta unchanged while its
    command moves and holds the suite. When the interface goes on, its state watchdog
    may find the joint states 1 or 5 s old before the backlog is read (then it stops and
    deactivates) or not; beyond the 3 s lease it left the graph meanwhile, and kinematics
    forgot what it had sent. Either way nothing more reaches the JTC, and the robot stands
    still until the interface is active again and the resets are done (kinematics then
    holds where the robot is measured); the run then completes. Nothing unsafe is
    commanded.
    """
    session, group = hw_suite
    _start_and_wait_for(session, 'running 1')
    log = group.logs['hardware_interface']
    logged = len(log.read_text(encoding='utf-8').splitlines())
    pid = group.procs[group.names.index('hardware_interface')].pid
    os.kill(pid, signal.SIGSTOP)
    try:
        session.spin_for(pause)
    finally:
        os.kill(pid, signal.SIGCONT)
    if pause < 0.5:                      # within the state watchdog and the preview
        session.spin_until(lambda: session.mon.planner_state == 'done', 30.0,
                           'the run to complete after the pause')
        assert not _manager(session).startswith('fault'), _manager(session)
        assert session.lifecycle_state('hardware_interface') == 'active'
        after = log.read_text(encoding='utf-8').splitlines()[logged:]
        refusals = [line for line in after if 'refused' in line]
        # the backlog released at once: refused as old, or continuing what is in effect
        assert all(' old' in line for line in refusals), refusals
        assert _audit(session) == []
        return
    held_and_still(session, group, 10.0)
    if session.lifecycle_state('hardware_interface') != 'active':
        _activate(session)
    _finish_after_reset(session, group)
    assert _audit(session) == []


def test_hardware_interface_restarted_mid_run(hw_suite):
    """
    The interface is killed (SIGKILL) in segment 1 and restarted once it left the graph.

    What the JTC has runs out and the robot stops at its end; kinematics holds the suite
    on its feedback, and forgets what it sent when the interface leaves the graph. The new
    interface forwards nothing until configured and activated (activate needs fresh joint
    states and the JTC subscribed); the resets then start from where the robot is measured,
    and the run completes.
    """
    session, group = hw_suite
    _start_and_wait_for(session, 'running 1')
    group.kill('hardware_interface')
    held_and_still(session, group, 10.0)
    session.wait_left_graph('hardware_interface')
    group.start('hardware_interface', {'state_timeout': 0.5})
    t0 = _now(session)
    session.spin_for(1.0)
    assert _still_tl(session.mon.rec.commands, t0) <= 1e-12      # unconfigured: nothing
    _activate(session)
    _finish_after_reset(session, group)
    assert _audit(session) == []
