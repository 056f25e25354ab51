"""
The planner's watch on the redundancy manager's heartbeat (``check_manager``), event by event.

The planner node is created in this process on the real rclpy (no spinning): the heartbeat
messages are given to its subscription callback, its watchdog is aged by hand. The cases are
those of a loaded machine, where a process can stall for longer than ``manager_timeout``.
"""

import pytest
from std_msgs.msg import String

STRATEGY = ' strategy=discrete'


@pytest.fixture
def planner(ros_context):
    from rrr_redundancy.nodes.trajectory_planner import TrajectoryPlanner
    node = TrajectoryPlanner(context=ros_context)
    try:
        yield node
    finally:
        node.destroy_node()


def _heartbeat(node, state):
    node.on_manager_state(String(data=state + STRATEGY))
    node.check_manager()


def _silent(node, seconds=0.6):
    node.manager_dog.last = node.steady_ns() - int(seconds * 1e9)   # (a steady watchdog)
    node.check_manager()


def _held(node):
    """Return whether the planner has a hold commanded (it takes effect a lead later)."""
    return node.core.held_ahead(node.now_ns())


def _silent_at_the_start(node, shown):
    """Start with the manager showing ``shown``; it falls silent, comes back showing it."""
    _heartbeat(node, shown)
    assert node.core.start(node.now_ns())[0]
    _silent(node)
    assert _held(node)
    _heartbeat(node, shown)
    assert _held(node)                             # not executing the run yet: still held


def test_a_late_manager_that_comes_back_before_seeing_the_start_is_waited_for(planner):
    # the manager was busy (planning) when the run started: it falls silent, comes back
    # still showing the previous run's end, then reconfigures: only then the planner resumes
    _silent_at_the_start(planner, 'done')
    _heartbeat(planner, 'planning 0')
    assert not _held(planner)                      # it executes the run: resumed


def test_a_start_while_the_manager_is_silent_is_held(planner):
    # the manager falls silent after a run (nothing to hold then); a start during the same
    # silence is held and says why: the episode began before the run
    from std_srvs.srv import Trigger
    _heartbeat(planner, 'done')
    _silent(planner)
    assert not _held(planner)
    res = planner.on_start(Trigger.Request(), Trigger.Response())
    assert res.success, res.message
    _silent(planner)
    assert _held(planner)
    assert planner.manager_held and 'no /redundancy_manager/state' in planner.manager_hold


def test_a_manager_back_in_a_fault_is_resumed_only_by_its_reset(planner):
    # a restarted manager shows idle, then faults (it started during a run); its recovery
    # (reset) reconfigures before it resumes the planner itself: the planner must not
    _silent_at_the_start(planner, 'idle')
    _heartbeat(planner, 'fault the manager started during a run (planner held 0); reset to '
                        'recover |')
    assert _held(planner)
    _heartbeat(planner, 'reconfiguring 0')         # the reset's move at the held pose
    assert _held(planner)
