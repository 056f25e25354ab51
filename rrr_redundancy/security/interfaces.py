"""
Every node's ROS interfaces: the one table the SROS2 policy is generated from.

Names as they resolve for a suite in the root namespace (the nodes create them relative, so
under a namespace they are there: :func:`rrr_redundancy.recording.in_namespace`), or private
(``~/x``, that is ``<namespace>/<node>/x``); the hardware interface's controller topics are
those of its default ``controller`` names. :data:`RCLPY` lists what every rclpy node creates
by itself. The graph of a running suite is checked against this table
(``test/test_nodes_broadcaster.py``), so it is the code's table, not a description of it;
:mod:`.policy` turns it into the policy (docs/security.md).
"""

from __future__ import annotations

from typing import Dict, NamedTuple, Tuple

from ..recording.topics import TOPICS

__all__ = ['COMMAND_TOPICS', 'Interfaces', 'LAUNCH', 'NODES', 'OPERATOR', 'RCLPY', 'SUITE']


class Interfaces(NamedTuple):
    """What one node publishes, subscribes, serves and calls."""

    publishes: Tuple[str, ...] = ()
    subscribes: Tuple[str, ...] = ()
    serves: Tuple[str, ...] = ()
    calls: Tuple[str, ...] = ()


#: the nodes that make the suite (the recorder only watches)
SUITE = ('trajectory_planner', 'redundancy_manager', 'kinematics', 'hardware_interface',
         'mock_driver', 'visualizer')

NODES: Dict[str, Interfaces] = {
    'trajectory_planner': Interfaces(
        publishes=('/ee_pose_setpoint', '/ee_trajectory', '~/state', '/planned_path',
                   '/planned_vertices', '/diagnostics'),
        subscribes=('/redundancy_manager/state',),
        serves=('~/start', '~/hold', '~/continue', '~/pass_next_vertex')),
    'redundancy_manager': Interfaces(
        publishes=('/task_trajectory', '~/state', '/diagnostics'),
        subscribes=('/planned_vertices', '/ee_trajectory', '/trajectory_planner/state',
                    '/joint_states', '/kinematics/commanded_end', '/kinematics/fault'),
        serves=('~/reset',),
        calls=('/trajectory_planner/continue', '/trajectory_planner/pass_next_vertex',
               '/trajectory_planner/hold')),
    'kinematics': Interfaces(
        publishes=('/actuator_trajectory', '/actuator_setpoints', '~/commanded_end',
                   '~/fault', '/diagnostics'),
        subscribes=('/joint_states', '/task_trajectory'),
        serves=('~/reset',)),
    'hardware_interface': Interfaces(       # a managed node: its lifecycle interfaces
        publishes=('/joint_trajectory_controller/joint_trajectory',
                   '/forward_position_controller/commands', '/diagnostics',
                   '~/transition_event'),
        subscribes=('/actuator_trajectory', '/joint_states'),
        serves=('~/change_state', '~/get_state', '~/get_available_states',
                '~/get_available_transitions', '~/get_transition_graph')),
    'mock_driver': Interfaces(
        publishes=('/joint_states', '/ee_pose_measured', '/mechanism_markers', '/diagnostics'),
        subscribes=('/joint_trajectory_controller/joint_trajectory',),
        serves=('~/reset_statistics',)),
    'visualizer': Interfaces(
        publishes=('/ee_pose_measured', '/mechanism_markers', '/diagnostics'),
        subscribes=('/joint_states',)),
    'bag_recorder': Interfaces(
        subscribes=tuple(t.name for t in TOPICS),
        calls=tuple(f'/{n}/{s}' for n in SUITE for s in ('list_parameters',
                                                         'get_parameters'))),
}

#: what every rclpy node creates by itself: its log, its parameter events and services, the
#: type description service (Jazzy), and /clock with use_sim_time
RCLPY = Interfaces(
    publishes=('/rosout', '/parameter_events'),
    subscribes=('/parameter_events', '/clock'),
    serves=('~/describe_parameters', '~/get_parameter_types', '~/get_parameters',
            '~/list_parameters', '~/set_parameters', '~/set_parameters_atomically',
            '~/get_type_description'))

#: what moves the robot: only the suite's own nodes publish these
COMMAND_TOPICS = ('/ee_trajectory', '/task_trajectory', '/actuator_trajectory',
                  '/joint_trajectory_controller/joint_trajectory',
                  '/forward_position_controller/commands', '/joint_states')

#: the launch process's own node: it configures the managed hardware interface
LAUNCH = Interfaces(
    publishes=('/rosout', '/parameter_events'),
    subscribes=('/hardware_interface/transition_event',),
    calls=('/hardware_interface/change_state', '/hardware_interface/get_state'))

#: the operator: watches every topic of a run, calls every service of the suite and its
#: nodes' parameter services (set_parameters included), and publishes no topic of the suite
OPERATOR = Interfaces(
    publishes=('/rosout', '/parameter_events'),
    subscribes=tuple(t.name for t in TOPICS),
    calls=tuple(sorted({s.replace('~', f'/{n}') for n in SUITE
                        for s in NODES[n].serves + RCLPY.serves})))
