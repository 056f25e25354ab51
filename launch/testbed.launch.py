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
    """Return the launch description (launch and launch_ros are imported only here)."""
    from rrr_redundancy.launch_support import suite_description
    return suite_description(NODES, 'testbed.yaml')
