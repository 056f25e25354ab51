"""Shared body of the launch files (launch/*.launch.py); imports launch only when called."""

__all__ = ['suite_description']


#: without a hardware_interface, the mock's JTC takes kinematics' trajectories directly
REMAPS = {'mock_driver': [('/joint_trajectory_controller/joint_trajectory',
                           '/actuator_trajectory')]}


def suite_description(nodes, params_name):
    """
    Return a LaunchDescription running ``nodes`` (executable = node name) with a params file.

    ``params_name`` is a file of the installed ``config/`` (``mock.yaml``, ``testbed.yaml``),
    overridable with the launch argument ``params_file:=...``.
    """
    import os

    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    direct = 'hardware_interface' not in nodes
    default = os.path.join(get_package_share_directory('rrr_redundancy'), 'config',
                           params_name)
    params = LaunchConfiguration('params_file')
    return LaunchDescription(
        [DeclareLaunchArgument('params_file', default_value=default,
                               description='ROS 2 params file of the suite')] +
        [Node(package='rrr_redundancy', executable=name, name=name, output='screen',
              parameters=[params], remappings=REMAPS.get(name, []) if direct else [])
         for name in nodes])
