"""
The topics of a run that a bag holds, with their message types and durability.

One list for the recorder node (:mod:`rrr_redundancy.nodes.bag_recorder`), for the
``ros2 bag record`` command of the test bed (:func:`record_command`, docs/recording.md) and
for the analysis, which names the ones a bag lacks. Latched topics (transient local) are
subscribed the same way, so that a recorder started after the planner still gets the
planned trajectory.

Names are given as in the root namespace (``/joint_states``); the suite's own are relative
in the nodes, so a suite under a namespace publishes them there (:func:`in_namespace`). A
bag keeps each topic under the name it was recorded on, and its ``custom_data`` says the
recorder's namespace, which the analysis takes off again.
"""

from __future__ import annotations

from typing import NamedTuple, Tuple


class Topic(NamedTuple):
    """A recorded topic."""

    name: str
    msgtype: str             #: ROS 2 type name, ``pkg/msg/Name``
    latched: bool            #: published transient local (a late subscriber gets it)
    needed: bool             #: the analysis needs it (a bag without it is reported)
    what: str


#: every topic of a run, in the order of the data flow
TOPICS: Tuple[Topic, ...] = (
    Topic('/planned_vertices', 'nav_msgs/msg/Path', True, True,
          "the planner's trajectory: vertices with their motion times"),
    Topic('/planned_path', 'nav_msgs/msg/Path', True, False, 'the path for RViz'),
    Topic('/ee_trajectory', 'trajectory_msgs/msg/JointTrajectory', False, True,
          'planner -> manager: end-effector poses and motion times ahead'),
    Topic('/task_trajectory', 'trajectory_msgs/msg/JointTrajectory', False, True,
          'manager -> kinematics: the poses with their delta'),
    Topic('/actuator_trajectory', 'trajectory_msgs/msg/JointTrajectory', False, True,
          'kinematics -> controller: theta_1..3 and delta'),
    Topic('/joint_trajectory_controller/joint_trajectory',
          'trajectory_msgs/msg/JointTrajectory', False, False,
          "hardware_interface -> the test bed's joint_trajectory_controller"),
    Topic('/kinematics/commanded_end', 'sensor_msgs/msg/JointState', True, False,
          'where the controller holds when what kinematics sent runs out'),
    Topic('/kinematics/fault', 'std_msgs/msg/String', True, False,
          'why kinematics holds on implausible feedback, a second publisher or the clock '
          '(empty when it does not)'),
    Topic('/joint_states', 'sensor_msgs/msg/JointState', False, True,
          'the measured actuator positions (joint_state_broadcaster, or the mock)'),
    Topic('/ee_pose_measured', 'geometry_msgs/msg/PoseStamped', False, False,
          "the mock's measured pose (on the bed: computed from /joint_states)"),
    Topic('/ee_pose_setpoint', 'geometry_msgs/msg/PoseStamped', False, False,
          'monitor stream: the pose in effect (monitor_rate_hz)'),
    Topic('/actuator_setpoints', 'sensor_msgs/msg/JointState', False, False,
          'monitor stream: the actuator setpoints in effect (monitor_rate_hz)'),
    Topic('/trajectory_planner/state', 'std_msgs/msg/String', True, True,
          "the planner's state (a start, vertices, holds, the end)"),
    Topic('/redundancy_manager/state', 'std_msgs/msg/String', True, True,
          "the manager's state (reconfigurations, faults)"),
    Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', False, True,
          "every node's status; the manager's plan and its prediction"),
    Topic('/parameter_events', 'rcl_interfaces/msg/ParameterEvent', False, True,
          'the parameters in effect (a snapshot at the start) and their changes'),
    Topic('/rosout', 'rcl_interfaces/msg/Log', True, False, "the nodes' log"),
    Topic('/mechanism_markers', 'visualization_msgs/msg/MarkerArray', False, False,
          "the mock's drawing of the mechanism (RViz, Foxglove)"),
)

BY_NAME = {t.name: t for t in TOPICS}

#: the topics that every node has in the root namespace, whatever its own
GLOBAL = ('/rosout', '/parameter_events', '/clock')


def in_namespace(name: str, namespace: str = '/') -> str:
    """
    Return the name of topic ``name`` (as in the root namespace) for a suite in ``namespace``.

    ``in_namespace('/joint_states', '/bed_a')`` is ``/bed_a/joint_states``; the global
    topics (:data:`GLOBAL`) stay where they are.
    """
    if name in GLOBAL or namespace in ('', '/') or not name.startswith('/'):
        return name                  # (a private ~/name is the node's, wherever it is)
    return namespace.rstrip('/') + name


def root_name(name: str, namespace: str = '/') -> str:
    """Return topic ``name`` of a suite in ``namespace`` as in the root namespace."""
    ns = namespace.rstrip('/')
    if ns and name.startswith(ns + '/'):
        return name[len(ns):]
    return name


#: the topics that flow before any start: a recorder has matched the suite once it has a
#: message of each (rrr-mock-run waits for that before it starts the run)
DATA_PLANE = ('/planned_vertices', '/ee_trajectory', '/task_trajectory', '/actuator_trajectory',
              '/joint_states', '/trajectory_planner/state', '/redundancy_manager/state')


def record_command(output: str = 'run', namespace: str = '/') -> str:
    """Return the ``ros2 bag record`` command of the test bed for these topics."""
    names = ' '.join(in_namespace(t.name, namespace) for t in TOPICS
                     if t.name != '/mechanism_markers')
    return f'ros2 bag record -s mcap -o {output} {names}'
