"""
The approach move over the real middleware: the mock stands 5 cm and 20 deg from the start.

The mock driver starts at its ``initial_pose``, never where the first command is. The
manager moves the robot to the trajectory's first
pose before vertex 0, from the measured positions (nothing was sent yet), and the run
follows; the commands begin at the measured positions, without a jump, and nothing is
refused, rejected or beyond the mock's limits.
"""

import math

from conftest import close_session, make_session, start_suite
import numpy as np
import pytest

DURATION = 0.6
OFFSET = (0.05, 0.0, math.radians(20))


@pytest.fixture(scope='module')
def suite(ros_context, process_group):
    """Start the four nodes, the mock away from the start, and yield a Session."""
    from rrr_redundancy.config import config_file
    from rrr_redundancy.trajectories import load_trajectories
    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0,
                             duration=DURATION)['t_I']
    v0 = traj.vertices[0]
    away = [float(v0[0]) + OFFSET[0], float(v0[1]) + OFFSET[1], OFFSET[2]]
    start_suite(process_group, DURATION,
                mock={'initial_pose': away})
    session = make_session(ros_context, process_group, record_commands=True)
    try:
        # (not wait_ready: nothing is forwarded while the robot stands away from the start)
        session.spin_until(lambda: (session.mon.manager_state or '').startswith('idle') and
                           'joints' in session.mon.seen and
                           session.mon.start_client.service_is_ready() and
                           session.diagnostics('kinematics') and
                           session.diagnostics('mock_driver'), 30.0, 'the suite')
        assert 'task_trajectory' not in session.mon.seen
        yield session, traj, away
    finally:
        close_session(session)


def test_a_start_away_from_the_first_pose_approaches_it_then_runs(suite):
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    session, traj, away = suite
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    theta, _ = mech.inverse_kinematics(np.array(away), 0.0)
    rec = session.run(timeout=40.0)
    states = [s.split(' strategy=')[0] for _, s in rec.manager_states]
    assert 'approaching 0' in states, states
    assert states.index('approaching 0') < next(
        i for i, s in enumerate(states) if s.startswith(('reconfiguring 0', 'settling 0')))
    planner = [s for _, s in rec.planner_states]
    assert 'done' in planner, (states, planner)
    assert not (session.mon.manager_state or '').startswith('fault'), session.mon.manager_state
    # the commands start where the robot stood (within its resolution), and do not jump
    q = rec.commands.values
    np.testing.assert_allclose(q[0, :3], theta, atol=math.radians(0.025))
    assert np.abs(np.diff(q, axis=0)).max() < 0.01
    # the robot was at the start pose when the run began: the last approach sample is it
    task = rec.task.values
    v0 = traj.vertices[0]
    assert np.min(np.hypot(task[:, 0] - v0[0], task[:, 1] - v0[1]) + np.abs(task[:, 2])) \
        <= 1e-9
    session.spin_for(1.1)
    k, m = session.diagnostics('kinematics'), session.diagnostics('mock_driver')
    assert int(k.get('refused', -1)) == 0, k.get('last_refusal')
    assert int(m.get('trajectories_rejected', -1)) == 0, m.get('last_rejection')
    assert int(m.get('limit_events', -1)) == 0
