"""Shared body of the launch files (launch/*.launch.py); imports launch only when called."""

__all__ = ['suite_description']


#: without a hardware_interface, the mock's JTC takes kinematics' trajectories directly
REMAPS = {'mock_driver': [('joint_trajectory_controller/joint_trajectory',
                           'actuator_trajectory')]}


def suite_description(nodes, params_name):
    """
    Return a LaunchDescription running ``nodes`` (executable = node name) with a params file.

    ``params_name`` is a file of the installed ``config/`` (``mock.yaml``, ``testbed.yaml``),
    overridable with the launch argument ``params_file:=...``; every node runs in the
    namespace of the launch argument ``namespace:=...`` (default: the root), where its
    topics and services are (they are relative). Each node runs in its SROS2
    enclave (``--enclave /rrr_redundancy/<node>``, which takes effect only with
    ``ROS_SECURITY_ENABLE=true``; docs/security.md). ``hardware_interface`` is a managed
    node: it is configured at once (activating it is the operator's step), and when its
    process exits the launch shuts the suite down.
    """
    import os

    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler
    from launch.event_handlers import OnProcessExit
    from launch.events import matches_action, Shutdown
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import LifecycleNode, Node
    from launch_ros.events.lifecycle import ChangeState
    from lifecycle_msgs.msg import Transition

    from .security import enclave_of

    direct = 'hardware_interface' not in nodes
    default = os.path.join(get_package_share_directory('rrr_redundancy'), 'config',
                           params_name)
    params = LaunchConfiguration('params_file')
    namespace = LaunchConfiguration('namespace')
    actions = []
    for name in nodes:
        common = {'package': 'rrr_redundancy', 'executable': name, 'name': name,
                  'namespace': namespace, 'output': 'screen', 'parameters': [params],
                  'remappings': REMAPS.get(name, []) if direct else [],
                  'ros_arguments': ['--enclave', enclave_of(name)]}
        if name != 'hardware_interface':
            actions.append(Node(**common))
            continue
        hw = LifecycleNode(**common)
        configure = EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(hw),
                                                transition_id=Transition.TRANSITION_CONFIGURE))
        actions += [hw, configure,      # (launch_ros waits for its change_state service)
                    RegisterEventHandler(OnProcessExit(
                        target_action=hw, on_exit=[EmitEvent(event=Shutdown(
                            reason='hardware_interface exited'))]))]
    return LaunchDescription(
        [DeclareLaunchArgument('params_file', default_value=default,
                               description='ROS 2 params file of the suite'),
         DeclareLaunchArgument('namespace', default_value='',
                               description="the suite's namespace (e.g. bed_a); '' = root")]
        + actions)
