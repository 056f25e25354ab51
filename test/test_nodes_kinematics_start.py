"""
Kinematics takes /task_trajectory only once it receives the driver's /joint_states.

The manager starts a run once kinematics subscribes to /task_trajectory; kinematics refuses
every trajectory while it has no /joint_states. Discovery matches each pair of processes on
its own, now and then seconds apart: a kinematics that subscribed before it matched the
driver made the manager start a run that timed out settling at vertex 0. Kinematics runs
as its own process; this process plays the driver.
"""

import time

from conftest import close_session, make_session


def _kinematics_subscribes(node):
    return any(i.node_name == 'kinematics'
               for i in node.get_subscriptions_info_by_topic('/task_trajectory'))


def test_kinematics_subscribes_to_task_trajectories_after_the_first_joint_states(
        ros_context, process_group):
    from rrr_redundancy.runtime.messages import joint_state_bytes
    from rrr_redundancy.runtime.trajectory_gate import JOINT_NAMES
    from sensor_msgs.msg import JointState
    process_group.start('kinematics', {})
    session = make_session(ros_context, process_group, name='kinematics_start_monitor')
    try:
        mon = session.mon
        session.spin_until(lambda: mon.count_publishers('/actuator_trajectory') > 0, 30.0,
                           'kinematics in the graph')
        session.spin_for(1.0)                 # (its graph is known here by now)
        assert not _kinematics_subscribes(mon)
        pub = mon.create_publisher(JointState, '/joint_states', 100)
        deadline = time.monotonic() + 30.0
        while not _kinematics_subscribes(mon):
            assert time.monotonic() < deadline, 'kinematics never took /task_trajectory'
            pub.publish(joint_state_bytes(JOINT_NAMES, [0.1, 0.2, 0.3, 0.0], None,
                                          mon.get_clock().now().nanoseconds))
            session.spin_for(0.05)
        # the subscription can be in the graph before the line that follows it in the node
        # is written (seen in 1 of 10 fresh-clone runs): wait for the line, bounded
        path = process_group.logs['kinematics']
        session.spin_until(lambda: '/joint_states received: taking /task_trajectory' in
                           path.read_text(encoding='utf-8'), 10.0, "kinematics' log line")
    finally:
        close_session(session)
