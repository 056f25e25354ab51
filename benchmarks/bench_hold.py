"""
Benchmark of the operator's hold: from the service call to the first changed sample.

The four nodes run as their own processes with their defaults (mock driver). For each of
``--holds`` runs of t_I (1.5 s motion, single strategy: no reconfiguration to wait at), the
benchmark calls /trajectory_planner/hold at a random time while the trajectory runs. It
records every /actuator_trajectory kinematics sends (raw: only the stamps and positions are
read) and finds the first sample that differs from what was in effect before the call: the
first sample the actuators execute differently (samples beyond the end of what was in
effect are extensions, not changes). The reaction is that sample's time minus the
time of the call; the trajectory carrying it must have arrived before it ("in time"). It
also checks that the motion ends at rest within the hold ramp. Prints a Markdown table.

Run: ``.venv/bin/python benchmarks/bench_hold.py [--holds 20] [--seed 1]``; ``--json FILE``
also writes the figures, ``--render FILE`` prints them again (:mod:`bench_results`).
"""

import argparse
import random
import sys
import tempfile
import time

import bench_results
import numpy as np
from rrr_redundancy.testing.processes import local_ros_environment, ProcessGroup

NODES = ('mock_driver', 'kinematics', 'redundancy_manager', 'trajectory_planner')


def _changed(effect, t, q):
    """
    Return (n,) whether each sample (times ``t``, positions ``q``) differs from ``effect``.

    Only where ``effect`` has a sample at the same time: a sample beyond what was in
    effect extends it, and is no change (a trajectory still queued at the call, for one).
    """
    et, eq = effect.window(int(t[0]), int(t[-1]) + 1)
    idx = np.minimum(np.searchsorted(et, t), max(len(et) - 1, 0))
    known = (idx < len(et)) & (et[idx] == t) if len(et) else np.zeros(len(t), bool)
    out = np.zeros(len(t), bool)
    out[known] = np.any(np.abs(eq[idx[known]] - q[known]) > 1e-12, axis=1)
    return out


def tables(f: dict) -> str:
    """Return the Markdown table of the figures ``f`` (as written by ``--json``)."""
    n = len(f['reactions_ms'])
    reactions = np.array([r for r in f['reactions_ms'] if r is not None])
    return '\n'.join([
        f"Hold reaction: {n} holds at random times in segment 0 of t_I (seed {f['seed']}), "
        f"one process per node; {f['machine']}; commit {f['commit']}, {f['utc']} UTC.", '',
        '| holds | reaction p50 / p99 / max [ms] | changes in time | at rest at the end |',
        '|---:|---|---:|---:|',
        f'| {n} | {np.percentile(reactions, 50):.1f} / {np.percentile(reactions, 99):.1f} / '
        f'{reactions.max():.1f} | {sum(1 for r in f["in_time"] if r)} / {n} | '
        f'{sum(1 for r in f["at_rest"] if r)} / {n} |', '',
        'reaction: the first actuator sample that differs from what was in effect at the '
        'call, minus the time of the call (the planner splices a hold its lead_time, 45 ms, '
        'ahead).']) + '\n'


def main(argv=None):
    """Run the benchmark and print the table."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--holds', type=int, default=20)
    p.add_argument('--seed', type=int, default=1)
    bench_results.add_arguments(p)
    args = p.parse_args(argv)
    if bench_results.render(args, tables):
        return 0
    local_ros_environment('bench-hold-log-')
    origin = bench_results.provenance()

    from bench_monitor import LeanMonitor
    import rclpy
    from std_srvs.srv import SetBool, Trigger
    from trajectory_msgs.msg import JointTrajectory

    from rrr_redundancy.config import config_file
    from rrr_redundancy.nodes.common import TRAJECTORY_QOS
    from rrr_redundancy.runtime.messages import as_arrays
    from rrr_redundancy.runtime.timeline import Timeline
    from rrr_redundancy.trajectories import load_trajectories

    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0, duration=1.5)['t_I']
    v0 = traj.vertices[0]
    rng = random.Random(args.seed)
    group = ProcessGroup(log_dir=tempfile.mkdtemp(prefix='bench-hold-'))
    params = {'mock_driver': {'initial_pose': [float(v0[0]), float(v0[1]), 0.0]},
              'kinematics': {}, 'redundancy_manager': {'strategy': 'single'},
              'trajectory_planner': {'duration': 1.5}}
    rclpy.init()
    mon = None
    rows = []
    try:
        for n in NODES:
            group.start(n, params[n])
        mon = LeanMonitor('bench_hold', group)
        got = []                                # (receipt ns, t_ns (n,), q (n, 4))

        def on_traj(data):
            tr = as_arrays(data)
            got.append((time.time_ns(), tr.stamp_ns + tr.time_from_start_ns, tr.positions))
        mon.node.create_subscription(JointTrajectory, '/actuator_trajectory', on_traj,
                                     TRAJECTORY_QOS, raw=True)
        start = mon.node.create_client(Trigger, '/trajectory_planner/start')
        hold = mon.node.create_client(SetBool, '/trajectory_planner/hold')
        mon.spin_until(mon.suite_ready, 30.0, 'the suite')
        for _ in range(args.holds):
            mon.spin_until(lambda: mon.planner.split()[0] in ('idle', 'done'), 30.0, 'idle')
            assert mon.call(start, Trigger.Request()).success
            mon.spin_until(lambda: mon.planner.startswith('running 0'), 10.0, 'running')
            wait = time.monotonic() + rng.uniform(0.02, 0.4)
            mon.spin_until(lambda: time.monotonic() > wait, 2.0, 'the random time')
            mon.executor.spin_once(timeout_sec=0.0)     # what has come is in effect
            before = len(got)
            effect = Timeline(4)
            for _, t, q in got:
                effect.add(t, q)
            t_call = time.time_ns()
            res = mon.call(hold, SetBool.Request(data=True))
            assert res.success, res.message
            mon.spin_until(lambda: mon.planner.startswith('held'), 5.0, 'held')
            reaction = in_time = None
            for receipt, t, q in got[before:]:
                changed = _changed(effect, t, q)
                if changed.any():
                    first = int(t[int(np.argmax(changed))])
                    reaction = (first - t_call) * 1e-6
                    in_time = receipt < first
                    break
                effect.add(t, q)
            later = Timeline(4)
            for _, t, q in got:
                later.add(t, q)
            tail = later.values[later.t_ns >= later.t_ns[-1] - 50_000_000]
            rest = bool(np.all(tail == tail[-1]))
            rows.append((reaction, in_time, rest))
            assert mon.call(hold, SetBool.Request(data=False)).success
            mon.spin_until(lambda: mon.planner == 'done', 30.0, 'the end of the run')
    finally:
        try:
            if mon is not None:
                mon.close()
        finally:                                     # the nodes go whatever happened above
            rclpy.try_shutdown()
            group.stop()
            group.cleanup_shm()

    figures = {**origin, 'seed': args.seed,
               'reactions_ms': [r[0] for r in rows], 'in_time': [r[1] for r in rows],
               'at_rest': [r[2] for r in rows]}
    print(tables(figures), end='')
    bench_results.write(args, figures)
    return 0


if __name__ == '__main__':
    sys.exit(main())
