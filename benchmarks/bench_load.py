"""
Load benchmark of the node suite: trajectories back to back at 1 kHz for a long time.

The four nodes run as separate processes (planner at ``--rate`` Hz, default 1000; mock
driver at 250 Hz); t_I runs again and again with ``--strategy`` (default discrete) for
``--duration`` seconds (default 600) after ``--warmup`` seconds (default 5) of the same
load that are not counted. A lean monitor in this process (EventsExecutor)
records the stamps of /ee_pose_setpoint and /actuator_setpoints and every actuator setpoint.
Per window of ``--window`` seconds it reports: pose setpoints, lost ones (a pose setpoint
with no actuator setpoint of its stamp 1 s later; settled every second, and once more one
second after the last window), the latency from the pose stamp to the receipt of the
actuator setpoint here (p50, p99, max), the resident memory of every node process, and at
the end the audit of every actuator setpoint (nothing unsafe) and the kinematics' refusals.

``--observer counters`` measures the suite without that observer (its two 1 kHz
subscriptions cost the 2-core machine about a quarter of a core): the monitor subscribes to
nothing faster than /diagnostics. The planner starts at 1 Hz; the counters of the pose
setpoints published (planner), received and turned into actuator setpoints (kinematics) and
the actuator setpoints received (mock driver) are read when the three agree on the stamp of
the last setpoint, then the planner goes to ``--rate``; at the end it goes back to 1 Hz and
the counters are read the same way, so that every setpoint of the run is accounted for
exactly: lost = published by the planner - received by the mock driver, split into vanished
on the way to kinematics, not turned into an actuator setpoint (refused, with the reason in
the kinematics' log) and vanished on the way to the driver. Per window (from the nodes'
diagnostics, up to 1 s old: the windows need not add up to the exact tally): pose
setpoints, the kinematics' refusals, the latency from the pose stamp to the driver's receipt
(its statistics of the last 20 000 commands). No audit (no actuator setpoint is recorded).

Run: ``.venv/bin/python benchmarks/bench_load.py [--duration 600] [--json out.json]``
(sets LOCALHOST discovery and a random ROS_DOMAIN_ID unless given). Prints a Markdown table;
exits 1 if a setpoint was lost or the audit found anything (the CI test runs it for 30 s).
"""

import argparse
import json
import math
import os
import sys
import tempfile
import time

import numpy as np
from rrr_redundancy.testing.processes import (cpu_seconds, local_ros_environment,
                                              ProcessGroup, rss_mb)

NODES = ('trajectory_planner', 'redundancy_manager', 'kinematics', 'mock_driver')
#: the planner's rate (Hz) while the counters are read (--observer counters)
SLOW_HZ = 1.0


def main(argv=None):
    """Run the load benchmark; print the table; return 0 if nothing was lost or unsafe."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--duration', type=float, default=600.0, help='total time (s)')
    p.add_argument('--window', type=float, default=60.0, help='report window (s)')
    p.add_argument('--warmup', type=float, default=5.0,
                   help='load before the first window, not counted (start-up transients)')
    p.add_argument('--rate', type=float, default=1000.0)
    p.add_argument('--mock-rate', type=float, default=250.0)
    p.add_argument('--strategy', default='discrete')
    p.add_argument('--observer', choices=('setpoints', 'counters'), default='setpoints',
                   help='setpoints: record every setpoint here (latency, loss per stamp, '
                   'audit); counters: only the counters of the nodes (see above)')
    p.add_argument('--json', help='also write the figures to this JSON file')
    args = p.parse_args(argv)
    local_ros_environment('bench-load-log-')

    from bench_monitor import LeanMonitor
    from geometry_msgs.msg import PoseStamped
    import rclpy
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    from rrr_redundancy.testing.monitor import RECORD_QOS
    from rrr_redundancy.runtime.audit import audit_commands
    from rrr_redundancy.runtime.gates import JOINT_NAMES
    from rrr_redundancy.runtime.messages import joint_values, planar, to_ns
    from rrr_redundancy.trajectories import load_trajectories

    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0)['t_I']
    v0 = traj.vertices[0]
    group = ProcessGroup(log_dir=tempfile.mkdtemp(prefix='bench-load-'))
    params = {'mock_driver': {'rate_hz': args.mock_rate,
                              'initial_pose': [float(v0[0]), float(v0[1]), 0.0]},
              'kinematics': {}, 'redundancy_manager': {'strategy': args.strategy},
              'trajectory_planner': {'rate_hz': args.rate}}
    counters = args.observer == 'counters'
    if counters:
        params['trajectory_planner']['rate_hz'] = SLOW_HZ
    rclpy.init()
    mon = None
    windows, audit, refused, behind, runs = [], [], None, None, 0
    try:
        for n in NODES[::-1]:
            group.start(n, params[n])
        mon = LeanMonitor('bench_load', group)
        node, spin_until = mon.node, mon.spin_until
        st = {'poses': {}, 'acts': {}, 'cmds': []}

        def on_pose(msg):
            st['poses'][to_ns(msg.header.stamp)] = planar(msg.pose)

        def on_act(msg):
            stamp = to_ns(msg.header.stamp)
            st['acts'].setdefault(stamp, time.time_ns())
            v = joint_values(msg, JOINT_NAMES)
            st['cmds'].append((stamp, *[v[n][0] if v else math.nan for n in JOINT_NAMES]))
        if not counters:
            node.create_subscription(PoseStamped, '/ee_pose_setpoint', on_pose, RECORD_QOS)
            node.create_subscription(JointState, '/actuator_setpoints', on_act, RECORD_QOS)
        start = node.create_client(Trigger, '/trajectory_planner/start')

        def set_rate(hz):
            ok, why = mon.set_parameter('trajectory_planner', 'rate_hz', float(hz))
            if not ok:
                raise RuntimeError(f'rate_hz {hz} refused: {why}')

        def tally():
            """Read the counters when the last setpoint went through all three (at 1 Hz)."""
            t = time.monotonic()
            keys = {'trajectory_planner': ('ticks', 'last_stamp_ns'),
                    'kinematics': ('pose_setpoints', 'last_pose_stamp_ns', 'published',
                                   'last_published_stamp_ns', 'refused'),
                    'mock_driver': ('command_stamps', 'last_command_stamp_ns')}

            def agreed():
                """Return the counters if fresh and at the same last setpoint, else None."""
                if any(mon.diag_at.get(n, 0.0) <= t for n in keys):
                    return None
                c = {f'{n}.{k}': int(mon.diag[n][k]) for n, ks in keys.items() for k in ks}
                same = (c['trajectory_planner.last_stamp_ns'] ==
                        c['kinematics.last_pose_stamp_ns'] ==
                        c['kinematics.last_published_stamp_ns'] ==
                        c['mock_driver.last_command_stamp_ns'])
                return c if same else None
            for _ in range(4):         # the 1 Hz timers keep their phases: a new tick timer
                deadline = time.monotonic() + 6.0           # if they never agree
                counts = agreed()
                while counts is None and time.monotonic() < deadline:
                    mon.spin_once()
                    counts = agreed()
                if counts is not None:
                    return counts
                set_rate(SLOW_HZ)
                t = time.monotonic()
            raise TimeoutError('the counters of planner, kinematics and driver never agreed on '
                               f'the last setpoint\n{group.tail()}')

        spin_until(lambda: mon.planner is not None and 'kinematics' in mon.diag and
                   start.service_is_ready() and (counters or len(st['acts']) > 100), 60.0,
                   'the suite and its actuator setpoints')
        if counters:
            count0 = tally()
            set_rate(args.rate)
        pids = dict(zip(group.names, (pr.pid for pr in group.procs)))
        mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
        t_warm = time.monotonic() + args.warmup
        while time.monotonic() < t_warm:             # the same load, not counted
            if mon.planner in ('idle', 'done'):
                fut = start.call_async(Trigger.Request())
                spin_until(fut.done, 10.0, 'start')
                spin_until(lambda: mon.planner not in ('idle', 'done'), 10.0, 'running')
            mon.spin_once()
        kept_cmds, kept_poses = [], []
        win = {'lat': [], 'lost': 0, 'poses': 0}

        def mature(cut):
            """Settle the pose setpoints stamped up to ``cut`` (ns): latency or lost."""
            poses, acts = st['poses'], st['acts']
            done = [s for s in poses if s <= cut]
            for s in [s for s in done if s < t0_ns]:  # stamped in the warm-up: not counted
                del poses[s]
                acts.pop(s, None)
            done = [s for s in done if s >= t0_ns]
            for s in done:
                got = acts.pop(s, None)
                if got is None:
                    win['lost'] += 1
                else:
                    win['lat'].append((got - s) * 1e-6)
            win['poses'] += len(done)
            if done:
                kept_poses.append(np.array([(s, *poses.pop(s)) for s in done]))
            for s in [s for s in acts if s <= cut]:
                del acts[s]                          # (a pose setpoint the monitor missed)
            cmds, st['cmds'] = st['cmds'], []
            if cmds:
                kept_cmds.append(np.array(cmds))

        t_end = time.monotonic() + args.duration
        t_window = t_mature = time.monotonic()
        cpu0 = {n: cpu_seconds(pid) for n, pid in pids.items()}
        # counted: the pose setpoints stamped from now on (an actuator setpoint can arrive
        # here before its pose setpoint: clearing the records instead would lose it)
        t0_ns = time.time_ns()
        st['cmds'].clear()
        kin0 = {k: int(mon.diag['kinematics'][k])            # (start-up refusals: before
                for k in ('refused', 'delta_behind_setpoints')}   # the first delta)
        if counters:
            last_counts = (int(mon.diag['trajectory_planner']['ticks']), kin0['refused'])
        last_start = time.monotonic()
        while time.monotonic() < t_end:
            if time.monotonic() - last_start > 30.0:
                raise RuntimeError(f'no run completed for 30 s: planner {mon.planner!r}\n'
                                   f'{group.tail()}')
            if mon.planner in ('idle', 'done'):
                fut = start.call_async(Trigger.Request())
                spin_until(fut.done, 10.0, 'start')
                runs += 1
                last_start = time.monotonic()
                spin_until(lambda: mon.planner not in ('idle', 'done'), 10.0, 'running')
            mon.spin_once()
            now = time.monotonic()
            # a pose setpoint older than 1 s must have its actuator setpoint; settled every
            # second in small batches (a whole window at once stalls this monitor for a few
            # hundred ms, and the queued setpoints would count that as latency)
            if now - t_mature >= 1.0 and not counters:
                t_mature = now
                mature(time.time_ns() - 1_000_000_000)
            if now - t_window < args.window and now < t_end:
                continue
            if now >= t_end:                          # the last second's setpoints: one more
                t_wait = now + 1.0                    # second of the same load, then settle
                while time.monotonic() < t_wait:
                    mon.spin_once()
                if not counters:
                    mature(time.time_ns() - 1_000_000_000)
                now = time.monotonic()
            wall = now - t_window
            lat = np.array(win['lat'])
            if counters:                              # the nodes' own figures
                kin, mock = mon.diag['kinematics'], mon.diag['mock_driver']
                ticks = int(mon.diag['trajectory_planner']['ticks'])
                win['poses'], win['lost'] = ticks - last_counts[0], \
                    int(kin['refused']) - last_counts[1]
                last_counts = (ticks, int(kin['refused']))
                lat_q = [float(mock[f'latency_ms_{q}']) for q in ('p50', 'p99', 'max')]
            else:
                lat_q = [float(np.percentile(lat, q)) if lat.size else math.nan
                         for q in (50, 99)] + [float(lat.max()) if lat.size else math.nan]
            cpu1 = {n: cpu_seconds(pid) for n, pid in pids.items()}
            windows.append({
                't_s': round(args.duration - max(t_end - now, 0.0), 1),
                'pose_setpoints': win['poses'], 'lost': win['lost'],
                'latency_ms_p50': lat_q[0], 'latency_ms_p99': lat_q[1],
                'latency_ms_max': lat_q[2],
                'rss_mb': {n: round(rss_mb(pid), 1) for n, pid in pids.items()},
                'cpu_pct': {n: round(100.0 * (cpu1[n] - cpu0[n]) / wall, 1) for n in pids}})
            win = {'lat': [], 'lost': 0, 'poses': 0}
            cpu0, t_window = cpu1, now
            print(f'window {len(windows)}: {windows[-1]}', file=sys.stderr, flush=True)
        kin = mon.diag.get('kinematics', {})
        refused, behind = (int(kin[k]) - kin0[k] for k in ('refused', 'delta_behind_setpoints'))
        if counters:                                  # the exact tally of the whole run
            spin_until(lambda: mon.planner in ('idle', 'done'), 30.0, 'the last run to end')
            set_rate(SLOW_HZ)
            count1 = tally()
            d = {k: count1[k] - count0[k] for k in count0 if not k.endswith('stamp_ns')}
            accounts = {
                'pose_setpoints': d['trajectory_planner.ticks'],
                'vanished_before_kinematics': d['trajectory_planner.ticks'] -
                d['kinematics.pose_setpoints'],
                'not_published_by_kinematics': d['kinematics.pose_setpoints'] -
                d['kinematics.published'],
                'kinematics_refusals': d['kinematics.refused'],
                'vanished_before_driver': d['kinematics.published'] -
                d['mock_driver.command_stamps']}
            counted_lost = d['trajectory_planner.ticks'] - d['mock_driver.command_stamps']
            refused = d['kinematics.refused']         # the same baseline as the tally
        cmds = np.concatenate(kept_cmds) if kept_cmds else np.zeros((0, 5))
        cmds = cmds[np.argsort(cmds[:, 0], kind='stable')] if len(cmds) else cmds
        pose_arr = np.concatenate(kept_poses + [np.array(
            [(s, *v) for s, v in st['poses'].items()]).reshape(-1, 4)])
        pose_by_stamp = {int(r[0]): tuple(r[1:]) for r in pose_arr}
        t0 = time.monotonic()
        audit = [] if counters else audit_commands(
            [(int(c[0]), *c[1:]) for c in cmds], mech, 2e-3, [(-2 * math.pi, 2 * math.pi)] * 3,
            [20.0, 20.0, 20.0, 3.0], 5e-3, 0.1, poses=pose_by_stamp, limit=10)
        if not counters:
            print(f'audit of {len(cmds)} actuator setpoints: {time.monotonic() - t0:.1f} s',
                  file=sys.stderr)
    finally:
        if mon is not None:
            mon.close()
        rclpy.try_shutdown()
        group.stop()
        group.cleanup_shm()           # this process's own segments, unmapped by now

    lost_total = counted_lost if counters else sum(w['lost'] for w in windows)
    first, last = windows[0], windows[-1]
    growth = {n: round(last['rss_mb'][n] - first['rss_mb'][n], 1) for n in NODES}
    print(f'## Load: {args.duration:g} s at {args.rate:g} Hz, {args.strategy}, t_I back to '
          f'back ({runs} runs), one process per node ({os.cpu_count()} cores), observer: '
          f'{args.observer}\n')
    print(f'| window end [s] | pose setpoints | {"refused" if counters else "lost"} | '
          'latency p50 / p99 / max [ms] | '
          'RSS planner / manager / kinematics / mock [MB] | CPU [% of a core] |')
    print('|---:|---:|---:|---|---|---|')
    for w in windows:
        print(f"| {w['t_s']:g} | {w['pose_setpoints']} | {w['lost']} | "
              f"{w['latency_ms_p50']:.3f} / {w['latency_ms_p99']:.3f} / "
              f"{w['latency_ms_max']:.3f} | "
              f"{' / '.join(str(w['rss_mb'][n]) for n in NODES)} | "
              f"{' / '.join(str(w['cpu_pct'][n]) for n in NODES)} |")
    print(f'\nlost setpoints: {lost_total}; RSS growth first -> last window [MB]: {growth}; '
          f'kinematics refusals: {refused}; setpoints whose delta was behind the latest of '
          f'the manager (catching up after a lag): {behind}; audit of every actuator setpoint: '
          f'{"not run (nothing recorded)" if counters else audit[:5] if audit else "clean"}')
    if counters:
        print(f'\nexact tally from the first switch to {args.rate:g} Hz to the end (warm-up '
              f'included): {accounts}')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as fh:
            json.dump({'windows': windows, 'lost': lost_total, 'rss_growth_mb': growth,
                       'refused': refused, 'delta_behind_setpoints': behind,
                       'audit': audit, 'runs': runs, 'observer': args.observer,
                       'accounts': accounts if counters else None}, fh, indent=1)
    return 0 if lost_total == 0 and not audit else 1


if __name__ == '__main__':
    sys.exit(main())
