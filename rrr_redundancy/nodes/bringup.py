"""
rrr_bringup: the whole suite with the mock driver in one process (one executor, see common.run).

For machines without ``ros2 launch``. Parameters come from the ROS arguments, by default
``--params-file`` the installed config/mock.yaml (each node reads its own section):

    rrr_bringup [--hardware] [--ros-args --params-file config/mock.yaml -p ...]

``--hardware`` runs hardware_interface instead of mock_driver (the test bed set-up in one
process), configured: activate it with ``ros2 lifecycle set /hardware_interface activate``.
Without it, the mock's JTC topic is remapped to /actuator_trajectory. Then call
/trajectory_planner/start (e.g. with rrr-mock-run, or any client).
"""

from __future__ import annotations

import sys

from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.utilities import remove_ros_args

from .common import run
from .hardware_interface import HardwareInterface
from .kinematics import Kinematics
from .mock_driver import MockDriver
from .redundancy_manager import RedundancyManager
from .trajectory_planner import TrajectoryPlanner
from ..config import config_file

#: the JTC topic the mock driver takes (without a hardware_interface in between, remapped
#: to kinematics' /actuator_trajectory)
MOCK_JTC_TOPIC = 'joint_trajectory_controller/joint_trajectory'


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
    if not hardware:                      # the mock's JTC takes kinematics' trajectories
        if '--ros-args' not in argv:
            argv.append('--ros-args')
        argv += ['-r', f'mock_driver:{MOCK_JTC_TOPIC}:=actuator_trajectory']
    classes = (TrajectoryPlanner, RedundancyManager, Kinematics,
               HardwareInterface if hardware else MockDriver)

    def make():
        nodes = [cls() for cls in classes]
        if hardware:                      # configured; activated by the operator
            hw = nodes[-1]
            if hw.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                for n in nodes:
                    n.destroy_node()
                raise ValueError('hardware_interface: configure refused (see its log)')
        return nodes
    return run(make, argv)


if __name__ == '__main__':
    raise SystemExit(main())
