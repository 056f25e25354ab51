"""ProcessGroup: a node killed with SIGKILL leaves no Fast DDS segment behind after stop()."""

import os
import signal
import time

from conftest import _require_ros_env


def test_sigkilled_node_segments_are_removed(tmp_path):
    _require_ros_env()
    from rrr_redundancy.testing.processes import (fastdds_segments, _mapped_segments,
                                                  ProcessGroup)
    before = fastdds_segments()
    group = ProcessGroup(log_dir=str(tmp_path))
    try:
        proc = group.start('kinematics')
        deadline = time.monotonic() + 20.0
        while not (fastdds_segments() - before) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert fastdds_segments() - before, 'the node created no segment'
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10.0)
    finally:
        group.stop()
    # new segments still in use belong to other live processes (e.g. a concurrent test run)
    left = fastdds_segments() - before - _mapped_segments()
    assert not left, left
