"""
Faults of the node suite: processes, actuators, encoders and commands.

Processes are killed with SIGKILL and restarted, or stopped; the delta actuator sticks; an
encoder of the mock freezes, reads NaN or goes missing; trajectories are dropped and delayed
at the mock. Every node is its own process; each test starts its own suite.

Each test audits the actuator trajectory in effect that it recorded, sample by sample
(nothing unsafe commanded), and checks that nothing moves while the suite is in fault, until
the explicit restart (``/redundancy_manager/reset``), after which the run completes.
"""

import math
import time

from conftest import close_session, make_session, mock_params, start_suite
import numpy as np
import pytest

DURATION = 1.5
V_MAX = [20.0, 20.0, 20.0, 3.0]
MS = 1_000_000
MANAGER = {'settle_timeout': 1.0}
PREVIEW_NS = 600 * MS        # the planner's preview_horizon (its default)


def _mock_params():
    from rrr_redundancy.config import config_file
    from rrr_redundancy.trajectories import load_trajectories
    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0,
                             duration=DURATION)['t_I']
    return mock_params(traj)


def running_suite(ros_context, tmp_path, start, ready=None, **monitor_options):
    """
    Yield (session, group) of nodes started by ``start(group)``; stop them at the end.

    A group of its own per test, a monitor recording the commands; ``ready(session)`` runs
    before the wait for the streams. For the fixtures (``yield from``).
    """
    from rrr_redundancy.testing.processes import ProcessGroup
    group = ProcessGroup(log_dir=str(tmp_path / 'logs'))
    session = None
    try:
        start(group)
        session = make_session(ros_context, group, record_commands=True, **monitor_options)
        if ready is not None:
            ready(session)
        session.wait_ready(timeout=30.0)
        yield session, group
    finally:
        if session is not None:
            close_session(session)
        group.stop()


@pytest.fixture
def suite(ros_context, tmp_path):
    """Start the four nodes (own group per test); yield (session, group)."""
    yield from running_suite(ros_context, tmp_path,
                             lambda group: start_suite(group, DURATION, MANAGER),
                             name='fault_monitor')


def _now(session):
    return session.mon.get_clock().now().nanoseconds


def _start_and_wait_for(session, state):
    session.mon.rec.clear()
    session.mon.recording = True
    ok, msg = session.start()
    assert ok, msg
    session.spin_until(lambda: (session.mon.planner_state or '').startswith(state), 20.0,
                       f'the planner {state}')


def _manager(session):
    return session.mon.manager_state or ''


def _joint_states_gap(session, t_ns):
    """Describe the longest gap of the /joint_states this process received after t_ns."""
    stamps = np.array([int(p[0]) for p in session.mon.rec.positions], dtype=np.int64)
    stamps = stamps[stamps >= t_ns - 100 * MS]
    if len(stamps) < 2:
        return f'/joint_states at this process after the kill: {len(stamps)} message(s)'
    gaps = np.diff(stamps)
    i = int(np.argmax(gaps))
    return (f'/joint_states at this process: {len(stamps)} from 100 ms before the kill, '
            f'longest gap {gaps[i] * 1e-6:.1f} ms from {(stamps[i] - t_ns) * 1e-6:.1f} ms '
            f'after the kill')


def _audit(session):
    """
    Audit the actuator samples in effect (finite, limits, steps, |det A| of their pose).

    Their pose is found by forward kinematics: a smooth stop re-times the path already
    sent, so a sample of it is not the inverse kinematics of the task pose of its time.
    """
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    from rrr_redundancy.runtime.audit import audit_commands
    rec = session.mon.rec
    cmds = [(int(t), *q) for t, q in zip(rec.commands.t_ns, rec.commands.values)]
    return audit_commands(cmds, Mechanism.from_yaml(config_file('mechanism.yaml')), 2e-3,
                          [(-2 * math.pi, 2 * math.pi)] * 3, V_MAX, 5e-3, 0.1)


def _finish_after_reset(session, group):
    # a just restarted driver or manager may not have its first measurement yet: reset is
    # refused with that reason until it has (bounded); a fault of kinematics' feedback is
    # cleared there first, and the manager may take a moment to hear of it
    if 'kinematics holds' in _manager(session):
        _kinematics_reset(session)
    deadline = time.monotonic() + 10.0
    ok, msg = session.trigger('/redundancy_manager/reset')
    while not ok and (msg.startswith('cannot reset: no ') or 'kinematics holds (' in msg) \
            and time.monotonic() < deadline:
        session.spin_for(0.2)
        ok, msg = session.trigger('/redundancy_manager/reset')
    assert ok, msg
    try:
        session.spin_until(lambda: session.mon.planner_state == 'done', 30.0,
                           'the run to complete after the reset')
    except TimeoutError as exc:
        raise AssertionError(f'{exc}\n{group.tail(20)}') from None
    session.spin_for(0.3)
    assert not _manager(session).startswith('fault'), _manager(session)


def _still(rec_list, since_ns):
    """Return the largest change of the recorded vectors after ``since_ns``."""
    xs = np.array([x[1:] for x in rec_list if x[0] >= since_ns])
    return 0.0 if len(xs) < 2 else float(np.max(np.abs(xs - xs[0])))


def _still_tl(timeline, since_ns):
    """Return the largest change of a timeline's samples from ``since_ns`` on."""
    t, v = timeline.t_ns, timeline.values
    v = v[t >= since_ns]
    return 0.0 if len(v) < 2 else float(np.max(np.abs(v - v[0])))


def held_and_still(session, group, fault_within: float, then=None):
    """
    Wait for the manager's fault and the planner's hold; check 1 s of standing still.

    ``fault_within`` s for the fault, 10 s for the hold; ``then()`` runs before the checks.
    After 1 s for the stops and the mock's catch-up to end, for 1 s the measured positions
    and the commands in effect are constant (1e-12), and the manager is still in fault.
    """
    try:
        session.spin_until(lambda: _manager(session).startswith('fault'), fault_within,
                           'the manager fault')
        session.spin_until(lambda: (session.mon.planner_state or '').startswith(
            ('held', 'waiting_at_vertex')), 10.0, 'the planner held')
    except TimeoutError as exc:
        raise AssertionError(f'{exc}\n{group.tail(20)}') from None
    if then is not None:
        then()
    session.spin_for(1.0)                      # (stops and the mock's catch-up end)
    t0 = _now(session)
    session.spin_for(1.0)
    rec = session.mon.rec
    assert _still(rec.positions, t0) <= 1e-12                  # the robot stands ...
    assert _still_tl(rec.commands, t0) <= 1e-12                # ... and is told to
    assert _manager(session).startswith('fault'), _manager(session)


def test_no_run_starts_before_kinematics_subscribes(ros_context, tmp_path):
    """
    Kinematics starts late: no run starts before it subscribes to /task_trajectory.

    The manager shows ``waiting_for_kinematics``, and a start waits at vertex 0 (no
    reconfiguration, no grant) until kinematics is there; then the run completes.

    Discovery matches each pair of processes on its own; a run started before the manager
    and kinematics matched would send its first trajectories nowhere.
    """
    from rrr_redundancy.testing.processes import ProcessGroup
    group = ProcessGroup(log_dir=str(tmp_path / 'logs'))
    session = None
    try:
        group.start('mock_driver', _mock_params())
        group.start('redundancy_manager', {'strategy': 'discrete', **MANAGER})
        group.start('trajectory_planner', {'duration': DURATION})
        session = make_session(ros_context, group, name='late_kinematics_monitor')
        session.spin_until(lambda: session.mon.start_client.service_is_ready() and (
            _manager(session).startswith('waiting_for_kinematics')), 30.0,
            'the manager waiting for kinematics')
        ok, msg = session.start()
        assert ok, msg
        session.spin_until(lambda: session.mon.planner_state == 'waiting_at_vertex 0', 10.0,
                           'the planner at vertex 0')
        session.spin_for(2.0)            # > settle_timeout (1 s): a started run would fault
        assert _manager(session).startswith('waiting_for_kinematics'), _manager(session)
        assert session.mon.planner_state == 'waiting_at_vertex 0', group.tail(15)
        group.start('kinematics', {})
        try:
            session.spin_until(lambda: session.mon.planner_state == 'done', 30.0,
                               'the run, once kinematics is there')
        except TimeoutError as exc:       # (seen once in CI: delta not settled at vertex 1)
            raise AssertionError(f'{exc}\nkinematics {session.diagnostics("kinematics")}\n'
                                 f'mock {session.diagnostics("mock_driver")}\n'
                                 f'{group.tail(25)}') from None
        assert not _manager(session).startswith('fault'), _manager(session)
        assert 'the start waits: nothing subscribes to /task_trajectory' in group.tail(200)
    finally:
        if session is not None:
            close_session(session)
        group.stop()


def test_mock_driver_killed_mid_trajectory(suite):
    """Watchdogs hold, manager faults; after the driver is back nothing moves until reset."""
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    session, group = suite
    _start_and_wait_for(session, 'running 1')
    t_kill = _now(session)
    group.kill('mock_driver')
    session.spin_until(lambda: _manager(session).startswith('fault no /joint_states'), 3.0,
                       'the manager fault')
    # held in segment 1, or at vertex 2 if the segment ended within the watchdog's time
    stopped = ('held 1', 'waiting_at_vertex 2')
    session.spin_until(lambda: session.mon.planner_state in stopped, 3.0, 'the planner held')
    held_state = session.mon.planner_state
    session.spin_until(lambda: 'no /joint_states' in session.diagnostics('kinematics').get(
        '_message', ''), 3.0, 'the kinematics watchdog')
    # what the actuators are told: at rest within the watchdog, the hold ramp and a stop ramp
    assert _still_tl(session.mon.rec.commands, t_kill + 1_300 * MS) <= 1e-12
    held = session.mon.rec.commands.values[-1]
    # the driver is back, with the robot standing at the held setpoint (its encoders, with
    # the turns of the angles: theta_1 is past pi here, the IK of the pose is not)
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    pose = mech.forward_kinematics(held[:3], held[3], guess=session.mon.rec.measured[-1][1:])
    session.wait_left_graph('mock_driver')
    group.start('mock_driver', {**_mock_params(), 'initial_pose': [float(v) for v in pose],
                                'initial_delta': float(held[3]),
                                'initial_theta': [float(v) for v in held[:3]]})
    t_back = _now(session)

    def at_held():
        p = session.mon.rec.positions
        return p and p[-1][0] > t_back and np.max(np.abs(np.array(p[-1][1:]) - held)) < 1e-3
    # (kinematics would send again what is still to come of the trajectory in effect to a
    # controller back from silence: nothing, it has ended); from then on nothing may move
    try:
        session.spin_until(at_held, 20.0, 'the new driver at the held setpoint')
    except TimeoutError as exc:
        p = session.mon.rec.positions
        raise AssertionError(f'{exc}\nheld {list(held)}, last measured '
                             f'{list(p[-1][1:]) if p else None}, kinematics '
                             f'{session.diagnostics("kinematics")}\n{group.tail(20)}') from None
    t_up = session.mon.rec.positions[-1][0]
    session.spin_for(1.5)
    assert session.mon.planner_state == held_state
    assert _manager(session).startswith('fault')
    assert _still_tl(session.mon.rec.commands, t_back) <= 1e-12        # nothing moves
    assert _still(session.mon.rec.positions, t_up) <= 1e-12
    _finish_after_reset(session, group)
    assert _audit(session) == []


def test_planner_killed_kinematics_stops_on_its_path(suite):
    session, group = suite
    _start_and_wait_for(session, 'running 1')
    group.kill('trajectory_planner')
    t_kill = _now(session)
    try:
        session.spin_until(lambda: _manager(session).startswith('fault no planner trajectory'),
                           3.0, 'the manager fault')
    except TimeoutError as exc:
        # open (docs/reliability.md, known limits): now and then the manager takes no
        # /joint_states for 0.5 s from the kill on; did the mock go on publishing?
        raise AssertionError(f'{exc}\n{_joint_states_gap(session, t_kill)}\n'
                             f'{group.tail()}') from None
    session.spin_for(0.5)
    # the actuators come to rest on the path already sent (nothing extrapolated beyond it):
    # at its end, or on a smooth stop when it would have ended in motion; the last chunk
    # reached at most the planner's preview horizon past the kill
    rec = session.mon.rec
    assert rec.commands.end_ns() <= t_kill + PREVIEW_NS + MS
    assert _still_tl(rec.commands, rec.commands.end_ns() - MS) <= 1e-12
    assert _still(rec.positions, rec.commands.end_ns() + 50 * MS) <= 1e-12
    assert _audit(session) == []


def _kinematics_reset(session):
    """Clear kinematics' fault of the feedback (asked again while it cannot, bounded)."""
    ok, msg = session.trigger_until_done('/kinematics/reset')
    assert ok, msg


def test_a_stuck_delta_is_found_by_kinematics_and_holds(suite):
    # the delta actuator does not move at the reconfiguration of vertex 0: kinematics finds
    # its reading standing while the command moved (beyond 1 mm, long before the 5 mm of
    # the tracking tolerance), stops and holds; the manager faults with the reason and
    # the planner waits at the vertex
    session, group = suite
    res = session.set_parameters('mock_driver', {'fault_stuck_joint': 'delta'})
    assert res == [(True, '')]
    _start_and_wait_for(session, 'waiting_at_vertex 0')
    session.spin_until(lambda: 'kinematics holds: delta reads ' in _manager(session), 10.0,
                       'the fault')
    assert '(a frozen encoder or a stuck actuator)' in _manager(session)
    t0 = _now(session)
    session.spin_for(1.0)
    assert session.mon.planner_state.startswith('waiting_at_vertex 0')
    assert _still_tl(session.mon.rec.poses, t0) <= 1e-12      # the end-effector stays held
    # (kinematics' stop ends 130 ms after the fault: lead_time and stop_ramp_time)
    assert _still_tl(session.mon.rec.commands, t0 + 200 * MS) <= 1e-12
    ok, msg = session.trigger('/redundancy_manager/reset')
    assert not ok and msg.endswith('call /kinematics/reset first'), msg
    # still stuck, at rest, beyond the tracking tolerance from where kinematics' stop ended:
    # its reset takes the robot where it is measured, and holds it there
    ok, msg = session.trigger('/kinematics/reset')
    assert ok and msg.startswith('fault of the feedback cleared'), msg
    session.spin_until(lambda: abs(session.mon.rec.commands.values[-1][3]) <= 1e-12, 5.0,
                       'the hold where delta is measured')
    with open(group.logs['kinematics']) as f:
        assert ', away from what was sent; it holds there' in f.read()
    # freed once the controller holds there (the mock's servo would follow its bridge)
    t_hold = int(session.mon.rec.commands.t_ns[-1])
    session.spin_until(lambda: _now(session) > t_hold + 100 * MS, 5.0, 'the hold in effect')
    assert session.set_parameters('mock_driver', {'fault_stuck_joint': ''}) == [(True, '')]
    _finish_after_reset(session, group)
    assert _audit(session) == []


@pytest.mark.parametrize('fault, reasons', [
    ({'fault_frozen_encoder': 'theta_2'}, ('theta_2 reads ',)),
    ({'fault_nan_position': 'delta'}, ("joint 'delta' position is nan",)),
    ({'fault_missing_joint': 'theta_1'}, ("joint 'theta_1' is not in /joint_states",))])
def test_implausible_feedback_stops_kinematics_and_holds_the_suite(suite, fault, reasons):
    # mid-run, one encoder of the mock freezes (the actuator follows), reads NaN or goes
    # missing: kinematics stops the robot and holds, the manager faults with the reason
    # and holds the planner; nothing moves until both resets, after the encoder is back
    session, group = suite
    _start_and_wait_for(session, 'running 1')
    assert session.set_parameters('mock_driver', fault) == [(True, '')]
    session.spin_until(lambda: 'kinematics holds' in _manager(session), 5.0,
                       'the manager fault')
    t0 = _now(session)
    assert any(r in _manager(session) for r in reasons), _manager(session)
    stopped = ('held 1', 'waiting_at_vertex 2')
    session.spin_until(lambda: session.mon.planner_state in stopped, 3.0, 'the planner held')
    session.spin_until(lambda: any(r in session.diagnostics('kinematics').get(
        '_message', '') for r in reasons), 3.0, "kinematics' reason on /diagnostics")
    session.spin_for(1.0)
    assert _still_tl(session.mon.rec.commands, t0 + 200 * MS) <= 1e-12
    ok, msg = session.trigger('/redundancy_manager/reset')
    # (the manager refuses the reading too: its measured delta is not fresh)
    assert not ok and (msg.endswith('call /kinematics/reset first') or
                       msg.startswith('cannot reset: no /joint_states')), msg
    if 'fault_frozen_encoder' not in fault:       # (a frozen reading at rest looks sound)
        ok, msg = session.trigger('/kinematics/reset')
        assert not ok and any(r in msg for r in reasons), msg
    assert session.set_parameters('mock_driver', {k: '' for k in fault}) == [(True, '')]
    _finish_after_reset(session, group)
    assert _audit(session) == []


@pytest.mark.parametrize('fault', [{'fault_drop_commands': True},
                                   {'fault_command_delay': 0.05}])
def test_dropped_or_delayed_trajectories_make_no_jump(suite, fault):
    from rrr_redundancy.runtime.mock import RESOLUTION
    session, group = suite
    _start_and_wait_for(session, 'running 1')
    assert session.set_parameters('mock_driver', fault) == [(True, '')]
    session.spin_for(0.2)
    off = {k: (False if isinstance(v, bool) else 0.0) for k, v in fault.items()}
    assert session.set_parameters('mock_driver', off) == [(True, '')]
    session.spin_until(lambda: session.mon.planner_state == 'done' or
                       _manager(session).startswith('fault'), 30.0, 'the end')
    session.spin_for(0.3)
    pos = np.array(session.mon.rec.positions)
    dt = np.diff(pos[:, 0]) * 1e-9
    step = np.abs(np.diff(pos[:, 1:], axis=0))
    # between two measurements: at most v_max, plus the quantization
    allowed = np.outer(dt, V_MAX) * 1.001 + np.asarray(RESOLUTION) + 1e-12
    assert np.all(step <= allowed), np.max(step - allowed, axis=0)
    assert _audit(session) == []
    if _manager(session).startswith('fault'):      # the delta lost during the drop
        _finish_after_reset(session, group)


def test_manager_restarted_mid_run(suite):
    session, group = suite
    _start_and_wait_for(session, 'running 1')
    group.kill('redundancy_manager')
    # held in segment 1, or at vertex 2 if the segment ended within the manager timeout
    stopped = ('held 1', 'waiting_at_vertex 2')
    session.spin_until(lambda: 'no /redundancy_manager/state' in session.diagnostics(
        'trajectory_planner').get('_message', ''), 3.0, 'the planner to hold without it')
    session.spin_until(lambda: session.mon.planner_state in stopped, 3.0, 'the planner held')
    session.wait_left_graph('redundancy_manager')
    group.start('redundancy_manager', {'strategy': 'discrete', **MANAGER})
    session.spin_until(lambda: 'started during a run' in _manager(session), 20.0,
                       'the new manager to refuse to take over silently')
    t0 = _now(session)
    session.spin_for(0.5)
    assert session.mon.planner_state in stopped, group.tail(15)
    assert _still_tl(session.mon.rec.poses, t0) <= 1e-12
    assert _still_tl(session.mon.rec.commands, t0) <= 1e-12, group.tail(15)   # robot too
    _finish_after_reset(session, group)
    assert _audit(session) == []


def test_manager_stalled_at_the_start_holds_then_resumes(suite):
    """
    The manager stops (SIGSTOP) for 0.8 s just as a run starts, then goes on.

    The planner holds when the heartbeat stops; the manager comes back showing the state it
    had (done or idle: it has not seen the start yet), then plans and reconfigures: the
    planner resumes when the heartbeat shows it executing the run, and the run completes
    (a manager that was only late is not a fault).
    """
    import os
    import signal
    session, group = suite
    _start_and_wait_for(session, 'done')                    # a first run: the manager is done
    pid = group.procs[group.names.index('redundancy_manager')].pid
    from std_srvs.srv import Trigger
    os.kill(pid, signal.SIGSTOP)
    try:
        session.mon.rec.clear()
        # the stall is 0.8 s however long the start's answer takes (it once took 2.7 s,
        # and a 3.5 s stall is another case: the manager's /joint_states watchdog faults)
        answer = session.mon.start_client.call_async(Trigger.Request())
        session.spin_for(0.8)                               # > manager_timeout (0.5 s)
    finally:
        os.kill(pid, signal.SIGCONT)
    resumed = time.time()
    session.spin_until(answer.done, 10.0, 'the start to answer')
    assert answer.result().success, answer.result().message
    try:
        session.spin_until(lambda: session.mon.planner_state == 'done', 30.0,
                           'the run to complete after the stall')
    except TimeoutError as exc:
        raise AssertionError(f'{exc}\n{group.tail(20)}') from None
    log = group.logs['trajectory_planner'].read_text(encoding='utf-8')
    started = [float(line.split('[')[2].split(']')[0]) for line in log.splitlines()
               if 'start: started' in line][-1]
    # the planner may serve the start only after the manager goes on: while a reader
    # process is stopped, a publication to it can block the publisher (up to about 1 s
    # each here; docs/reliability.md, known limits). The hold is asked when it started
    # during the stall
    if started < resumed - 0.5:
        assert 'no /redundancy_manager/state' in log and 'hold' in log, group.tail(20)
    assert not _manager(session).startswith('fault'), _manager(session)
    assert _audit(session) == []


def _matched_again(session, since_ns):
    """Wait for fresh diagnostics of kinematics and the manager that show them matched."""
    for node in ('kinematics', 'redundancy_manager'):
        session.mon.diagnostics.pop(node, None)

    def matched():
        k = session.diagnostics('kinematics')
        m = session.diagnostics('redundancy_manager')
        return k.get('actuator_subscribers', '0') != '0' and \
            m.get('task_subscribers', '0') != '0'
    session.spin_until(matched, 15.0, 'kinematics matched with the manager and the driver')


@pytest.mark.parametrize('pause', [0.2, 1.0, 5.0])
def test_kinematics_paused_mid_run(suite, pause):
    """
    Kinematics stops (SIGSTOP) for ``pause`` s in segment 1, then goes on (SIGCONT).

    0.2 s: the controller still has the preview kinematics sent (600 ms), and the run
    completes as if nothing happened. 1 and 5 s (5 s: beyond the 3 s lease, so the others
    drop it from the graph meanwhile): that preview runs out and the robot stands at its
    end; the manager faults (``kinematics_timeout``) and holds the planner. The backlog
    kinematics finds when it goes on is old and does not join what the controller has: it
    is refused, nothing more reaches the controller, and the robot stands still until the
    reset, after which the run completes.
    """
    import os
    import signal
    session, group = suite
    _start_and_wait_for(session, 'running 1')
    pid = group.procs[group.names.index('kinematics')].pid
    os.kill(pid, signal.SIGSTOP)
    try:
        session.spin_for(pause)
    finally:
        os.kill(pid, signal.SIGCONT)
    rec = session.mon.rec
    if pause < 0.5:
        session.spin_until(lambda: session.mon.planner_state == 'done', 30.0,
                           'the run to complete after the pause')
        assert not _manager(session).startswith('fault'), _manager(session)
        assert _audit(session) == []
        return
    # the manager faulted while kinematics was stopped, and the planner holds
    session.spin_until(lambda: _manager(session).startswith('fault kinematics sent up to'),
                       2.0, 'the manager fault')
    session.spin_until(lambda: (session.mon.planner_state or '').startswith(
        ('held 1', 'waiting_at_vertex 2')), 3.0, 'the planner held')
    end = rec.commands.end_ns()               # what the controller has ends there
    _matched_again(session, _now(session))
    session.spin_for(1.0)
    assert rec.commands.end_ns() == end, 'kinematics sent its backlog'
    k = session.diagnostics('kinematics')
    if pause < 3.0:              # (beyond the lease the manager dropped it: no backlog)
        assert int(k['refused']) > 0, k           # the backlog: refused
    assert _still(rec.positions, end + 100 * MS) <= 1e-12      # the robot stands
    assert _manager(session).startswith('fault'), _manager(session)
    _finish_after_reset(session, group)
    assert _audit(session) == []


def test_kinematics_restarted_mid_run(suite):
    """
    Kinematics is killed in segment 1 and restarted once it left the graph.

    What it sent runs out and the robot stands at its end; the manager faults and holds the
    planner. The new kinematics has nothing in effect: the manager forwards nothing that
    would jump from where the controller holds (the dead one's ``~/commanded_end``), so
    nothing reaches the controller until the reset, which approaches the held pose from
    there; the run then completes.
    """
    session, group = suite
    _start_and_wait_for(session, 'running 1')
    group.kill('kinematics')
    session.spin_until(lambda: _manager(session).startswith('fault kinematics sent up to'),
                       3.0, 'the manager fault')
    session.spin_until(lambda: (session.mon.planner_state or '').startswith(
        ('held 1', 'waiting_at_vertex 2')), 3.0, 'the planner held')
    rec = session.mon.rec
    end = rec.commands.end_ns()
    session.wait_left_graph('kinematics')
    group.start('kinematics', {})
    _matched_again(session, _now(session))
    session.spin_for(1.0)
    assert rec.commands.end_ns() == end, 'the new kinematics sent a trajectory'
    assert _still(rec.positions, end + 100 * MS) <= 1e-12      # the robot stands
    assert _manager(session).startswith('fault'), _manager(session)
    _finish_after_reset(session, group)
    assert _audit(session) == []


@pytest.mark.parametrize('pause', [0.2, 1.0, 5.0])
@pytest.mark.parametrize('node', ['trajectory_planner', 'redundancy_manager', 'mock_driver'])
def test_node_paused_mid_run(suite, node, pause):
    """
    A node stops (SIGSTOP) for ``pause`` s in segment 1, then goes on (SIGCONT).

    0.2 s is within every watchdog: the run completes without a fault. 1 and 5 s (5 s:
    beyond the 3 s lease, so the others drop it from the graph meanwhile): a watchdog
    faults the manager (no planner trajectory, no /joint_states, or, for the manager
    itself, what it forwards when it goes on does not join what kinematics sent, which
    kinematics stopped when its preview ran out); the suite holds, nothing moves until the
    reset, and the run then completes. A manager stopped 1 s may also be only late: the
    planner held on its heartbeat, kinematics stopped on the path where the planner's hold
    came to rest, and when the manager comes back executing the run the planner resumes
    from there (nodes.md, faults). Nothing unsafe is commanded either way.
    """
    import os
    import signal
    session, group = suite
    _start_and_wait_for(session, 'running 1')
    pid = group.procs[group.names.index(node)].pid
    os.kill(pid, signal.SIGSTOP)
    try:
        session.spin_for(pause)
    finally:
        os.kill(pid, signal.SIGCONT)
    if pause < 0.5:
        try:
            session.spin_until(lambda: session.mon.planner_state == 'done', 30.0,
                               'the run to complete after the pause')
        except TimeoutError as exc:
            raise AssertionError(f'{exc}\n{group.tail(20)}') from None
        assert not _manager(session).startswith('fault'), _manager(session)
        assert _audit(session) == []
        return
    if node == 'redundancy_manager' and pause < 3.0:
        session.spin_until(lambda: _manager(session).startswith('fault') or
                           session.mon.planner_state == 'done', 30.0,
                           'the manager fault, or the run to complete')
        if session.mon.planner_state == 'done':          # only late
            assert _audit(session) == []
            assert session.diagnostics('mock_driver').get('limit_events') == '0'
            return
    held_and_still(session, group, 5.0, (lambda: _matched_again(session, _now(session)))
                   if pause > 3.0 else None)
    _finish_after_reset(session, group)
    assert _audit(session) == []
