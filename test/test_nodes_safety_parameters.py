"""
Safety limits may only be tightened at run time, from any process on the graph.

The whole suite runs (one process per node). During a run, this process tries to loosen
every safety limit of kinematics (the gate's |det A| floor, joint, velocity and
acceleration limits, the state watchdog, the starvation margin) and the watchdog timeouts
of the manager and the planner: each change is refused with the reason, the value stays,
and the run completes. Tightening is accepted and takes effect; going back is loosening.
"""

import math

from conftest import close_session, make_session, start_suite
import pytest

DURATION = 0.6
TWO_PI = 2 * math.pi

LOOSER = [
    ('kinematics', 'det_hard', 0.0, 'only rise'),
    ('kinematics', 'det_hard', 0.0019, 'only rise'),
    ('kinematics', 'theta_min', [-TWO_PI - 0.1, -TWO_PI, -TWO_PI], 'only rise'),
    ('kinematics', 'theta_max', [TWO_PI, TWO_PI, TWO_PI + 0.1], 'only fall'),
    ('kinematics', 'v_max', [20.0, 20.0, 20.0, 1e6], 'only fall'),
    ('kinematics', 'a_max', [2001.0, 2000.0, 2000.0, 20.0], 'only fall'),
    ('kinematics', 'state_timeout', 60.0, 'only fall'),
    ('kinematics', 'starvation_margin', 0.05, 'only rise'),
    ('redundancy_manager', 'state_timeout', 60.0, 'only fall'),
    ('redundancy_manager', 'planner_timeout', 60.0, 'only fall'),
    ('redundancy_manager', 'settle_timeout', 600.0, 'only fall'),
    ('trajectory_planner', 'manager_timeout', 60.0, 'only fall'),
]


@pytest.fixture(scope='module')
def suite(ros_context, process_group):
    """Start the four nodes; yield the session."""
    start_suite(process_group, DURATION)
    session = make_session(ros_context, process_group, name='safety_parameters_monitor')
    try:
        session.wait_ready(timeout=30.0)
        session.spin_until(lambda: session.diagnostics('kinematics'), 5.0, 'the diagnostics')
        yield session
    finally:
        close_session(session)


def test_a_looser_limit_is_refused_during_a_run_and_a_tighter_one_taken(suite):
    session = suite
    answers = {}

    def during(s):
        s.spin_until(lambda: (s.mon.planner_state or '').startswith('running'), 10.0,
                     'the motion')
        for node, name, value, words in LOOSER:
            answers[(node, name, str(value))] = s.set_parameters(node, {name: value})
        answers['tighter'] = s.set_parameters('kinematics', {'det_hard': 0.0025})
        answers['tighter a_max'] = s.set_parameters(
            'kinematics', {'a_max': [2000.0, 2000.0, 2000.0, 19.5]})
        answers['back'] = s.set_parameters('kinematics', {'det_hard': 0.002})

    session.run(during=during)
    for node, name, value, words in LOOSER:
        [(ok, reason)] = answers[(node, name, str(value))]
        assert not ok and f'{name} ' in reason and 'loosens a safety limit' in reason and \
            words in reason, (node, name, value, reason)
    assert answers['tighter'] == [(True, '')] and answers['tighter a_max'] == [(True, '')]
    [(ok, reason)] = answers['back']
    assert not ok and 'det_hard 0.0025 -> 0.002 loosens' in reason, reason
    assert session.mon.planner_state == 'done', session.mon.manager_state
    assert not (session.mon.manager_state or '').startswith('fault'), session.mon.manager_state
    session.spin_until(lambda: float(session.diagnostics('kinematics').get('det_hard', 'nan'))
                       == 0.0025, 3.0, "kinematics' det_hard in its diagnostics")
    assert int(session.diagnostics('kinematics')['refused']) == 0
