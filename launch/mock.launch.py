"""
Launch the node suite with the mock driver (one process per node), params config/mock.yaml.

    ros2 launch rrr_redundancy mock.launch.py [params_file:=...] [namespace:=bed_a]

Where ``ros2 launch`` is not available, ``rrr_bringup`` runs the same nodes in one process.
"""

NODES = ('mock_driver', 'kinematics', 'redundancy_manager', 'trajectory_planner')


def generate_launch_description():
    """Return the launch description (launch and launch_ros are imported only here)."""
    from rrr_redundancy.launch_support import suite_description
    return suite_description(NODES, 'mock.yaml')
