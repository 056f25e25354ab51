"""
Benchmark of the node suite on the trajectory plane: back-to-back runs with the mock.

The four nodes run as their own processes with their defaults (1 ms samples, 400 ms
preview, chunks at 10 Hz and after every command, 100 Hz monitor streams, the mock at
1 kHz in 10 ms batches), plus an idle rclpy node as the reference of what a process costs
doing nothing. The benchmark process starts t_I again as soon as a run is done, cycling
through ``--strategies``, for ``--seconds`` s (60 s by default; 600 s for the 10-minute
soak), and reads everything else from /diagnostics. Prints a Markdown table of

* CPU of each process over the whole loop (user + system time over wall time, % of one
  core; the manager's with its planning worker process) and their sum;
* where it goes: the CPU of each node's five costliest callbacks (their rate, CPU per call
  and share, from ``callback_cpu`` in the diagnostics: the executor thread's CPU time in
  each subscription and timer), their sum, and the rest (the executor's and the
  middleware's own threads);
* resident memory growth of each process from the end of the warm-up runs to the end,
  and per minute;
* the same per window of the loop (``--window``, 60 s by default, closed at the end of the
  first run past it): runs, CPU of the four nodes, memory growth of each, trajectories late
  at the mock;
* runs completed, faults, and what was lost: task or actuator trajectories refused
  (kinematics, mock), trajectories published by kinematics and not received by the mock,
  samples already past at the manager that no earlier chunk had forwarded, mock limit
  events;
* trajectories that arrived at the mock after their first point ("late") and the lead
  time (arrival before the first point) p1 / p50 / min.

Run: ``.venv/bin/python benchmarks/bench_nodes.py [--seconds 60] [--strategies discrete
continuous] [--set trajectory_planner.publish_rate_hz=20.0 ...]`` (LOCALHOST discovery and
a random ROS_DOMAIN_ID unless set); ``--set`` gives one node a parameter, to compare.
``--json FILE`` also writes the figures, with the commit, the machine and the time;
``--render FILE`` prints the tables of such a file again (the docs' tables of a committed
run in ``benchmarks/results/`` are that text).
"""

import argparse
import subprocess
import sys
import tempfile
import time

import bench_results
from rrr_redundancy.testing.processes import (cpu_seconds, local_ros_environment,
                                              ProcessGroup, rss_mb)
import yaml

NODES = ('trajectory_planner', 'redundancy_manager', 'kinematics', 'mock_driver')
IDLE = ('import rclpy, rclpy.executors\nrclpy.init()\nn = rclpy.create_node("bench_idle")\n'
        'try:\n    rclpy.spin(n)\nexcept (KeyboardInterrupt, '
        'rclpy.executors.ExternalShutdownException):\n    pass\n')


def _tree_cpu(pid: int) -> float:
    """Return the CPU seconds of a process and of its live children (the planning worker)."""
    total = cpu_seconds(pid)
    try:
        with open(f'/proc/{pid}/task/{pid}/children', encoding='utf-8') as fh:
            kids = [int(k) for k in fh.read().split()]
    except OSError:
        kids = []
    for k in kids:
        try:
            total += cpu_seconds(k)
        except OSError:
            pass
    return total


def _diag(mon, node, key, default='nan'):
    return mon.diag.get(node, {}).get(key, default)


def _callbacks(mon, node):
    from rrr_redundancy.nodes.common import parse_callback_cpu
    return parse_callback_cpu(_diag(mon, node, 'callback_cpu', ''))


def _late(mon) -> int:
    """Return the mock's count of late trajectories so far (its latest diagnostics)."""
    try:
        return int(_diag(mon, 'mock_driver', 'late', '0'))
    except ValueError:
        return 0


def _window(w0, w1, t0) -> dict:
    """Return the figures of one window between two (time, runs, cpu, rss, late) marks."""
    wall = w1[0] - w0[0]
    return {'end_s': w1[0] - t0, 'seconds': wall, 'runs': w1[1] - w0[1],
            'cpu_percent_nodes': sum(100.0 * (w1[2][n] - w0[2][n]) / wall for n in NODES),
            'rss_growth_mb': {n: w1[3][n] - w0[3][n] for n in NODES},
            'late': w1[4] - w0[4]}


def _callback_rows(cpu, calls0, calls, wall):
    """Return where each process's CPU goes: {node: {callbacks, in_callbacks, rest}}."""
    out = {}
    for n in NODES:
        rows = []
        for name, (k, ms) in calls[n].items():
            k0, ms0 = calls0[n].get(name, (0, 0.0))
            if k > k0:
                rows.append((ms - ms0, name, (k - k0) / wall, (ms - ms0) / (k - k0)))
        rows.sort(reverse=True)
        total = sum(r[0] for r in rows) / wall / 10.0
        out[n] = {'callbacks': [[name, hz, per, ms / wall / 10.0]
                                for ms, name, hz, per in rows[:5]],
                  'in_callbacks': total, 'rest': cpu[n] - total}
    return out


def tables(f: dict) -> str:
    """
    Return the Markdown tables of the figures ``f`` (as written by ``--json``).

    ``bench_nodes.py --render FILE.json`` prints them again from a file: the docs' tables of
    a committed run are this text (test/test_docs_benchmarks.py checks it).
    """
    cpu = f['cpu_percent']
    lines = [f"Node suite, trajectory plane: {f['runs']} runs of t_I ({f['duration']:g} s "
             f"motion; {', '.join(f['strategies'])}) back to back in {f['seconds']:.0f} s, "
             f"one process per node; {f['machine']}; commit {f['commit']}, "
             f"{f['utc']} UTC.", '',
             '| process | CPU [% of a core] | memory growth [MB] | per minute [MB] |',
             '|---|---:|---:|---:|']
    per_minute = f.get('rss_growth_mb_per_minute') or {
        n: 60.0 * v / f['seconds'] for n, v in f['rss_growth_mb'].items()}
    for n in (*NODES, 'idle rclpy node'):
        lines.append(f"| {n} | {cpu[n]:.1f} | {f['rss_growth_mb'][n]:+.1f} | "
                     f'{per_minute[n]:+.2f} |')
    lines += [f"| **the four nodes** | **{f['cpu_percent_nodes']:.1f}** | | |", '',
              '| process | callback: rate [Hz], CPU per call [ms], CPU [% of a core] | in '
              'callbacks [%] | rest: executor and middleware threads [%] |',
              '|---|---|---:|---:|']
    for n in NODES:
        c = f['where'][n]
        text = '; '.join(f'{name} {hz:.0f}, {per:.2f}, {share:.1f}'
                         for name, hz, per, share in c['callbacks'])
        lines.append(f"| {n} | {text} | {c['in_callbacks']:.1f} | {c['rest']:.1f} |")
    r, lost, lead = f['refused'], f['not_received'], f['lead_ms']
    lines += ['', '| runs | faults | refused: manager / kinematics / mock | not received: '
              'kinematics / mock | samples dropped by the manager | mock limit events | '
              'late at the mock | lead p1 / p50 / min [ms] |',
              '|---:|---:|---|---|---:|---:|---:|---|',
              f"| {f['runs']} | {f['faults']} | {r['manager']} / {r['kinematics']} / "
              f"{r['mock']} | {lost['kinematics']} / {lost['mock']} | "
              f"{f['dropped_samples']} | {f['limit_events']} | {f['late']} | "
              f"{lead['p1']:.1f} / {lead['p50']:.1f} / {lead['min']:.1f} |"]
    if f.get('windows'):
        short = ('planner', 'manager', 'kinematics', 'mock')
        lines += ['', '| window [s] | runs | CPU, the four nodes [%] | memory growth [MB]: '
                  + ' / '.join(short) + ' | late at the mock |', '|---|---:|---:|---|---:|']
        for w in f['windows']:
            g = ' / '.join(f"{w['rss_growth_mb'][n]:+.1f}" for n in NODES)
            lines.append(f"| {w['end_s'] - w['seconds']:.0f}-{w['end_s']:.0f} | {w['runs']} | "
                         f"{w['cpu_percent_nodes']:.1f} | {g} | {w['late']} |")
    return '\n'.join(lines) + '\n'


def main(argv=None):
    """Run the benchmark and print the table."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--seconds', type=float, default=60.0, help='length of the loop (s)')
    p.add_argument('--duration', type=float, default=1.5, help='motion time of t_I (s)')
    p.add_argument('--window', type=float, default=60.0,
                   help='length of the windows reported one by one (s)')
    p.add_argument('--strategies', nargs='+',
                   default=['discrete', 'continuous', 'semi_continuous_optimal'])
    bench_results.add_arguments(p)
    p.add_argument('--set', action='append', default=[], metavar='NODE.NAME=VALUE',
                   help='a parameter of one node (a YAML value), e.g. '
                        'trajectory_planner.publish_rate_hz=10; repeatable')
    args = p.parse_args(argv)
    if bench_results.render(args, tables):
        return 0
    local_ros_environment('bench-nodes-log-')
    origin = bench_results.provenance()   # (at the start: the code the nodes run)

    from bench_monitor import LeanMonitor
    import rclpy
    from std_srvs.srv import Trigger

    from rrr_redundancy.config import config_file
    from rrr_redundancy.trajectories import load_trajectories

    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0,
                             duration=args.duration)['t_I']
    v0 = traj.vertices[0]
    group = ProcessGroup(log_dir=tempfile.mkdtemp(prefix='bench-nodes-'))
    params = {'mock_driver': {'initial_pose': [float(v0[0]), float(v0[1]), 0.0]},
              'kinematics': {}, 'redundancy_manager': {'strategy': args.strategies[0]},
              'trajectory_planner': {'duration': args.duration}}
    for item in args.set:
        node, _, value = item.partition('=')
        node, _, name = node.partition('.')
        if node not in params or not name or not value:
            p.error(f'--set {item!r}: expected NODE.NAME=VALUE with NODE one of {NODES}')
        params[node][name] = yaml.safe_load(value)
    rclpy.init()
    mon = idle = None
    runs = faults = 0
    try:
        for n in reversed(NODES):
            group.start(n, params[n])
        idle = subprocess.Popen([sys.executable, '-c', IDLE], env=group.env,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        mon = LeanMonitor('bench_nodes', group)
        start = mon.node.create_client(Trigger, '/trajectory_planner/start')
        mon.spin_until(mon.suite_ready, 30.0, 'the suite')
        pids = dict(zip(group.names, (pr.pid for pr in group.procs)))
        pids['idle rclpy node'] = idle.pid

        def one_run(strategy):
            nonlocal runs, faults
            ok, why = mon.set_parameter('redundancy_manager', 'strategy', strategy)
            assert ok, why
            mon.spin_until(lambda: mon.planner.split()[0] in ('idle', 'done'), 30.0, 'idle')
            res = mon.call(start, Trigger.Request())
            assert res.success, res.message
            mon.spin_until(lambda: mon.planner.split()[0] not in ('idle', 'done'), 10.0,
                           'the start')
            mon.spin_until(lambda: mon.planner == 'done' or mon.planner.startswith('held'),
                           60.0, 'the end of the run')
            if mon.planner != 'done':                  # only a fault holds the planner here
                faults += 1
                raise RuntimeError(f'the run stopped: {mon.planner}\n{group.tail()}')
            runs += 1

        for strategy in args.strategies:                     # warm-up, not counted
            one_run(strategy)
        runs = 0
        calls0 = {n: _callbacks(mon, n) for n in NODES}
        cpu0 = {n: _tree_cpu(pid) for n, pid in pids.items()}
        rss0 = {n: rss_mb(pid) for n, pid in pids.items()}
        t0 = time.monotonic()
        windows = []
        w0 = (t0, runs, cpu0, rss0, _late(mon))
        i = 0
        while time.monotonic() - t0 < args.seconds:
            one_run(args.strategies[i % len(args.strategies)])
            i += 1
            now = time.monotonic()
            if now - w0[0] >= args.window or now - t0 >= args.seconds:
                w = (now, runs, {n: _tree_cpu(pid) for n, pid in pids.items()},
                     {n: rss_mb(pid) for n, pid in pids.items()}, _late(mon))
                windows.append(_window(w0, w, t0))
                w0 = w
        wall = time.monotonic() - t0
        cpu = {n: 100.0 * (_tree_cpu(pid) - cpu0[n]) / wall for n, pid in pids.items()}
        calls = {n: _callbacks(mon, n) for n in NODES}
        rss = {n: rss_mb(pid) - rss0[n] for n, pid in pids.items()}
        # quiet: without the planner nothing flows, so the counts of every hop compare
        group.kill('trajectory_planner')
        quiet = time.monotonic() + 1.5
        mon.spin_until(lambda: time.monotonic() > quiet, 5.0, 'the quiet')
        for n in NODES[1:]:                                   # fresh diagnostics
            mon.diag.pop(n, None)
        mon.spin_until(lambda: all(n in mon.diag for n in NODES[1:]), 5.0,
                       'the diagnostics')
    finally:
        try:
            if mon is not None:
                mon.close()
            if idle is not None:
                idle.terminate()
                try:
                    idle.wait(10)
                except subprocess.TimeoutExpired:    # deaf to SIGTERM: it must not stay
                    idle.kill()
                    idle.wait(10)
        finally:                                     # the nodes go whatever happened above
            rclpy.try_shutdown()
            group.stop()
            group.cleanup_shm()

    def d(node, key):
        return _diag(mon, node, key)
    lost = (int(d('redundancy_manager', 'trajectories_published')) -
            int(d('kinematics', 'trajectories_received')),
            int(d('kinematics', 'trajectories_published')) -      # stops included
            int(d('mock_driver', 'trajectories_received')))
    figures = {
        **origin, 'duration': args.duration,
        'strategies': list(args.strategies), 'set': list(args.set),
        'runs': runs, 'faults': faults, 'seconds': wall, 'cpu_percent': cpu,
        'cpu_percent_nodes': sum(cpu[n] for n in NODES), 'rss_growth_mb': rss,
        'rss_growth_mb_per_minute': {n: 60.0 * v / wall for n, v in rss.items()},
        'windows': windows,
        'where': _callback_rows(cpu, calls0, calls, wall),
        'refused': {'manager': int(d('redundancy_manager', 'refused_trajectories')),
                    'kinematics': int(d('kinematics', 'refused')),
                    'mock': int(d('mock_driver', 'trajectories_rejected'))},
        'not_received': {'kinematics': lost[0], 'mock': lost[1]},
        'dropped_samples': int(d('redundancy_manager', 'dropped_samples')),
        'limit_events': int(d('mock_driver', 'limit_events')),
        'late': int(d('mock_driver', 'late')),
        'lead_ms': {k: float(d('mock_driver', f'lead_ms_{k}')) for k in ('p1', 'p50', 'min')}}
    print('## ' + tables(figures))
    print(f"trajectories: planner {d('trajectory_planner', 'trajectories_published')}, manager "
          f"{d('redundancy_manager', 'trajectories_received')} received / "
          f"{d('redundancy_manager', 'trajectories_published')} published, kinematics "
          f"{d('kinematics', 'trajectories_received')} received / "
          f"{d('kinematics', 'trajectories_published')} published, mock "
          f"{d('mock_driver', 'trajectories_received')} received")
    print('\nCounts are over the whole life of the nodes (the warm-up runs included); CPU and '
          'memory over the loop only.')
    bench_results.write(args, figures)
    return 0


if __name__ == '__main__':
    sys.exit(main())
