"""The sensitivity sweeps of the study (rrr-study sensitivity)."""

import math

import numpy as np
import pytest
from rrr_redundancy.config import config_file
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.strategies import Problem, run_problem
from rrr_redundancy.study import sensitivity, table
from rrr_redundancy.trajectories import load_trajectories

MECH = Mechanism.from_yaml(config_file('mechanism.yaml'))
TRAJ_PATH = config_file('trajectories.yaml')
FAMILY_PATH = config_file('trajectory_family.yaml')
TRAJ = load_trajectories(TRAJ_PATH)


@pytest.mark.parametrize('name,phi', [('t_I', 0.0), ('t_III', 40.0), ('t_II', -40.0)])
def test_unlimited_dynamics_is_a_lower_bound_of_every_strategy(name, phi):
    problem = Problem(MECH, TRAJ[name].with_phi(math.radians(phi)))
    bound = sensitivity.pointwise_optimum_run(problem)['max_gamma_mm']
    for s in ('single', 'discrete', 'continuous_optimal', 'semi_continuous_optimal'):
        assert bound <= run_problem(problem, s).max_gamma_mm * (1 + 1e-4)
    # and the optimal continuous motion within the paper's limits nearly reaches it
    assert run_problem(problem, 'continuous_optimal').max_gamma_mm <= bound * 1.01


def test_more_actuator_error_never_lowers_the_optimized_gamma():
    """The minimum over delta of the max of gamma cannot fall when a joint error grows."""
    out = sensitivity.run_sensitivity(MECH, TRAJ_PATH, sweeps=['prismatic_error'],
                                      names=['t_III'], phis_deg=[40.0], workers=1)
    recs = [r for r in out['prismatic_error'] if r['strategy'] == 'discrete']
    assert [r['value'] for r in recs] == list(sensitivity.PRISMATIC_FACTORS)
    gammas = [r['max_gamma_mm'] for r in recs]
    assert all(b >= a * (1 - 1e-6) for a, b in zip(gammas, gammas[1:]))
    assert recs[0]['eta_dxy_pct'] < recs[-1]['eta_dxy_pct']


def test_the_records_do_not_depend_on_the_number_of_workers():
    kw = {'sweeps': ['dynamics', 'time_law'], 'names': ['t_I'], 'phis_deg': [0.0]}
    one = sensitivity.run_sensitivity(MECH, TRAJ_PATH, workers=1, **kw)
    two = sensitivity.run_sensitivity(MECH, TRAJ_PATH, workers=2, **kw)
    assert one == two
    assert {r['value'] for r in one['time_law']} == {'quintic', 'cubic', 'trapezoidal'}
    assert set(one['dynamics'][0]) == set(sensitivity.RECORD_KEYS)


@pytest.mark.parametrize('name', ['t_I', 't_II'])
def test_the_configured_member_of_the_family_gives_the_study_its_values(name):
    """t_II's member is stored as configured, t_I's with another start vertex."""
    fam = sensitivity.load_family(FAMILY_PATH)
    assert {len(fam['t_I']), len(fam['t_II']), len(fam['t_III'])} <= set(range(1, 20))
    out = sensitivity.run_sensitivity(MECH, TRAJ_PATH, sweeps=['family'], names=[name],
                                      phis_deg=[0.0], family_path=FAMILY_PATH, workers=1)
    configured = np.asarray(TRAJ[name].vertices[:-1])
    member = next(n for n, v in enumerate(fam[name]) if any(
        np.allclose(np.roll(v, k, axis=0), configured, atol=1e-5) for k in range(3)))
    records, _ = table.run_study(MECH, TRAJ_PATH, strategies=('none', 'discrete'),
                                 names=[name], phis_deg=[0.0], orientation=False)
    study = next(r for r in records if r['strategy'] == 'discrete')
    ours = next(r for r in out['family'] if r['strategy'] == 'discrete'
                and r['value'] == f'{name}[{member}]')
    assert ours['max_dxy_mm'] == pytest.approx(study['max_dxy_mm'], rel=1e-9)
    assert ours['eta_dphi_pct'] == pytest.approx(study['eta_dphi_pct'], rel=1e-6)


def test_bad_arguments_are_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="unknown sweep 'speed'"):
        sensitivity.run_sensitivity(MECH, TRAJ_PATH, sweeps=['speed'], workers=1)
    with pytest.raises(ValueError, match='workers must be a positive integer, got 0'):
        sensitivity.run_sensitivity(MECH, TRAJ_PATH, sweeps=['dynamics'], workers=0)
    bad = tmp_path / 'family.yaml'
    bad.write_text('family:\n  t_I:\n    - vertices: [[0.1, 0.2], [0.3, 0.4]]\n')
    with pytest.raises(ValueError, match=r'family.t_I\[0\].vertices must be three'):
        sensitivity.load_family(bad)
