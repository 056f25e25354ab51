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
    # lead: kinematics refuses no join, and the reset completes the run. Of 400 orders, 36
    # failed when a plan answered in the fault was followed, and 3 of 16 loaded node runs
    # approached vertex 0 on the replayed start; 0 of 600 fail now
    out = restarted_mid_run(*suite, seed)
    assert out.refusals == [], (out.refusals[:2], out.manager_log[-12:])
    assert (out.planner_state, out.manager_phase) == ('done', 'done'), out.manager_log[-12:]
