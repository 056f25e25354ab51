"""
Benchmark of floods on kinematics' inputs: what they cost, and what kinematics refuses.

Kinematics and the mock driver (at the start pose of t_I, broadcaster shapes) run as their
own processes. This process plays the manager: a valid /task_trajectory at the start pose
every 100 ms (200 samples from 40 ms ahead, as test/test_nodes_floods.py), and, for
``--seconds`` s per case, a flood from a thread of its own:

* /task_trajectory at 10 and 100 times the manager's rate, from the manager's publisher;
* /joint_states at 10 times the broadcaster's 100 Hz, and as fast as one thread publishes
  (about 100 times), as a second broadcaster saying what the mock says.

Kinematics is reset after each case (once the flood stopped). Prints a Markdown table of
each case: the rate the flood was published at, the CPU of kinematics and of the mock
over the case (user + system time over wall time, % of one core), what kinematics refused
unread (``refused_unread``: too large / over the rate) and the fault it latched. The
baseline is the manager's stream alone.

Run: ``.venv/bin/python benchmarks/bench_floods.py [--seconds 5]`` (LOCALHOST discovery
and a random ROS_DOMAIN_ID unless set); ``--json FILE`` also writes the figures,
``--render FILE`` prints them again (:mod:`bench_results`).
"""

import argparse
import sys
import tempfile
import threading
import time

import bench_results
import numpy as np
from rrr_redundancy.testing.processes import cpu_seconds, local_ros_environment, ProcessGroup

MS = 1_000_000
TASK = ('x', 'y', 'phi', 'delta')
CASES = (('baseline: the manager, 10 per second', None, None),
         ('/task_trajectory at 10x (100 per second)', 'task', 100.0),
         ('/task_trajectory at 100x (1000 per second)', 'task', 1000.0),
         ('/joint_states at 10x (1 kHz)', 'joints', 1000.0),
         ('/joint_states as fast as one thread publishes', 'joints', 0.0))


def tables(f: dict) -> str:
    """Return the Markdown table of the figures ``f`` (as written by ``--json``)."""
    lines = [f"Floods on kinematics, {f['seconds']:g} s each, kinematics and the mock as "
             f"processes; {f['machine']}; commit {f['commit']}, {f['utc']} UTC.", '',
             '| case | published [Hz] | kinematics CPU [% of a core] | mock CPU [%] | refused '
             "unread (too large / over the rate, since the start) | kinematics' fault |",
             '|---|---:|---:|---:|---|---|']
    for label, hz, kin, mock, unread, fault in f['cases']:
        lines.append(f'| {label} | {hz:.0f} | {kin:.1f} | {mock:.1f} | {unread} | {fault} |')
    return '\n'.join(lines) + '\n'


def main(argv=None):
    """Run every case and print the table."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--seconds', type=float, default=5.0, help='length of each case (s)')
    bench_results.add_arguments(p)
    args = p.parse_args(argv)
    if bench_results.render(args, tables):
        return 0
    local_ros_environment('bench-floods-log-')
    origin = bench_results.provenance()

    from bench_monitor import LeanMonitor
    import rclpy
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger
    from trajectory_msgs.msg import JointTrajectory

    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    from rrr_redundancy.nodes.common import STREAM_QOS, TRAJECTORY_QOS
    from rrr_redundancy.runtime.messages import joint_state_bytes, trajectory_bytes
    from rrr_redundancy.runtime.trajectory_gate import JOINT_NAMES
    from rrr_redundancy.trajectories import load_trajectories

    v0 = load_trajectories(config_file('trajectories.yaml'), phi=0.0)['t_I'].vertices[0]
    pose = (float(v0[0]), float(v0[1]), 0.0)
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    theta, ok = mech.inverse_kinematics(pose, 0.0)
    assert ok.all()
    state = joint_state_bytes(JOINT_NAMES, [*np.asarray(theta).reshape(3), 0.0], stamp_ns=0)
    group = ProcessGroup(log_dir=tempfile.mkdtemp(prefix='bench-floods-'))
    rclpy.init()
    mon = None
    rows = []
    try:
        group.start('mock_driver', {'initial_pose': list(pose), 'velocity_interface': False,
                                    'broadcast_joints': ['passive_1', 'delta', 'theta_3',
                                                         'theta_1', 'theta_2']})
        group.start('kinematics', {})
        mon = LeanMonitor('bench_floods', group)
        node = mon.node
        task_pub = node.create_publisher(JointTrajectory, '/task_trajectory', TRAJECTORY_QOS)
        joints_pub = node.create_publisher(JointState, '/joint_states', STREAM_QOS)
        reset = node.create_client(Trigger, '/kinematics/reset')

        def task_bytes():
            now = node.get_clock().now().nanoseconds
            t = (now + 40 * MS) // MS * MS + MS * np.arange(200, dtype=np.int64)
            return trajectory_bytes(TASK, t, np.tile([*pose, 0.0], (200, 1)))

        node.create_timer(0.1, lambda: task_pub.publish(task_bytes()))
        mon.spin_until(lambda: mon.diag.get('kinematics', {}).get('trajectories_published',
                                                                  '0') not in ('', '0'),
                       30.0, "kinematics sending the manager's stream")
        pids = dict(zip(group.names, (pr.pid for pr in group.procs)))
        for label, topic, rate in CASES:
            stop = threading.Event()
            count = [0]

            def flood(topic=topic, rate=rate):
                t0 = time.monotonic()
                data = None
                while not stop.is_set():
                    if topic == 'task':
                        if count[0] % 20 == 0:
                            data = task_bytes()
                        task_pub.publish(data)
                    else:
                        joints_pub.publish(state)
                    count[0] += 1
                    if rate:
                        time.sleep(max(0.0, t0 + count[0] / rate - time.monotonic()))
            cpu0 = {n: cpu_seconds(pid) for n, pid in pids.items()}
            t0 = time.monotonic()
            worker = threading.Thread(target=flood) if topic else None
            if worker is not None:
                worker.start()
            mon.spin_until(lambda: time.monotonic() - t0 >= args.seconds, args.seconds + 5.0,
                           'the case')
            stop.set()
            if worker is not None:
                worker.join()
            wall = time.monotonic() - t0
            cpu = {n: 100.0 * (cpu_seconds(pid) - cpu0[n]) / wall for n, pid in pids.items()}
            seen = time.monotonic()
            mon.spin_until(lambda: mon.diag_at.get('kinematics', 0) > seen + 0.2, 5.0,
                           'fresh diagnostics')
            k = mon.diag['kinematics']
            fault = '; '.join(f for f in (k.get('input_fault'), k.get('feedback_fault')) if f)
            rows.append([label, count[0] / wall if topic else 10.0, cpu['kinematics'],
                         cpu['mock_driver'], k.get('refused_unread', ''), fault])
            deadline = time.monotonic() + 10.0
            while fault and time.monotonic() < deadline:       # the reset, after the flood
                time.sleep(0.2)
                res = mon.call(reset, Trigger.Request())
                if res.success:
                    break
    finally:
        try:
            if mon is not None:
                mon.close()
        finally:
            rclpy.try_shutdown()
            group.stop()
            group.cleanup_shm()
    figures = {**origin, 'seconds': args.seconds, 'cases': rows}
    print(tables(figures), end='')
    bench_results.write(args, figures)
    return 0


if __name__ == '__main__':
    sys.exit(main())
