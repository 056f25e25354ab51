"""
rrr-mock-run: run one trajectory end to end on the mock hardware and print a summary.

Starts trajectory_planner, redundancy_manager, kinematics and mock_driver (each its own
process by default, ``--in-process`` for one process), records the run with a monitor node,
and prints strategy, switches, reconfiguration time, predicted and measured maximal errors
and min |det A| as a Markdown table. Exit status 0 when the run completed and every check
held (pose held during reconfigurations, delta within its limits, measured errors within the
first-order bound plus 10 %), 1 otherwise, 2 on bad options.

    rrr-mock-run [--trajectory t_I] [--phi-deg 0] [--strategy discrete] [--duration 1.5]
                 [--in-process] [--timeout 60] [--domain-id N] [--log-dir DIR]
                 [--record BAG]

``--record BAG`` records the run with the bag_recorder node (its own process, as
``ros2 bag record`` would be) into the new rosbag2 bag BAG (MCAP), which ``rrr-analyze BAG``
analyses.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import tempfile

from .processes import local_ros_environment, MOCK_DIRECT, ProcessGroup
from ..config import config_file

MARGIN = 1.1


def node_params(args, traj):
    """Return the parameter overrides of every node for this run."""
    phi = math.radians(args.phi_deg)
    v0 = traj.vertices[0]
    return {
        'trajectory_planner': {'trajectory': args.trajectory, 'phi': phi,
                               'duration': args.duration,
                               'trajectories_file': args.trajectories_file or ''},
        'redundancy_manager': {'strategy': args.strategy},
        'kinematics': {},
        'mock_driver': {'initial_pose': [float(v0[0]), float(v0[1]), phi]},
    }


def parse(argv=None):
    """Parse the command line."""
    p = argparse.ArgumentParser(prog='rrr-mock-run', description=__doc__.split('\n\n')[0])
    p.add_argument('--trajectory', default='t_I', help='name in config/trajectories.yaml')
    p.add_argument('--trajectories-file', default=None, help='another trajectories YAML')
    p.add_argument('--phi-deg', type=float, default=0.0, help='orientation (deg)')
    p.add_argument('--strategy', default='discrete', help='redundancy strategy')
    p.add_argument('--duration', type=float, default=1.5, help='motion time (s)')
    p.add_argument('--in-process', action='store_true',
                   help='run all nodes in this process (one executor)')
    p.add_argument('--timeout', type=float, default=60.0, help='give up after (s)')
    p.add_argument('--domain-id', type=int, default=None,
                   help='ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID, else a random one)')
    p.add_argument('--log-dir', default=None, help='keep the node logs here')
    p.add_argument('--record', default=None, metavar='BAG',
                   help='record the run into this new bag directory (rosbag2, MCAP)')
    return p.parse_args(argv)


def _prepare(args):
    from ..runtime.executor import check_strategy
    from ..trajectories import load_trajectories
    why = check_strategy(args.strategy)
    if why:
        raise ValueError(why)
    path = args.trajectories_file or config_file('trajectories.yaml')
    traj = load_trajectories(path, phi=math.radians(args.phi_deg), duration=args.duration,
                             names=[args.trajectory])[args.trajectory]
    return traj


def run_job(args, out=sys.stdout):
    """Run the job with parsed arguments; return (exit status, summary or None)."""
    try:
        traj = _prepare(args)
        if args.record and os.path.exists(args.record):
            raise ValueError(f'--record {args.record}: exists; a bag is written into a new '
                             f'directory')
    except (ValueError, OSError) as exc:
        print(f'rrr-mock-run: {exc}', file=sys.stderr)
        return 2, None
    local_ros_environment('rrr-mock-run-log-', args.domain_id)
    import rclpy

    from .monitor import Monitor, Session
    params = node_params(args, traj)
    group = ProcessGroup(log_dir=args.log_dir or tempfile.mkdtemp(prefix='rrr-mock-run-'))
    rclpy.init()
    nodes = []
    executor = None
    recorder = None
    try:
        if args.in_process:
            from rclpy.executors import SingleThreadedExecutor
            from rclpy.parameter import Parameter
            from ..nodes import kinematics, mock_driver, redundancy_manager, trajectory_planner
            classes = {'trajectory_planner': trajectory_planner.TrajectoryPlanner,
                       'redundancy_manager': redundancy_manager.RedundancyManager,
                       'kinematics': kinematics.Kinematics,
                       'mock_driver': mock_driver.MockDriver}
            executor = SingleThreadedExecutor()
            if args.record:                    # first: it records the others from their start
                from ..nodes.bag_recorder import BagRecorder
                recorder = BagRecorder(parameter_overrides=[
                    Parameter('output', value=os.path.abspath(args.record))])
                nodes.append(recorder)
                executor.add_node(recorder)
            for name, cls in classes.items():
                over = [Parameter(k, value=v) for k, v in params[name].items()]
                node = cls(parameter_overrides=over, cli_args=[
                    '--ros-args', *MOCK_DIRECT] if name == 'mock_driver' else None)
                nodes.append(node)
                executor.add_node(node)
        else:
            if args.record:                    # first: it records the others from their start
                group.start('bag_recorder', {'output': os.path.abspath(args.record)})
            for name in ('mock_driver', 'kinematics', 'redundancy_manager',
                         'trajectory_planner'):
                group.start(name, params[name])
        mon = Monitor()
        nodes.append(mon)
        if executor is not None:
            executor.add_node(mon)
        session = Session(mon, executor, check=None if args.in_process else group.check_alive)
        session.wait_ready(timeout=min(args.timeout, 30.0))
        if args.record:
            wait_recording(session, min(args.timeout, 30.0))
        session.spin_until(lambda: session.diagnostics('redundancy_manager').get(
            'strategy') == args.strategy and session.diagnostics(
            'redundancy_manager').get('planned_switches', '') != '', 10.0,
            "the manager's plan")
        rec = session.run(timeout=args.timeout)
        session.spin_for(1.1)                 # the manager's diagnostics after the run
        prediction = session.diagnostics('redundancy_manager')
        if recorder is not None:
            recorder.writer.close()
        elif args.record:
            code = group.kill('bag_recorder', signal.SIGINT, timeout=10.0)   # closes the bag
            if code != 0:
                raise RuntimeError(f'bag_recorder exited with status {code}')
        from ..actuator import DeltaActuator
        from ..mechanism import Mechanism
        from ..runtime.summary import analyze, table
        mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
        summary = analyze(rec, mech, DeltaActuator.for_mechanism(mech), traj.vertex_times)
        print(f'## rrr-mock-run: {args.trajectory}, phi = {args.phi_deg:g} deg, '
              f'{args.duration:g} s, '
              f'{"one process" if args.in_process else "one process per node"}\n', file=out)
        print(table(summary, args.strategy, prediction), file=out)
        ok = (summary.completed and
              all(w.pose_spread <= 1e-9 and w.within_limits for w in summary.windows) and
              summary.max_ratio_xy <= MARGIN and summary.max_ratio_phi <= MARGIN and
              summary.matched > 0)
        print(f'\nchecks: {"passed" if ok else "FAILED"}', file=out)
        if args.record:
            print(f'recorded: {args.record} (analyse with: rrr-analyze {args.record})', file=out)
        return (0 if ok else 1), summary
    except (TimeoutError, RuntimeError) as exc:
        print(f'rrr-mock-run: {exc}', file=sys.stderr)
        if not args.in_process:
            print(group.tail(), file=sys.stderr)
        return 1, None
    finally:
        if executor is not None:
            executor.shutdown()
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()
        group.stop()


def wait_recording(session, timeout: float):
    """Wait until the recorder has every node's parameters and the data-plane topics."""
    from ..recording import DATA_PLANE
    want = set(DATA_PLANE)

    def ready():
        d = session.diagnostics('bag_recorder')
        return d.get('parameter_snapshots_pending', 'x') == '' and \
            want <= set(d.get('topics_with_messages', '').split())
    session.spin_until(ready, timeout, 'the bag recorder')


def main(argv=None):
    """Run the main job (console script rrr-mock-run)."""
    try:
        status, _ = run_job(parse(argv))
    except KeyboardInterrupt:
        status = 130
    return status


if __name__ == '__main__':
    raise SystemExit(main())
