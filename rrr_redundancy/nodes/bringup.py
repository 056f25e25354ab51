"""
rrr_bringup: the whole suite with the mock driver in one process (one SingleThreadedExecutor).

For machines without ``ros2 launch``. Parameters come from the ROS arguments, by default
``--params-file`` the installed config/mock.yaml (each node reads its own section):

    rrr_bringup [--hardware] [--ros-args --params-file config/mock.yaml -p ...]

``--hardware`` runs hardware_interface instead of mock_driver (the test bed set-up in one
process). Then call /trajectory_planner/start (e.g. with rrr-mock-run, or any client).
"""

from __future__ import annotations

import sys

import rclpy
from rclpy.utilities import remove_ros_args

from .common import spin_nodes
from .hardware_interface import HardwareInterface
from .kinematics import Kinematics
from .mock_driver import MockDriver
from .redundancy_manager import RedundancyManager
from .trajectory_planner import TrajectoryPlanner
from ..config import config_file


def main(args=None):
    """Run the all-in-one executable."""
    argv = list(sys.argv if args is None else args)
    plain = remove_ros_args(argv)
    hardware = '--hardware' in plain
    if '--params-file' not in argv:
        name = 'testbed.yaml' if hardware else 'mock.yaml'
        if '--ros-args' not in argv:
            argv.append('--ros-args')
        argv += ['--params-file', str(config_file(name))]
    rclpy.init(args=argv)
    nodes = []
    try:
        for cls in (TrajectoryPlanner, RedundancyManager, Kinematics,
                    HardwareInterface if hardware else MockDriver):
            nodes.append(cls())
    except (ValueError, OSError) as exc:
        print(f'rrr_bringup: {exc}', file=sys.stderr)
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()
        return 2
    spin_nodes(nodes)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
