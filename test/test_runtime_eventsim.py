"""The restart of the manager mid-run over many orders of events (testing.eventsim, no ROS)."""

import pytest

from rrr_redundancy.actuator import DeltaActuator
from rrr_redundancy.config import config_file
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.testing.eventsim import restarted_mid_run
from rrr_redundancy.trajectories import load_trajectories


@pytest.fixture(scope='module')
def suite():
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0, duration=1.5)['t_I']
    return mech, DeltaActuator.for_mechanism(mech), traj


@pytest.mark.parametrize('seed', range(40))
def test_a_restarted_manager_recovers_whatever_the_order_of_events(suite, seed):
    # as test_manager_restarted_mid_run, with the messages delayed at random within the
    # lead and each input of the new manager matched late or at once: kinematics refuses
    # no join, the robot stands still in the fault, and the reset completes the run. Each
    # fix these orders found fails some of them without it (reliability.md): of these 40,
    # 1 fails without the reset's wait for a planner state that agrees with the chunks,
    # 6 without the wait for kinematics' commanded end; 0 of 1000 fail now
    out = restarted_mid_run(*suite, seed)
    assert out.refusals == [], (out.refusals[:2], out.manager_log[-12:])
    assert out.moved_in_fault <= 1e-12, out.manager_log[-12:]    # the robot stands still
    assert (out.planner_state, out.manager_phase) == ('done', 'done'), out.manager_log[-12:]
