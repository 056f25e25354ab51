"""The Monte Carlo check of the first-order maximal pose error (study.montecarlo)."""

import argparse
import dataclasses
import json
import math

import numpy as np
import pytest
from rrr_redundancy.config import config_file
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.strategies import run
from rrr_redundancy.study import montecarlo as mc
from rrr_redundancy.study.table import json_ready
from rrr_redundancy.trajectories import load_trajectories
from scipy.optimize import fsolve

MECH = Mechanism.from_yaml(config_file('mechanism.yaml'))
TPATH = config_file('trajectories.yaml')
#: (pose (m, m, rad), delta (m)): a vertex of t_I (|det A| = 0.28), a pose at +40 deg (0.048),
#: and the 3RRR's worst pose of t_II at 0 deg (0.029: second-order terms of a few percent)
POSES = np.array([[0.39345, 0.66923, 0.0], [0.6, 0.3, math.radians(40.0)],
                  [0.86898, 0.77419, 0.0]])
DELTAS = np.array([-0.175, 0.2, 0.0])


def loop_closure(mech, theta, delta):
    """Return f(x) = |P_i - M_i|^2 - l_i2^2 (3,) for joints theta (3,) and delta (geometry)."""
    g = np.array(mech.base_joints, dtype=float)
    for p in mech.prismatic:                          # G_i moves by delta (cos alpha, sin alpha)
        g[p.chain - 1] += delta * np.array([math.cos(p.alpha), math.sin(p.alpha)])
    m = g + np.asarray(mech.base_link_lengths)[:, None] * np.column_stack(
        [np.cos(theta), np.sin(theta)])
    pts = np.asarray(mech.platform_points)
    l2 = np.asarray(mech.coupler_link_lengths)

    def f(x):
        c, s = math.cos(x[2]), math.sin(x[2])
        p = x[:2] + pts @ np.array([[c, s], [-s, c]])
        return np.sum((p - m) ** 2, axis=1) - l2 ** 2
    return f


def independent_fk(mech, theta, delta, guess):
    """Forward kinematics by scipy's fsolve on the loop closures, from ``guess``."""
    f = loop_closure(mech, theta, delta)
    x, _, ier, msg = fsolve(f, guess, xtol=1e-13, full_output=True)
    # ier 3: no further improvement possible, i.e. converged to machine precision
    assert ier in (1, 3) and np.max(np.abs(f(x))) < 1e-13, msg
    return x


def test_exact_errors_match_an_independent_forward_kinematics():
    dtheta = MECH.joint_errors
    rng = np.random.default_rng(7)
    errors = np.concatenate([mc.corner_errors(dtheta)[[0, 5, 15]],
                             rng.uniform(-1, 1, (3, 4)) * dtheta])
    ex = mc.exact_pose_errors(MECH, POSES, DELTAS, errors)
    assert np.all(ex.status == 0)
    theta, _ = MECH.inverse_kinematics(POSES, DELTAS)
    for i, (pose, delta) in enumerate(zip(POSES, DELTAS)):
        # the nominal joints close the loops at the pose (the geometry is read right)
        np.testing.assert_allclose(loop_closure(MECH, theta[i], delta)(pose), 0, atol=1e-12)
        for j, e in enumerate(errors):
            x = independent_fk(MECH, theta[i] + e[:3], delta + e[3], pose)
            np.testing.assert_allclose(ex.deviation[i, j], x - pose, rtol=0, atol=1e-11)
            assert np.hypot(*ex.deviation[i, j, :2]) > 1e-5       # a real error, not zero


def test_baseline_errors_keep_delta_exact():
    """For the 3RRR (redundant=False) the samples have 3 columns and delta stays nominal."""
    errors = mc.corner_errors(MECH.joint_errors[:3])
    assert errors.shape == (8, 3)
    ex = mc.exact_pose_errors(MECH, POSES[2:], [0.0], errors, redundant=False)
    theta, _ = MECH.inverse_kinematics(POSES[2], 0.0)
    for j, e in enumerate(errors):
        x = independent_fk(MECH, theta + e, 0.0, POSES[2])
        np.testing.assert_allclose(ex.deviation[0, j], x - POSES[2], rtol=0, atol=1e-11)
    with pytest.raises(ValueError, match='errors'):
        mc.exact_pose_errors(MECH, POSES[2:], [0.0], mc.corner_errors(MECH.joint_errors),
                             redundant=False)


def test_corner_maximum_tends_to_the_first_order_bound():
    """Far from singularities, with dtheta / 100, the corners reach the linear bound to 1 %."""
    small = MECH.replace(revolute_errors=MECH.revolute_errors / 100.0,
                         prismatic=tuple(dataclasses.replace(p, error=p.error / 100.0)
                                         for p in MECH.prismatic))
    pose, delta = np.array([[0.6, 0.45, 0.0]]), np.array([0.0])
    assert abs(MECH.det_a(pose[0], 0.0)) > 0.3
    corners = mc.corner_errors(small.joint_errors)
    st = mc.check_poses(small, pose, delta, corners)
    # dphi: the bound is the linear maximum over the box, reached at a corner
    assert st.exact_dphi[0] == pytest.approx(st.bound_dphi[0], rel=0.01)
    # dxy: the paper's bound is the hypot of the row maxima; each row is reached at a corner
    ex = mc.exact_pose_errors(small, pose, delta, corners)
    jac = MECH.jacobian(pose[0], 0.0)
    rows = np.abs(jac) @ small.joint_errors
    np.testing.assert_allclose(np.max(np.abs(ex.deviation[0]), axis=0), rows, rtol=0.01)
    assert st.bound_dxy[0] == pytest.approx(math.hypot(rows[0], rows[1]), rel=1e-9)
    assert st.exact_dxy[0] == pytest.approx(st.linear_dxy[0], rel=0.01)
    assert st.exact_dxy[0] <= st.bound_dxy[0] * 1.01
    # with the real errors the same pose shows the second-order terms, still small
    full = mc.check_poses(MECH, pose, delta, mc.corner_errors(MECH.joint_errors))
    assert 0.98 < full.exact_dphi[0] / full.bound_dphi[0] < 1.02
    # and the uniform samples stay inside the corner maximum (a convex function of e)
    uni = mc.check_poses(MECH, pose, delta,
                         mc.uniform_errors(np.random.default_rng(0), MECH.joint_errors, 1, 400))
    assert uni.exact_dphi[0] <= full.exact_dphi[0] * (1 + 1e-9)


def test_probe_reaches_the_band_and_the_model_breaks_down_there():
    start = np.array([0.86898, 0.77419, 0.0])
    poses, abs_det, info = mc.probe_line(MECH, start, 0.0)
    np.testing.assert_allclose(abs_det, [0.02, 0.015, 0.0125, 0.01, 0.0075, 0.005], rtol=1e-3)
    assert 0.0 < info['distance_m'] < 0.1
    assert np.all(np.sign(MECH.det_a(poses, 0.0)) == np.sign(MECH.det_a(start, 0.0)))
    # at |det A| = 0.005 some corners have no solution near the pose in its assembly mode
    ex = mc.exact_pose_errors(MECH, poses[-1:], [0.0], mc.corner_errors(MECH.joint_errors[:3]),
                              redundant=False)
    assert np.any(ex.status == 4) and np.any(ex.status == 0)
    theta, _ = MECH.inverse_kinematics(poses[-1], 0.0)
    sign = np.sign(MECH.det_a(poses[-1], 0.0))
    for e in mc.corner_errors(MECH.joint_errors[:3])[ex.status[0] == 4]:
        x, _, ier, _ = fsolve(loop_closure(MECH, theta + e, 0.0), poses[-1], xtol=1e-14,
                              full_output=True)
        same = ier == 1 and np.all(np.abs(loop_closure(MECH, theta + e, 0.0)(x)) < 1e-12) \
            and np.sign(MECH.det_a(x, 0.0)) == sign and np.hypot(*(x - poses[-1])[:2]) < 0.01
        assert not same


def _strip(records):
    # JSON text: NaN (no data) compares equal to itself there
    return json.dumps(json_ready([{k: v for k, v in r.items() if k != 'seconds'}
                                 for r in records]), sort_keys=True)


def test_seeded_runs_are_reproducible_and_independent_of_the_workers():
    kw = {'names': ['t_I'], 'phis_deg': [0.0, 40.0], 'strategies': ['none', 'discrete'],
          'samples': 1000, 'poses': 12, 'seed': 3}
    one = _strip(mc.run_montecarlo(MECH, TPATH, workers=1, **kw))
    assert one == _strip(mc.run_montecarlo(MECH, TPATH, workers=1, **kw))
    assert one == _strip(mc.run_montecarlo(MECH, TPATH, workers=2, **kw))
    one = json.loads(one)
    assert [(r['phi_deg'], r['strategy']) for r in one] == [
        (0.0, 'none'), (0.0, 'discrete'), (40.0, 'none'), (40.0, 'discrete')]
    other = json.loads(_strip(mc.run_montecarlo(MECH, TPATH, workers=1, **{**kw, 'seed': 4})))
    assert other[0]['uniform'] != one[0]['uniform']
    assert other[0]['corners'] == one[0]['corners']              # the corners are not random
    r = one[0]
    assert r['samples'] >= 1000 and r['n_poses'] <= 12 and r['corners_per_pose'] == 8
    assert r['failures']['no_solution'] == 0
    assert 0.8 < r['corners']['run_ratio_dxy'] < 1.2 and 0.9 < r['corners']['run_ratio_dphi'] < 1.1
    assert r['band']['source'] == 'probe'
    assert '| t_I | +0 | none |' in mc.markdown_table(one)


def test_check_run_takes_a_run_or_its_timeline():
    traj = load_trajectories(TPATH, phi=0.0, names=['t_I'])['t_I']
    res = run(MECH, traj, 'discrete')
    a = mc.check_run(MECH, res, samples=200, poses=6, rng=1, distributions='corners')
    b = mc.check_run(MECH, res.timeline, samples=200, poses=6, rng=1, distributions='corners')
    assert a == b and a['redundant'] and a['corners_per_pose'] == 16 and 'uniform' not in a
    idx = mc.subsample_indices(res.timeline, 6)
    assert len(idx) <= 6 and int(np.argmax(res.timeline.dxy)) in idx
    assert int(np.argmin(np.abs(res.timeline.det_a))) in idx


@pytest.mark.parametrize('kwargs, field', [
    ({'samples': 0}, 'samples'), ({'samples': -5}, 'samples'),
    ({'distributions': ['gauss']}, 'distribution'), ({'distributions': []}, 'distribution'),
    ({'poses': 2}, 'poses'), ({'strategies': ['bogus']}, 'strategies'),
    ({'workers': 0}, 'workers'), ({'seed': -1}, 'seed'), ({'names': ['t_IV']}, 'names'),
    ({'band': (0.02, 0.01)}, 'band'), ({'phis_deg': [math.nan]}, 'phis_deg')])
def test_bad_arguments_name_the_field(kwargs, field):
    args = {'names': ['t_I'], 'phis_deg': [0.0], 'strategies': ['none'], 'samples': 100,
            'poses': 8, 'workers': 1}
    args.update(kwargs)
    with pytest.raises(ValueError, match=field):
        mc.run_montecarlo(MECH, TPATH, **args)


def test_check_run_refuses_bad_arguments():
    traj = load_trajectories(TPATH, phi=0.0, names=['t_I'])['t_I']
    res = run(MECH, traj, 'none')
    with pytest.raises(ValueError, match='samples must be an integer >= 1, got 0'):
        mc.check_run(MECH, res, samples=0)
    with pytest.raises(ValueError, match="distribution must be one of .*'normal'"):
        mc.check_run(MECH, res, distributions=('corners', 'normal'))
    with pytest.raises(ValueError, match='run must be'):
        mc.check_run(MECH, object())


def test_command_writes_the_report(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    parser.add_argument('--out')
    parser.add_argument('--mechanism')
    parser.add_argument('--trajectories')
    parser.add_argument('--trajectory', nargs='+', default=['t_I'])
    mc.add_arguments(parser)
    args = parser.parse_args(['--out', str(tmp_path), '--samples', '300', '--poses', '6',
                              '--strategy', 'none', '--workers', '1'])
    assert args.distribution == ['corners', 'uniform'] and args.seed == 0
    assert mc.command(args) == 0
    out = capsys.readouterr().out
    assert '| t_I | -40 | none |' in out and 'montecarlo.json' in out
    records = json.loads((tmp_path / 'montecarlo.json').read_text())
    assert [r['phi_deg'] for r in records] == [-40.0, 0.0, 40.0]
    assert (tmp_path / 'montecarlo.md').read_text().startswith('## Monte Carlo')
