"""
Launch the node suite on the test bed: hardware_interface instead of mock_driver.

    ros2 launch rrr_redundancy testbed.launch.py [params_file:=...]

ros2_control (controller_manager with joint_state_broadcaster and a
forward_command_controller named as the ``controller`` parameter) is started separately by
the test bed's own bring-up; hardware_interface forwards to it once enabled through
/hardware_interface/enable.
"""

NODES = ('hardware_interface', 'kinematics', 'redundancy_manager', 'trajectory_planner')


def generate_launch_description():
    """Return the launch description (launch and launch_ros are imported here only)."""
    import os

    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    default = os.path.join(get_package_share_directory('rrr_redundancy'), 'config',
                           'testbed.yaml')
    params = LaunchConfiguration('params_file')
    return LaunchDescription(
        [DeclareLaunchArgument('params_file', default_value=default,
                               description='ROS 2 params file of the suite')] +
        [Node(package='rrr_redundancy', executable=name, name=name, output='screen',
              parameters=[params]) for name in NODES])
