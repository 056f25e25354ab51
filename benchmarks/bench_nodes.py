"""
Benchmark of the node suite at a 1 kHz setpoint rate, one OS process per node.

For each strategy: t_I over a whole trajectory (1.5 s motion), planner at ``--rate`` Hz
(default 1000), mock driver at ``--mock-rate`` (default 250; it only simulates and publishes
the measurements, commands are taken on arrival). Measures

* setpoints lost between the planner and the mock driver: the pose setpoints the planner
  published during the run (counted by a lean monitor) against the distinct command stamps
  the mock driver received (its diagnostics; a refusal of the kinematics gate counts as
  lost);
* latency from the /ee_pose_setpoint stamp to the receipt of the matching /actuator_setpoints
  in the mock driver (p50, p99, max; measured by the mock driver itself, the first command of
  each stamp), and the same at the lean monitor process;
* CPU per node process (user + system time over the run's wall time, % of one core).

Prints a Markdown table. Run: ``.venv/bin/python benchmarks/bench_nodes.py [--rate 1000]
[--strategies discrete continuous] [--duration 1.5]`` (sets LOCALHOST discovery and a random
ROS_DOMAIN_ID unless given).
"""

import argparse
import os
import sys
import tempfile
import time

import numpy as np
from rrr_redundancy.testing.processes import cpu_seconds, local_ros_environment, ProcessGroup


def main(argv=None):
    """Run the benchmark and print the table."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--rate', type=float, default=1000.0)
    p.add_argument('--mock-rate', type=float, default=250.0)
    p.add_argument('--duration', type=float, default=1.5)
    p.add_argument('--strategies', nargs='+', default=['discrete', 'continuous'])
    p.add_argument('--no-monitor', action='store_true',
                   help='no monitor subscriptions to the 1 kHz streams (one consumer less on '
                        'the two cores): latency from the mock driver only, no loss count')
    args = p.parse_args(argv)
    local_ros_environment('bench-nodes-log-')

    from bench_monitor import LeanMonitor
    from geometry_msgs.msg import PoseStamped
    import rclpy
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    from rrr_redundancy.config import config_file
    from rrr_redundancy.testing.monitor import RECORD_QOS
    from rrr_redundancy.runtime.messages import to_ns
    from rrr_redundancy.trajectories import load_trajectories

    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0,
                             duration=args.duration)['t_I']
    v0 = traj.vertices[0]
    group = ProcessGroup(log_dir=tempfile.mkdtemp(prefix='bench-nodes-'))
    names = ('mock_driver', 'kinematics', 'redundancy_manager', 'trajectory_planner')
    params = {'mock_driver': {'rate_hz': args.mock_rate,
                              'initial_pose': [float(v0[0]), float(v0[1]), 0.0]},
              'kinematics': {}, 'redundancy_manager': {'strategy': args.strategies[0]},
              'trajectory_planner': {'rate_hz': args.rate, 'duration': args.duration}}
    rows = []
    rclpy.init()
    mon = None
    try:
        for n in names:
            group.start(n, params[n])
        mon = LeanMonitor('bench_nodes', group)
        node = mon.node
        st = {'rec': False, 'poses': [], 'acts': {}}

        def on_pose(msg):
            if st['rec']:
                st['poses'].append(to_ns(msg.header.stamp))

        def on_act(msg):
            if st['rec']:
                st['acts'].setdefault(to_ns(msg.header.stamp), time.time_ns())
        if not args.no_monitor:
            node.create_subscription(PoseStamped, '/ee_pose_setpoint', on_pose, RECORD_QOS)
            node.create_subscription(JointState, '/actuator_setpoints', on_act, RECORD_QOS)
        start = node.create_client(Trigger, '/trajectory_planner/start')
        reset = node.create_client(Trigger, '/mock_driver/reset_statistics')
        spin_until, call = mon.spin_until, mon.call
        spin_until(lambda: mon.planner is not None and 'mock_driver' in mon.diag, 30.0,
                   'the suite')
        pids = dict(zip(group.names, (pr.pid for pr in group.procs)))
        for strategy in args.strategies:
            assert mon.set_parameter('redundancy_manager', 'strategy', strategy)[0]
            spin_until(lambda: mon.planner.split()[0] in ('idle', 'done'), 30.0, 'idle')
            deadline = time.monotonic() + 1.0
            spin_until(lambda: time.monotonic() > deadline, 2.0, 'settle')
            call(reset, Trigger.Request())
            st['poses'].clear()
            st['acts'].clear()
            st['rec'] = True
            cpu0 = {n: cpu_seconds(pid) for n, pid in pids.items()}
            t0 = time.monotonic()
            assert call(start, Trigger.Request()).success
            spin_until(lambda: mon.planner.startswith('running'), 30.0, 'running')
            spin_until(lambda: mon.planner == 'done', 60.0, 'done')
            wall = time.monotonic() - t0
            cpu = {n: 100.0 * (cpu_seconds(pid) - cpu0[n]) / wall for n, pid in pids.items()}
            deadline = time.monotonic() + 0.3
            spin_until(lambda: time.monotonic() > deadline, 2.0, 'tail')
            st['rec'] = False
            n_poses = len(st['poses'])
            mon.diag.pop('mock_driver', None)
            spin_until(lambda: 'mock_driver' in mon.diag, 5.0, 'mock diagnostics')
            md = mon.diag['mock_driver']
            lat = np.array([(st['acts'][s] - s) * 1e-6 for s in st['poses'] if s in st['acts']])
            at_monitor = (n_poses - len(lat), np.percentile(lat, 50), np.percentile(lat, 99)) \
                if len(lat) else None
            rows.append((strategy, n_poses, int(md['command_stamps']), at_monitor,
                         float(md['latency_ms_p50']), float(md['latency_ms_p99']),
                         float(md['latency_ms_max']), cpu, wall))
    finally:
        if mon is not None:
            mon.close()
        rclpy.try_shutdown()
        group.stop()
        group.cleanup_shm()           # this process's own segments, unmapped by now

    print(f'## Node suite: planner at {args.rate:g} Hz, mock driver at {args.mock_rate:g} Hz, '
          f't_I, {args.duration:g} s motion, one process per node ({os.cpu_count()} cores)\n')
    print('| strategy | pose setpoints | command stamps at mock_driver | lost at monitor | '
          'latency at mock p50 / p99 / max [ms] | at monitor p50 / p99 [ms] | '
          'CPU planner / manager / kinematics / mock [% of a core] | run [s] |')
    print('|---|---:|---:|---:|---|---|---|---:|')
    for s, n, stamps, at_monitor, p50, p99, mx, cpu, wall in rows:
        c = ' / '.join(f'{cpu[k]:.0f}' for k in (
            'trajectory_planner', 'redundancy_manager', 'kinematics', 'mock_driver'))
        lost, at_mon = (f'{at_monitor[0]}', f'{at_monitor[1]:.3f} / {at_monitor[2]:.3f}') \
            if at_monitor else ('-', '-')
        print(f'| {s} | {n or "-"} | {stamps} | {lost} | {p50:.3f} / {p99:.3f} / {mx:.3f} | '
              f'{at_mon} | {c} | {wall:.2f} |')
    print('\ncommand stamps at mock_driver count from the reset before the start to the end of '
          'the run plus the time to read its diagnostics (it keeps receiving the final pose), '
          'so it can exceed the pose setpoints counted during the run.')
    return 0


if __name__ == '__main__':
    sys.exit(main())
