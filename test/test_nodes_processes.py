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
