"""
What the elements of the node suite cost in rclpy 7.1 (Jazzy) on this machine.

A timer, a publication, a subscription, with messages built in Python or as CDR bytes; and
the conversions of the data plane's messages, through rclpy or the suite's CDR codec.

Each element runs alone in its own process, in the EventsExecutor the nodes use, for
``--seconds`` s; subscriptions are fed by a second process publishing CDR bytes, whose CPU
is in its own row. Prints a Markdown table of the CPU of each process (user + system time
over wall time, % of one core) and, beside it, the cost per event (ms of CPU per callback)
once the idle node's CPU is taken off. This is where the budget of the suite's processes
goes: a node pays its idle floor, plus each of its timers, streams and subscriptions at
its rate. A second table times, in this process, building and serializing a message and
reading one back, through rclpy and through :mod:`rrr_redundancy.runtime.cdr`.

Run: ``.venv/bin/python benchmarks/bench_rclpy.py [--seconds 20] [--rate 100]``
(LOCALHOST discovery and a random ROS_DOMAIN_ID unless set); ``--json FILE`` also writes the
figures, ``--render FILE`` prints them again (:mod:`bench_results`).
"""

import argparse
import math
import subprocess
import sys
import tempfile
import time

import bench_results
from rrr_redundancy.testing.processes import cpu_seconds, local_ros_environment

CHILD = r"""
import signal, sys
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.serialization import serialize_message
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from rrr_redundancy.nodes.common import STREAM_QOS
from rrr_redundancy.runtime.messages import joint_state, pose_stamped

kind, rate = sys.argv[1], float(sys.argv[2])
rclpy.init()
node = rclpy.create_node('bench_' + kind)
stop = []
signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
names = ('theta_1', 'theta_2', 'theta_3', 'delta')
count = [0]


def tick_empty():
    count[0] += 1


if kind == 'timer':
    node.create_timer(1.0 / rate, tick_empty)
elif kind in ('pose_msg', 'pose_raw', 'joints_msg', 'joints_raw'):
    msg_type = PoseStamped if kind.startswith('pose') else JointState
    pub = node.create_publisher(msg_type, '/bench_stream', STREAM_QOS)

    def build(i):
        if kind.startswith('pose'):
            return pose_stamped((0.1, 0.2, 0.3), i * 1000)
        return joint_state(names, [0.1, 0.2, 0.3, 0.01], [0.0] * 4, i * 1000)

    raw = serialize_message(build(0))

    def tick_publish():
        count[0] += 1
        if kind.endswith('_raw'):
            pub.publish(raw)
        else:
            pub.publish(build(count[0]))
    node.create_timer(1.0 / rate, tick_publish)
elif kind in ('sub_msg', 'sub_raw'):
    def on_msg(msg):
        count[0] += 1
    node.create_subscription(JointState, '/bench_stream', on_msg, STREAM_QOS,
                             raw=kind == 'sub_raw')
executor = EventsExecutor()
executor.add_node(node)
try:
    while not stop and rclpy.ok():
        executor.spin_once(timeout_sec=0.1)
finally:
    print(count[0], flush=True)
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
"""

CASES = (
    ('idle node', 'idle', None),
    ('timer, empty callback', 'timer', None),
    ('timer + PoseStamped built and published', 'pose_msg', None),
    ('timer + PoseStamped published as CDR bytes', 'pose_raw', None),
    ('timer + JointState built and published', 'joints_msg', None),
    ('timer + JointState published as CDR bytes', 'joints_raw', None),
    ('JointState subscription, message', 'sub_msg', 'joints_raw'),
    ('JointState subscription, CDR bytes (raw=True)', 'sub_raw', 'joints_raw'),
)


def _run(kind, feeder, seconds, rate):
    """Return (CPU % of the element's process, of its feeder's or None, callbacks)."""
    def spawn(k):
        return subprocess.Popen([sys.executable, '-c', CHILD, k, str(rate)],
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True)
    procs = [spawn(kind)] + ([spawn(feeder)] if feeder else [])
    try:
        time.sleep(3.0)                                     # start-up and discovery
        c0 = [cpu_seconds(p.pid) for p in procs]
        t0 = time.monotonic()
        time.sleep(seconds)
        wall = time.monotonic() - t0
        cpu = [100.0 * (cpu_seconds(p.pid) - c) / wall for p, c in zip(procs, c0)]
    finally:
        for p in procs:
            p.terminate()
        outs = []
        for p in procs:
            try:
                outs.append(p.communicate(timeout=10)[0])
            except subprocess.TimeoutExpired:
                p.kill()
                outs.append(p.communicate()[0] or '0')
    return cpu[0], (cpu[1] if feeder else None), int((outs[0].split() or ['0'])[-1])


def _best_us(fn, repeat=200):
    """Return the best of 5 means of ``repeat`` calls (us)."""
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeat * 1e6)
    return best


def codec_rows():
    """Return (message, rclpy write us, codec write us, rclpy read us, codec read us)."""
    import numpy as np
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    from rrr_redundancy.runtime.messages import (as_arrays, joint_state, joint_state_bytes,
                                                 joint_state_of, joint_trajectory,
                                                 trajectory_bytes)
    names = ('theta_1', 'theta_2', 'theta_3', 'delta')
    n = 200
    t = 1_797_320_000_000_000_000 + np.arange(n, dtype=np.int64) * 1_000_000
    q = np.random.default_rng(0).normal(size=(n, 4))
    data = trajectory_bytes(names, t, q, q, q)
    js = joint_state_bytes(names, q[0], q[1], int(t[0]))
    return [
        (f'JointTrajectory, {n} points of 4 joints (p, v, a)',
         _best_us(lambda: serialize_message(joint_trajectory(names, t, q, q, q)), 5),
         _best_us(lambda: trajectory_bytes(names, t, q, q, q), 20),
         _best_us(lambda: as_arrays(deserialize_message(data, JointTrajectory)), 5),
         _best_us(lambda: as_arrays(data), 20)),
        ('JointState, 4 joints (p, v)',
         _best_us(lambda: serialize_message(joint_state(names, q[0], q[1], int(t[0])))),
         _best_us(lambda: joint_state_bytes(names, q[0], q[1], int(t[0]))),
         _best_us(lambda: joint_state_of(deserialize_message(js, JointState))),
         _best_us(lambda: joint_state_of(js)))]


def tables(f: dict) -> str:
    """Return the Markdown tables of the figures ``f`` (as written by ``--json``)."""
    rate = f['rate']
    idle = f['elements'][0][1]
    lines = [f"rclpy elements at {rate:g} Hz, {f['seconds']:g} s each, EventsExecutor; "
             f"{f['machine']}; commit {f['commit']}, {f['utc']} UTC.", '',
             '| element | CPU [% of a core] | callbacks (start-up included) | CPU per callback '
             'above idle [ms] | feeder CPU [%] |', '|---|---:|---:|---:|---:|']
    for label, cpu, feeder, n in f['elements']:
        per = 10.0 * (cpu - idle) / rate if n else float('nan')     # ms per callback
        lines.append(f'| {label} | {cpu:.2f} | {n} | {per:.3f} | '
                     f'{"" if feeder is None else f"{feeder:.2f}"} |')
    lines += ['', 'Messages: build and serialize, deserialize and read (us, best of 5):', '',
              '| message | rclpy write | codec write | rclpy read | codec read |',
              '|---|---:|---:|---:|---:|']
    for label, *us in f['codec']:
        lines.append(f'| {label} | ' + ' | '.join(f'{u:.1f}' for u in us) + ' |')
    return '\n'.join(lines) + '\n'


def main(argv=None):
    """Run every case and print the tables."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--seconds', type=float, default=20.0, help='measured time per case (s)')
    p.add_argument('--rate', type=float, default=100.0, help='rate of every element (Hz)')
    bench_results.add_arguments(p)
    args = p.parse_args(argv)
    if bench_results.render(args, tables):
        return 0
    local_ros_environment('bench-rclpy-log-')
    origin = bench_results.provenance()
    tempfile.tempdir = None
    rows = [[label, *_run(kind, feeder, args.seconds, args.rate)]
            for label, kind, feeder in CASES]
    figures = {**origin, 'seconds': args.seconds, 'rate': args.rate, 'elements': rows,
               'codec': [list(r) for r in codec_rows()]}
    print(tables(figures), end='')
    bench_results.write(args, figures)
    return 0


if __name__ == '__main__':
    sys.exit(main())
