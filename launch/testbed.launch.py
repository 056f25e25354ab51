"""
Launch the node suite on the test bed: hardware_interface instead of mock_driver.

    ros2 launch rrr_redundancy testbed.launch.py [params_file:=...] [namespace:=bed_a]

ros2_control (controller_manager with joint_state_broadcaster and a
joint_trajectory_controller named as the ``controller`` parameter) is started separately
by the test bed's own bring-up. hardware_interface is a managed node: the launch configures
it, and it forwards once activated (``ros2 lifecycle set /hardware_interface activate``);
when its process exits, the launch shuts the suite down. The visualizer draws the bed from
/joint_states.
"""

NODES = ('hardware_interface', 'kinematics', 'redundancy_manager', 'trajectory_planner',
         'visualizer')


def generate_launch_description():
    """Return the launch description (launch and launch_ros are imported only here)."""
    from rrr_redundancy.launch_support import suite_description
    return suite_description(NODES, 'testbed.yaml')
