"""
Launch the node suite with the mock driver (one process per node), params config/mock.yaml.

    ros2 launch rrr_redundancy mock.launch.py [params_file:=...]

Where ``ros2 launch`` is not available, ``rrr_bringup`` runs the same nodes in one process.
"""

NODES = ('mock_driver', 'kinematics', 'redundancy_manager', 'trajectory_planner')


def generate_launch_description():
    """Return the launch description (launch and launch_ros are imported here only)."""
    import os

    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    default = os.path.join(get_package_share_directory('rrr_redundancy'), 'config',
                           'mock.yaml')
    params = LaunchConfiguration('params_file')
    return LaunchDescription(
        [DeclareLaunchArgument('params_file', default_value=default,
                               description='ROS 2 params file of the suite')] +
        [Node(package='rrr_redundancy', executable=name, name=name, output='screen',
              parameters=[params]) for name in NODES])
