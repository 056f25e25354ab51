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
    # lead and the new manager matched with kinematics late or at once: kinematics refuses
    # no join, and the reset completes the run. 2, 8 and 5 of these 40 orders fail without
    # each of the fixes they found (a start taken from the replayed state history, a plan
    # answered in the fault and followed, a reset before the link); 0 of 1000 fail now
    out = restarted_mid_run(*suite, seed)
    assert out.refusals == [], (out.refusals[:2], out.manager_log[-12:])
    assert out.moved_in_fault <= 1e-12, out.manager_log[-12:]    # the robot stands still
    assert (out.planner_state, out.manager_phase) == ('done', 'done'), out.manager_log[-12:]
