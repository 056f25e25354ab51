"""The test helpers for node processes: segments left by a killed node, nodes left alive."""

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
    left = fastdds_segments() - before - _mapped_segments()[0]
    assert not left, left


POOL = """
import multiprocessing, sys, time
if __name__ == '__main__':
    # the locks a spawn-context pool creates before its worker starts (and opens them)
    locks = [multiprocessing.get_context('spawn').Lock() for _ in range(3)]
    print('ready', flush=True)
    time.sleep(60)
"""


def test_the_semaphores_of_a_live_planning_pool_are_kept():
    # glibc maps a named semaphore under a temporary name: a cleanup that looked for the
    # name removed the live semaphores of a manager's pool before its worker had opened
    # them, and the worker failed (BrokenProcessPool: the manager's plan refused)
    import subprocess
    import sys
    from rrr_redundancy.testing.processes import node_shm_files, remove_unused_segments
    before = node_shm_files()
    proc = subprocess.Popen([sys.executable, '-c', POOL], stdout=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        assert proc.stdout.readline() == 'ready\n'
        sems = {n for n in node_shm_files() - before if n.startswith('sem.mp-')}
        assert sems
        remove_unused_segments(before)
        assert sems <= node_shm_files()
    finally:
        os.killpg(proc.pid, signal.SIGKILL)       # the pool's tracker with it: they stay
        proc.wait(10.0)
    remove_unused_segments(before)
    assert not sems & node_shm_files()


def test_node_processes_finds_only_this_domains_nodes():
    import subprocess
    import sys
    from rrr_redundancy.testing.processes import node_processes
    code = ['-c', 'import time; time.sleep(60)', 'rrr_redundancy.nodes.kinematics']
    env = dict(os.environ, ROS_DOMAIN_ID='231')
    here = subprocess.Popen([sys.executable, *code], env=env)
    other = subprocess.Popen([sys.executable, *code], env=dict(env, ROS_DOMAIN_ID='232'))
    try:
        deadline = time.monotonic() + 10.0
        found = []
        while here.pid not in found and time.monotonic() < deadline:
            time.sleep(0.05)
            found = [pid for pid, _ in node_processes('231')]
        assert found == [here.pid], found                 # not the other domain, not us
        here.kill()
        here.wait(10.0)                                   # reaped: gone from /proc
        assert node_processes('231') == []
    finally:
        for p in (here, other):
            p.kill()
            p.wait(10.0)


def test_a_killed_node_leaves_the_graph_within_the_suites_lease(ros_context, tmp_path):
    # Fast DDS forgets a participant that vanished without a goodbye when its lease ends:
    # 20 s by default, 3 s in the suite's profile (config/fastdds_profile.xml). Meanwhile a
    # node restarted in its place could stay deaf (docs/reliability.md)
    import rclpy
    from rrr_redundancy.testing.processes import ProcessGroup
    node = rclpy.create_node('lease_watch', context=ros_context)
    group = ProcessGroup(log_dir=str(tmp_path))
    try:
        proc = group.start('trajectory_planner')
        deadline = time.monotonic() + 20.0
        while not node.count_publishers('/planned_path') and time.monotonic() < deadline:
            time.sleep(0.05)
        assert node.count_publishers('/planned_path') == 1, 'the planner never appeared'
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10.0)
        t0 = time.monotonic()
        while node.count_publishers('/planned_path') and time.monotonic() - t0 < 15.0:
            time.sleep(0.05)
        gone = time.monotonic() - t0
    finally:
        group.stop()
        node.destroy_node()
    assert gone < 6.0, f'the killed planner stayed in the graph for {gone:.1f} s'
