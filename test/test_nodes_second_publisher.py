"""
A second publisher on kinematics' command topic, as its own process: a fault with hold.

Kinematics and the mock driver run as processes; this process plays the manager (the valid
task trajectory at the start pose every 100 ms, as in test_nodes_bad_input.py). A stray
process then publishes on /task_trajectory too: a trajectory planner with its
/ee_trajectory remapped there, of the same message type. Kinematics finds it on the ROS
graph, stops, names it on /kinematics/fault and /diagnostics, and refuses every trajectory,
the valid ones included, while the robot stands still (measured at the mock). Its reset is
refused while the stray is there and accepted once it left; then the valid stream goes
through again. Every wait is on an event, bounded.
"""

import signal

import numpy as np
import pytest
from test_nodes_bad_input import kinematics_rig

STRAY = 'stray_planner'


@pytest.fixture(scope='module')
def rig(ros_context, process_group):
    """Start kinematics and the mock driver; yield (session, faults on /kinematics/fault)."""
    with kinematics_rig(ros_context, process_group, 'second_publisher_monitor') as (
            session, _, faults):
        yield session, faults


def test_a_second_publisher_holds_kinematics_until_it_left(rig, process_group):
    session, faults = rig
    arrivals = session.mon.rec.arrivals['actuator']
    session.spin_until(lambda: session.diagnostics('kinematics').get('task_publisher') ==
                       '/second_publisher_monitor', 5.0, 'kinematics to see the one publisher')
    process_group.start('trajectory_planner', {}, name=STRAY, extra=(
        '-r', f'__node:={STRAY}', '-r', 'ee_trajectory:=task_trajectory'))
    session.spin_until(lambda: faults and f'/{STRAY}' in faults[-1], 30.0,
                       'the fault naming the second publisher')
    assert faults[-1].startswith(f'a second publisher on /task_trajectory: /{STRAY} '
                                 f'(trajectory_msgs/msg/JointTrajectory), besides '
                                 f'/second_publisher_monitor'), faults[-1]
    session.spin_for(0.3)                 # the stop, published with the fault, arrives
    n, m = len(arrivals), len(session.mon.rec.measured)
    refused = int(session.diagnostics('kinematics')['refused'])
    session.spin_for(1.0)                 # ten valid trajectories from the owner
    assert len(arrivals) == n, 'kinematics published while two nodes publish its input'
    diag = session.diagnostics('kinematics')
    assert int(diag['refused']) >= refused + 5 and f'/{STRAY}' in diag['publisher_fault']
    still = np.array(session.mon.rec.measured[m:])[:, 1:]
    assert len(still) >= 10 and np.ptp(still, axis=0).max() <= 1e-9   # stands still

    ok, msg = session.trigger('/kinematics/reset')
    assert not ok and msg.startswith('cannot reset: a second publisher') and STRAY in msg

    process_group.kill(STRAY, signal.SIGINT)       # it leaves the graph as it exits
    ok, msg = session.trigger_until_done('/kinematics/reset')
    assert ok and msg == ('one publisher on /task_trajectory left '
                          '(/second_publisher_monitor)'), msg
    session.spin_until(lambda: faults[-1] == '', 5.0, 'the fault cleared on /kinematics/fault')
    session.spin_until(lambda: len(arrivals) >= n + 3, 5.0, 'the valid stream again')
    session.check()
