"""
Fixtures for the node tests: node processes and a monitor on a private rclpy context.

Every node runs as its own OS process (``sys.executable -m rrr_redundancy.nodes.<name>``)
with LOCALHOST discovery and the session's ROS_DOMAIN_ID (scripts/run-tests.sh sets it).
:class:`rrr_redundancy.testing.processes.ProcessGroup` stops them (SIGINT, SIGTERM, SIGKILL,
bounded waits) and removes the Fast DDS segments they left in /dev/shm, on failure too.
"""

import os

import pytest

from rrr_redundancy.nodes.dds_profile import use_suite_profile
from rrr_redundancy.testing.processes import node_shm_files, remove_unused_segments

use_suite_profile()     # this process's participants as the nodes': before any rclpy.init


SESSION_SHM = node_shm_files()     # what /dev/shm held before the session


def pytest_sessionfinish(session, exitstatus):
    """Remove what the session's processes left in /dev/shm that nothing uses any more."""
    remove_unused_segments(SESSION_SHM)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Add the last lines of every running node's log to the report of a failed test."""
    outcome = yield
    report = outcome.get_result()
    if report.when == 'call' and report.failed:
        from rrr_redundancy.testing.processes import LIVE_GROUPS
        for i, group in enumerate(list(LIVE_GROUPS)):
            report.sections.append((f'node logs, group {i}: the last 40 lines of each',
                                    group.tail(40)))


def _require_ros_env():
    if not os.environ.get('ROS_DOMAIN_ID'):
        pytest.skip('ROS_DOMAIN_ID is not set: run the node tests with scripts/run-tests.sh')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


@pytest.fixture(autouse=True, scope='module')
def no_node_left_behind(request):
    """
    Fail the module that leaves node processes alive on the session's domain, and kill them.

    A node left running (a teardown that raised, a benchmark's orphan) talks to every later
    test's nodes on the same domain: their failures would be reported far from the cause.
    """
    yield
    domain = os.environ.get('ROS_DOMAIN_ID')
    if not domain:
        return
    import signal
    import time
    from rrr_redundancy.testing.processes import node_processes
    deadline = time.monotonic() + 5.0          # a group being stopped gets its bounded wait
    left = node_processes(domain)
    while left and time.monotonic() < deadline:
        time.sleep(0.1)
        left = node_processes(domain)
    for pid, _ in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    if left:
        pytest.fail(f'{request.module.__name__} left {len(left)} process(es) on ROS_DOMAIN_ID '
                    f'{domain}, now killed: ' + '; '.join(f'{pid} {cmd[:120]}'
                                                          for pid, cmd in left))


@pytest.fixture(scope='module')
def ros_context():
    """Yield a private, initialized rclpy context (shut down afterwards)."""
    _require_ros_env()
    import rclpy
    from rrr_redundancy.testing.processes import node_shm_files, remove_unused_segments
    before = node_shm_files()
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)
        remove_unused_segments(before)   # this process's own, unmapped by now


@pytest.fixture(scope='module')
def process_group(tmp_path_factory):
    """Yield a ProcessGroup whose processes are stopped and cleaned up at the end."""
    _require_ros_env()
    from rrr_redundancy.testing.processes import ProcessGroup
    group = ProcessGroup(log_dir=str(tmp_path_factory.mktemp('node_logs')))
    try:
        yield group
    finally:
        group.stop()


#: how every multi-process test's mock publishes /joint_states: as a real
#: joint_state_broadcaster does, in its own order, with a joint the suite does not use, and
#: with NaN velocities (a hardware that exports none); test_nodes_broadcaster adds the bed's
#: names and 50 Hz
BROADCASTER = {'broadcast_joints': ['passive_1', 'delta', 'theta_3', 'theta_1', 'theta_2'],
               'velocity_interface': False}


def mock_params(traj, **more):
    """
    Return the mock driver's parameters: at the first vertex of ``traj``, and ``more``.

    In the broadcaster's shapes (:data:`BROADCASTER`) unless ``more`` says otherwise.
    """
    v0 = traj.vertices[0]
    return {'initial_pose': [float(v0[0]), float(v0[1]), 0.0], **BROADCASTER, **more}


def start_suite(group, duration, manager=None, mock=None, kinematics=None):
    """
    Start the four nodes on t_I as processes of ``group``; return the trajectory.

    The mock driver starts at t_I's first vertex; ``manager``, ``mock`` and ``kinematics``
    add parameters of those nodes (the manager's strategy is discrete by default).
    """
    from rrr_redundancy.config import config_file
    from rrr_redundancy.trajectories import load_trajectories
    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0,
                             duration=duration)['t_I']
    group.start('mock_driver', mock_params(traj, **(mock or {})))
    group.start('kinematics', kinematics or {})
    group.start('redundancy_manager', {'strategy': 'discrete', **(manager or {})})
    group.start('trajectory_planner', {'duration': duration})
    return traj


def make_session(ctx, group, name='test_monitor', **monitor_options):
    """Return a Session with a Monitor on ``ctx`` that checks the group's processes."""
    from rclpy.experimental import EventsExecutor

    from rrr_redundancy.testing.monitor import Monitor, Session
    mon = Monitor(name, context=ctx, **monitor_options)
    executor = EventsExecutor(context=ctx)     # keeps up with the recorded streams
    executor.add_node(mon)
    return Session(mon, executor, check=group.check_alive)


def close_session(session):
    """Shut the session's executor down and destroy its monitor."""
    session.executor.shutdown()
    session.mon.destroy_node()
