"""
visualizer: the measured end-effector pose and the mechanism's drawing, from /joint_states.

For the test bed, where no mock computes them: subscribes /joint_states (by
``joint_names``, the bed's names of theta_1..3 and delta, any order, extra joints ignored)
and publishes /ee_pose_measured (geometry_msgs/PoseStamped, the forward kinematics of each
reading followed from the one before, :class:`rrr_redundancy.runtime.mock.MeasuredPose`,
stamped with the reading) and /mechanism_markers (visualization_msgs/MarkerArray at
``markers_rate_hz``: links, platform, rail and carriage, the links and platform green to
red as |det A| goes from 0.1 to 0), both in ``frame_id`` and only while something
subscribes. Joint positions alone have an assembly mode on each side of the type-2 loci:
the first reading takes the one in the working mode on the side of ``initial_pose`` (a
pose near where the robot stands; default t_I's first vertex), nearest it.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from .common import finite_list, ParamNode, run, STREAM_QOS
from .markers import mechanism_markers
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.approach import pose_of
from ..runtime.joint_map import check_joint_names, JOINT_NAMES, JointReader
from ..runtime.messages import FRAME, joint_state_of, pose_bytes
from ..runtime.mock import MeasuredPose


class Visualizer(ParamNode):
    """/joint_states -> /ee_pose_measured and /mechanism_markers."""

    def __init__(self, **kwargs):
        super().__init__('visualizer', **kwargs)
        path = self.param('mechanism_file', '', 'mechanism YAML ("" = installed default)',
                          read_only=True) or config_file('mechanism.yaml')
        self.reader = JointReader(self.param(
            'joint_names', list(JOINT_NAMES), "the test bed's names of theta_1, theta_2, "
            'theta_3, delta (in this order) in /joint_states', validator=check_joint_names,
            read_only=True))
        self.frame_id = self.param('frame_id', FRAME, 'frame of the pose and the markers',
                                   read_only=True)
        self.pose0 = tuple(self.param('initial_pose', [0.39345, 0.66923, 0.0], 'a pose '
                                      '(x m, y m, phi rad) near where the robot stands: the '
                                      'first reading takes the assembly mode nearest it',
                                      validator=finite_list(3), read_only=True))
        rate = self.param('markers_rate_hz', 10.0, '/mechanism_markers rate (Hz)', 0.1,
                          100.0, read_only=True)
        self.mech = Mechanism.from_yaml(path)
        self.tracker = None               # from the first reading on
        self.q = None
        self.readings = self.refused = 0
        self.pose_pub = self.create_publisher(PoseStamped, 'ee_pose_measured', STREAM_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, 'mechanism_markers', 1)
        self.create_subscription(JointState, 'joint_states', self.on_joints, STREAM_QOS,
                                 raw=True)
        self.create_timer(1.0 / rate, self.publish_markers)
        self.create_timer(1.0, self.publish_diagnostics)
        self.ready = True

    def on_joints(self, msg: bytes):
        """Follow the pose of a reading; publish it while watched."""
        now = self.now_ns()
        try:
            r = self.reader.read(joint_state_of(msg), now)
        except ValueError as exc:
            self.refused += 1
            self.get_logger().error(f'/joint_states refused: {exc}', throttle_duration_sec=1.0)
            return
        self.readings += 1
        self.q = r.position
        if self.tracker is None:
            sign = math.copysign(1.0, self.mech.det_a(self.pose0, float(r.position[3])))
            try:
                start = pose_of(self.mech, r.position, sign, self.pose0)
            except ValueError as exc:
                self.get_logger().error(str(exc), throttle_duration_sec=1.0)
                return
            self.tracker = MeasuredPose(self.mech, r.position, start)
        pose = self.tracker.update(r.position)
        if pose is not None and self.pose_pub.get_subscription_count():
            self.pose_pub.publish(pose_bytes(pose, r.stamp_ns, self.frame_id))

    def publish_markers(self):
        """Publish the drawing of the last reading (only while watched)."""
        if self.tracker is None or not self.marker_pub.get_subscription_count():
            return
        self.marker_pub.publish(mechanism_markers(self.mech, self.q, self.tracker.pose,
                                                  self.now_ns(), self.frame_id))

    def publish_diagnostics(self):
        """Publish the counts and the pose."""
        level = DiagnosticStatus.OK[0] if self.tracker is not None else \
            DiagnosticStatus.WARN[0]
        self.publish_status(level, 'ok' if self.tracker else 'no /joint_states yet', {
            'readings': self.readings, 'refused': self.refused,
            'fk_failures': self.tracker.failures if self.tracker else 0,
            'pose': list(self.tracker.pose) if self.tracker else ''})


def main(args=None):
    """Run the visualizer node."""
    return run(Visualizer, args)


if __name__ == '__main__':
    raise SystemExit(main())
