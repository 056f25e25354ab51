"""Tests of the numerical core (rrr_redundancy.mechanism): maths checked independently."""

import math
import pathlib
import warnings

from hypothesis import assume, given, settings, strategies as st
import numpy as np
import pytest
from rrr_redundancy.mechanism import Mechanism, PrismaticActuator
from scipy.optimize import brentq

ROOT = pathlib.Path(__file__).resolve().parents[1]
MODES = [('left',) * 3, ('right',) * 3, ('left', 'right', 'left')]


def three_prismatic(mode=('left',) * 3):
    """Build a 3(PRRR)-style mechanism with rails in odd directions, for the k = 3 paths."""
    return Mechanism.paper(working_mode=mode, prismatic=(
        PrismaticActuator(1, 0.3, (-0.3, 0.3), 40e-6),
        PrismaticActuator(2, 2.0, (-0.3, 0.3), 20e-6),
        PrismaticActuator(3, -1.1, (-0.3, 0.3), 30e-6)))


def constraints(mech, pose, theta, delta):
    """f_i = |P_i - M_i|^2 - l_i2^2 from the geometry alone (independent of the module)."""
    delta = np.atleast_1d(np.asarray(delta, float))
    c, s = math.cos(pose[2]), math.sin(pose[2])
    f = np.empty(3)
    for i in range(3):
        g = mech.base_joints[i].copy()
        for j, pa in enumerate(mech.prismatic):
            if pa.chain == i + 1:
                g += delta[j] * np.array([math.cos(pa.alpha), math.sin(pa.alpha)])
        m = g + mech.base_link_lengths[i] * np.array([math.cos(theta[i]), math.sin(theta[i])])
        px, py = mech.platform_points[i]
        p = np.array([pose[0] + c * px - s * py, pose[1] + s * px + c * py])
        f[i] = np.sum((p - m) ** 2) - mech.coupler_link_lengths[i] ** 2
    return f


def random_reachable(mech, n, seed, delta_range=0.3):
    """Draw n reachable, well-conditioned (|det A| > 0.05) poses with their delta."""
    rng = np.random.default_rng(seed)
    k = mech.n_prismatic
    out_p, out_d = [], []
    while len(out_p) < n:
        pose = np.array([rng.uniform(0.2, 1.0), rng.uniform(0.0, 0.9), rng.uniform(-0.8, 0.8)])
        d = rng.uniform(-delta_range, delta_range, k)
        dd = d[0] if k == 1 else d
        det = mech.det_a(pose, dd)
        if np.isfinite(det) and abs(det) > 0.05:
            out_p.append(pose)
            out_d.append(dd)
    return out_p, out_d


@pytest.mark.parametrize('mode', MODES)
@pytest.mark.parametrize('maker', [Mechanism.paper, three_prismatic])
def test_a_and_b_match_central_differences_of_the_constraints(mode, maker):
    mech = maker(working_mode=mode) if maker is Mechanism.paper else maker(mode)
    k = mech.n_prismatic
    h = 1e-6
    for pose, delta in zip(*random_reachable(mech, 20, 1)):
        theta, ok = mech.inverse_kinematics(pose, delta)
        assert ok.all()
        np.testing.assert_allclose(constraints(mech, pose, theta, delta), 0.0, atol=1e-12)
        a, b = mech.jacobians(pose, delta)
        assert a.shape == (3, 3) and b.shape == (3, 3 + k)
        a_fd = np.column_stack([
            (constraints(mech, pose + h * e, theta, delta)
             - constraints(mech, pose - h * e, theta, delta)) / (2 * h) for e in np.eye(3)])
        dvec = np.atleast_1d(delta)
        cols = [(constraints(mech, pose, theta + h * e, delta)
                 - constraints(mech, pose, theta - h * e, delta)) / (2 * h) for e in np.eye(3)]
        for j in range(k):
            e = np.eye(k)[j] * h
            dp, dm = dvec + e, dvec - e
            cols.append((constraints(mech, pose, theta, dp if k > 1 else dp[0])
                         - constraints(mech, pose, theta, dm if k > 1 else dm[0])) / (2 * h))
        np.testing.assert_allclose(a, a_fd, atol=1e-8)
        np.testing.assert_allclose(b, np.column_stack(cols), atol=1e-8)


@pytest.mark.parametrize('mode', MODES)
@pytest.mark.parametrize('maker', [Mechanism.paper, three_prismatic])
def test_jacobian_matches_differences_of_the_forward_kinematics(mode, maker):
    mech = maker(working_mode=mode) if maker is Mechanism.paper else maker(mode)
    k = mech.n_prismatic
    h = 1e-6
    for pose, delta in zip(*random_reachable(mech, 10, 2)):
        theta, _ = mech.inverse_kinematics(pose, delta)
        jac = mech.jacobian(pose, delta)
        assert jac.shape == (3, 3 + k)
        q = np.concatenate([theta, np.atleast_1d(delta)])
        fd = []
        for n in range(3 + k):
            e = np.eye(3 + k)[n] * h

            def fk(qq):
                d = qq[3:] if k > 1 else qq[3]
                return mech.forward_kinematics(qq[:3], d, guess=pose)
            fd.append((fk(q + e) - fk(q - e)) / (2 * h))
        np.testing.assert_allclose(jac, np.column_stack(fd), atol=1e-6)
        # the 3RRR Jacobian is the revolute block
        np.testing.assert_allclose(mech.jacobian(pose, delta, redundant=False), jac[:, :3])


@pytest.mark.parametrize('mode', MODES)
def test_inverse_forward_round_trip_finds_every_assembly_mode(mode):
    mech = Mechanism.paper(working_mode=mode)
    counts = set()
    for pose, delta in zip(*random_reachable(mech, 40, 3)):
        theta, ok = mech.inverse_kinematics(pose, delta)
        sols = mech.forward_kinematics(theta, delta)
        assert 1 <= len(sols) <= 6
        counts.add(len(sols))
        # every solution closes all chains, and the original pose is among them
        for sol in sols:
            np.testing.assert_allclose(constraints(mech, sol, theta, delta), 0.0, atol=1e-10)
        err = np.abs(sols - pose)
        err[:, 2] = np.abs(np.remainder(sols[:, 2] - pose[2] + np.pi, 2 * np.pi) - np.pi)
        assert err.max(axis=1).min() < 1e-9
        # the local solver follows the nearby solution from a perturbed guess
        local = mech.forward_kinematics(theta, delta, guess=pose + [2e-3, -2e-3, 5e-3])
        np.testing.assert_allclose(local, pose, atol=1e-10)
    assert counts <= {2, 4, 6}  # real roots of the sextic come in an even number


def test_forward_kinematics_agrees_with_a_multistart_newton_search():
    """Every assembly mode that Newton finds from 3000 random starts is among the solutions."""
    mech = Mechanism.paper()
    rng = np.random.default_rng(7)
    counts = []
    thetas = [mech.inverse_kinematics(p, 0.0)[0] for p in random_reachable(mech, 4, 9)[0]]
    while len(thetas) < 16:   # random actuator positions, some with four assembly modes
        theta = rng.uniform(-np.pi, np.pi, 3)
        if len(mech.forward_kinematics(theta, 0.0)) >= 2 + 2 * (len(thetas) % 2):
            thetas.append(theta)
    for theta in thetas:
        sols = mech.forward_kinematics(theta, 0.0)
        starts = np.column_stack([rng.uniform(-0.6, 1.8, 3000), rng.uniform(-0.6, 1.6, 3000),
                                  rng.uniform(-np.pi, np.pi, 3000)])
        found = mech.forward_kinematics(np.broadcast_to(theta, (3000, 3)), 0.0, guess=starts,
                                        max_iter=60)
        found = found[np.isfinite(found).all(axis=1)]
        assert len(found) > 0
        for sol in found:
            np.testing.assert_allclose(constraints(mech, sol, theta, 0.0), 0.0, atol=1e-9)
            d = np.abs(sols - sol)
            d[:, 2] = np.abs(np.remainder(d[:, 2] + np.pi, 2 * np.pi) - np.pi)
            assert d.max(axis=1).min() < 1e-7, f'missed assembly mode {sol} for theta {theta}'
        counts.append(len(sols))
    assert max(counts) >= 4


def test_vectorized_and_single_pose_paths_agree():
    mech = three_prismatic(('left', 'right', 'right'))
    poses, deltas = random_reachable(mech, 30, 4)
    poses, deltas = np.array(poses), np.array(deltas)
    ev = mech.evaluate(poses, deltas)
    g = mech.gain(poses, deltas, homogenization='rigid')
    dxy, dphi = mech.max_pose_error(poses, deltas)
    for n in range(len(poses)):
        one = mech.evaluate(poses[n], deltas[n])
        np.testing.assert_allclose(one.theta, ev.theta[n], rtol=1e-13)
        np.testing.assert_allclose(one.jacobian, ev.jacobian[n], rtol=1e-12, atol=1e-14)
        assert one.gamma == pytest.approx(ev.gamma[n], rel=1e-12)
        assert one.det_a == pytest.approx(ev.det_a[n], rel=1e-12)
        assert mech.gain(poses[n], deltas[n], homogenization='rigid') == \
            pytest.approx(g[n], rel=1e-12)
        assert mech.max_pose_error(poses[n], deltas[n]) == \
            pytest.approx((dxy[n], dphi[n]), rel=1e-12)
    # broadcasting: a (5, 30, 3) batch against a (5, 1, 3) delta
    big = np.broadcast_to(poses, (5, 30, 3))
    dd = np.broadcast_to(deltas[:1], (5, 1, 3))
    assert mech.gain(big, dd).shape == (5, 30)


def test_gain_and_errors_follow_the_paper_definitions():
    """Check gamma = || |H J| dtheta ||_2 and |J| dtheta computed the long way with numpy."""
    mech = Mechanism.paper()
    dtheta = np.array([math.radians(0.025)] * 3 + [40e-6])
    for pose, delta in zip(*random_reachable(mech, 20, 5)):
        jac = mech.jacobian(pose, delta)
        err = np.abs(jac) @ dtheta
        assert mech.max_pose_error(pose, delta) == pytest.approx(
            (math.hypot(err[0], err[1]), err[2]), rel=1e-12)
        p1, p2 = (np.array([[math.cos(pose[2]), -math.sin(pose[2])],
                            [math.sin(pose[2]), math.cos(pose[2])]]) @ mech.platform_points[i]
                  for i in (0, 1))
        beta = math.atan2(*(p2 - p1)[::-1])
        cb, sb = math.cos(beta), math.sin(beta)
        h = np.array([[cb, sb, 0], [-sb, cb, 0], [-sb, cb, np.linalg.norm(p2 - p1)]])
        gamma = np.linalg.norm(np.abs(h @ jac) @ dtheta)
        assert mech.gain(pose, delta) == pytest.approx(gamma, rel=1e-12)
        # rigid-body reading: velocities of P1 (both components) and the normal one of P2
        rot = np.array([[cb, sb], [-sb, cb]])
        v1 = np.hstack([np.eye(2), [[-p1[1]], [p1[0]]]]) @ jac
        v2 = np.hstack([np.eye(2), [[-p2[1]], [p2[0]]]]) @ jac
        h_rigid = np.vstack([rot @ v1, (rot @ v2)[1]])
        assert mech.gain(pose, delta, homogenization='rigid') == pytest.approx(
            np.linalg.norm(np.abs(h_rigid) @ dtheta), rel=1e-12)
        # 3RRR: the delta error does not count
        assert mech.gain(pose, delta, redundant=False) == pytest.approx(
            np.linalg.norm(np.abs(h @ jac[:, :3]) @ dtheta[:3]), rel=1e-12)


def test_paper_scale_of_det_a_and_gamma():
    mech = Mechanism.paper()
    centre = (0.6, math.sqrt(27) / 15, 0.0)
    assert mech.det_a(centre, 0.0) == pytest.approx(0.4545, abs=1e-3)
    assert 0.5e-3 < mech.gain(centre, 0.0) < 0.7e-3   # "about 0.6 mm" (READING-NOTES)
    plain = mech.non_redundant()
    assert plain.gain(centre) == pytest.approx(mech.gain(centre, 0.0, redundant=False),
                                               rel=1e-14)


def test_mirror_symmetry_of_the_paper_geometry():
    """
    Mirror: x -> 1.2 - x, phi -> -phi, delta -> -delta, left <-> right, chains 2 <-> 3.

    The maximal pose errors, |det A| and cond(J) are mirror invariant as they are. gamma is
    invariant when the homogenization points are mirrored too: eq. 7 measures along P1 -> P2,
    whose mirror image is P1 -> P3, so the mirrored mechanism homogenizes with chains (1, 3).
    With (1, 2) on both sides gamma differs by tens of percent: eq. 7 is not symmetric.
    """
    left = Mechanism.paper(working_mode=('left',) * 3)
    right = Mechanism.paper(working_mode=('right',) * 3)
    right13 = Mechanism.paper(working_mode=('right',) * 3, homogenization_points=(1, 3))
    rng = np.random.default_rng(6)
    n = 3000
    poses = np.column_stack([rng.uniform(0.2, 1.0, n), rng.uniform(0.0, 0.9, n),
                             rng.uniform(-0.8, 0.8, n)])
    delta = rng.uniform(-0.4, 0.4, n)
    mirror = poses * [-1, 1, -1] + [1.2, 0, 0]
    for hom in ('paper', 'rigid'):
        g, gm = left.gain(poses, delta, homogenization=hom), \
            right13.gain(mirror, -delta, homogenization=hom)
        assert np.array_equal(np.isnan(g), np.isnan(gm))
        assert np.isfinite(g).sum() > 1000
        np.testing.assert_allclose(gm, g, rtol=1e-10)
        assert np.nanmax(np.abs(right.gain(mirror, -delta, homogenization=hom) / g - 1)) > 0.1
    for a, b in zip(left.max_pose_error(poses, delta), right.max_pose_error(mirror, -delta)):
        np.testing.assert_allclose(b, a, rtol=1e-10)
    np.testing.assert_allclose(np.abs(right.det_a(mirror, -delta)),
                               np.abs(left.det_a(poses, delta)), rtol=1e-10, atol=1e-15)
    ok = ~np.isnan(g)
    np.testing.assert_allclose(right.condition_number(mirror[ok][:200], -delta[ok][:200]),
                               left.condition_number(poses[ok][:200], delta[ok][:200]),
                               rtol=1e-8)


def singular_pose(mech, delta=0.0):
    """Find a type-2 singular pose: det A changes sign along a segment at phi = -40 deg."""
    phi = math.radians(-40.0)
    xs = np.linspace(0.2, 1.0, 801)
    for y in np.linspace(0.1, 0.7, 61):
        poses = np.column_stack([xs, np.full_like(xs, y), np.full_like(xs, phi)])
        det = mech.det_a(poses, delta)
        sign = np.sign(det)
        flips = np.nonzero(np.isfinite(det[:-1]) & np.isfinite(det[1:])
                           & (sign[:-1] * sign[1:] < 0))[0]
        if flips.size:
            i = flips[0]
            x = brentq(lambda v: mech.det_a((v, y, phi), delta), xs[i], xs[i + 1], xtol=1e-15)
            return (x, y, phi)
    raise AssertionError('no type-2 singularity found')


def test_constructed_type2_singularity_is_flagged_without_warnings():
    mech = Mechanism.paper()
    pose = singular_pose(mech)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert abs(mech.det_a(pose, 0.0)) < 1e-9
        assert mech.gain(pose, 0.0) == math.inf
        assert mech.max_pose_error(pose, 0.0) == (math.inf, math.inf)
        ev = mech.evaluate(pose, 0.0)
        assert ev.type2 and ev.reachable and ev.gamma == math.inf
        assert mech.singularities(pose, 0.0)[1]
        assert mech.condition_number(pose, 0.0) == math.inf
        # the same in a vectorized call, beside a regular pose
        batch = np.array([pose, (0.6, 0.35, 0.0)])
        g = mech.gain(batch, 0.0)
        assert g[0] == math.inf and np.isfinite(g[1])
        assert mech.evaluate(batch, 0.0).type2.tolist() == [True, False]
        # gamma grows without bound towards it
        near = [mech.gain((pose[0] + e, pose[1], pose[2]), 0.0) for e in (1e-2, 1e-3, 1e-4)]
        assert near[0] < near[1] < near[2]


def test_type1_singularity_of_a_stretched_chain():
    mech = Mechanism.paper()
    # put P2 at distance l1 + l2 from G2 along 45 degrees with phi = 0
    p2 = 1.2 * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)])
    pose = np.array([p2[0] + 0.1, p2[1] + math.sqrt(0.03) / 3, 0.0]) - [1e-12, 1e-12, 0]
    t1, t2 = mech.singularities(pose, 0.0, type1_tol=1e-5)
    assert t1.tolist() == [False, True, False] and not t2
    # the sine of the elbow angle grows like the square root of the distance from the locus
    assert not mech.singularities(pose - [1e-3, 1e-3, 0], 0.0, type1_tol=1e-5)[0].any()
    a, b = mech.jacobians(pose, 0.0)
    assert abs(b[1, 1]) < 1e-5
    # just beyond: chain 2 cannot close
    theta, ok = mech.inverse_kinematics(pose + [1e-4, 1e-4, 0], 0.0)
    assert ok.tolist() == [True, False, True] and math.isnan(theta[1])


def test_unreachable_poses_give_nan_and_a_mask_not_an_exception():
    mech = Mechanism.paper()
    poses = np.array([[0.6, 0.35, 0.0], [3.0, 3.0, 0.0], [0.6, 1.5, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        theta, ok = mech.inverse_kinematics(poses, 0.0)
        assert ok[0].all() and not ok[1].any()
        assert np.isnan(theta[1]).all() and np.isfinite(theta[0]).all()
        g = mech.gain(poses, 0.0)
        assert np.isfinite(g[0]) and np.isnan(g[1]) and np.isnan(g[2])
        ev = mech.evaluate(poses, 0.0)
        assert ev.reachable.tolist() == [True, False, False]
        assert np.isnan(ev.jacobian[1]).all()
        assert math.isnan(mech.gain((3.0, 3.0, 0.0), 0.0))
        assert not mech.evaluate((3.0, 3.0, 0.0), 0.0).reachable


def test_condition_number_matches_numpy():
    mech = Mechanism.paper()
    poses, deltas = random_reachable(mech, 10, 8)
    for pose, d in zip(poses, deltas):
        assert mech.condition_number(pose, d) == pytest.approx(
            np.linalg.cond(mech.jacobian(pose, d)), rel=1e-10)


def test_workspace_map_matches_pointwise_evaluation():
    mech = Mechanism.paper()
    x = np.linspace(-0.2, 1.4, 33)
    y = np.linspace(-0.2, 1.2, 29)
    wm = mech.workspace_map(x, y, phi=0.3, delta=0.2)
    assert wm.reachable.shape == wm.det_a.shape == wm.gamma.shape == (29, 33)
    assert 0.2 < wm.reachable.mean() < 0.9
    for iy, ix in [(10, 16), (3, 5), (20, 30), (14, 14)]:
        pose = (x[ix], y[iy], 0.3)
        g = mech.gain(pose, 0.2)
        assert (math.isnan(g) and math.isnan(wm.gamma[iy, ix])) or g == wm.gamma[iy, ix]


def test_mantella_peer_cross_check():
    """All 100 values of Mantella's 3PRRR test fixture (see its README for the conventions)."""
    data = ROOT / 'test' / 'data' / 'mantella-3prrr'      # MIT, see its README and LICENSE
    poses = np.loadtxt(data / 'endEffectorPoses_3x100.input').reshape(3, 100).T
    expected = np.loadtxt(data / 'parallelKinematicMachine3prrr_100x1.expected')
    mech = Mechanism(
        base_joints=[(0.6, 1.039230484541327), (0.0, 0.0), (1.2, 0.0)],
        platform_points=[(-0.000066580445834, 0.106954081945581),
                         (-0.092751709777083, -0.053477040972790),
                         (0.092818290222917, -0.053477040972790)],
        base_link_lengths=[0.6] * 3, coupler_link_lengths=[0.6] * 3,
        working_mode=('left',) * 3, revolute_errors=(0.0, 0.0, 0.0),
        prismatic=[PrismaticActuator(1, math.pi / 2, (-1.0, 1.0), 0.0),
                   PrismaticActuator(2, math.pi, (-1.0, 1.0), 0.0),
                   PrismaticActuator(3, math.pi, (-1.0, 1.0), 0.0)])
    delta = [0.009376303840997, 0.091501367086860, 0.092977707039855]
    ours = poses * [1.0, 1.0, -1.0]       # Mantella rotates by -phi
    reachable = mech.evaluate(ours, delta).reachable
    np.testing.assert_array_equal(~reachable, expected == 1.0)
    assert (~reachable).sum() == 30
    cond = mech.condition_number(ours[reachable], delta)
    np.testing.assert_allclose(1.0 - 1.0 / cond, expected[reachable], rtol=0, atol=1e-9)
    # and one at a time through the single-pose path
    for pose, value in zip(ours, expected):
        ev = mech.evaluate(pose, delta)
        if value == 1.0:
            assert not ev.reachable
        else:
            assert 1.0 - 1.0 / np.linalg.cond(ev.jacobian) == pytest.approx(value, abs=1e-9)


def test_config_file_is_table_one():
    mech = Mechanism.from_yaml(ROOT / 'config' / 'mechanism.yaml')
    assert mech.to_dict() == Mechanism.paper(working_mode=('right',) * 3).to_dict()
    assert Mechanism.from_dict(mech.to_dict()).to_dict() == mech.to_dict()


# ------------------------------------------------------------------------------ bad input

@pytest.mark.parametrize('pose, field', [
    ([0.6, 0.3], 'shape'),
    (np.zeros((4, 2)), 'shape'),
    ([0.6, math.nan, 0.0], 'pose[1]'),
    ([[0.6, 0.3, 0.0], [0.6, 0.3, math.inf]], 'pose[1, 2]'),
    ('abc', 'pose'),
])
def test_bad_poses_are_refused_with_the_field_and_value(pose, field):
    mech = Mechanism.paper()
    for call in (mech.gain, mech.inverse_kinematics, mech.evaluate, mech.jacobian, mech.det_a):
        with pytest.raises(ValueError, match='pose') as exc:
            call(pose, 0.0)
        assert field.split('[')[0] in str(exc.value)
    with pytest.raises(ValueError, match=r'pose\[1\] \(y\) must be finite, got nan'):
        mech.gain([0.6, math.nan, 0.0], 0.0)
    with pytest.raises(ValueError, match=r'pose\[1, 2\] = inf'):
        mech.gain([[0.6, 0.3, 0.0], [0.6, 0.3, math.inf]], 0.0)


def test_delta_outside_the_stroke_is_refused_unless_lifted():
    mech = Mechanism.paper()
    with pytest.raises(ValueError, match=r'delta\[0\] = 0\.6 m is outside the stroke'):
        mech.gain((0.6, 0.35, 0.0), 0.6)
    with pytest.raises(ValueError, match=r'delta\[0\] = -0\.7 m'):
        mech.gain(np.zeros((3, 3)) + [0.6, 0.35, 0.0], [0.0, -0.7, 0.1])
    with pytest.raises(ValueError, match=r'delta\[0\] must be finite, got nan'):
        mech.gain((0.6, 0.35, 0.0), math.nan)
    with pytest.raises(ValueError, match='does not broadcast'):
        mech.gain(np.zeros((3, 3)), [0.0, 0.1])
    lifted = mech.lift_stroke()
    assert np.isfinite(lifted.gain((0.6, 0.35, 0.0), 0.6))
    with pytest.raises(ValueError, match='shape'):
        three_prismatic().gain((0.6, 0.35, 0.0), 0.1)
    with pytest.raises(ValueError, match='no prismatic actuator'):
        mech.non_redundant().gain((0.6, 0.35, 0.0), 0.1)


def test_bad_geometry_is_refused_with_the_field_and_value(tmp_path):
    with pytest.raises(ValueError, match=r'working_mode\[1\] must be "left" or "right", got '
                                         r"'up'"):
        Mechanism.paper(working_mode=('left', 'up', 'left'))
    with pytest.raises(ValueError, match='working_mode must be three'):
        Mechanism.paper(working_mode='left')
    with pytest.raises(ValueError, match=r'base_link_lengths must be positive'):
        Mechanism.paper(base_link_lengths=[0.6, -0.6, 0.6])
    with pytest.raises(ValueError, match=r'platform_points must have shape \(3, 2\)'):
        Mechanism.paper(platform_points=[[0, 0], [1, 1]])
    with pytest.raises(ValueError, match='at most one actuator per chain'):
        Mechanism.paper(prismatic=(PrismaticActuator(1), PrismaticActuator(1)))
    with pytest.raises(ValueError, match=r'prismatic.chain must be 1, 2 or 3, got 4'):
        PrismaticActuator(chain=4)
    with pytest.raises(ValueError, match=r'prismatic.stroke must satisfy min <= max'):
        PrismaticActuator(chain=1, stroke=(0.5, -0.5))
    with pytest.raises(ValueError, match='homogenization must be one of'):
        Mechanism.paper().gain((0.6, 0.35, 0.0), 0.0, homogenization='exact')
    text = (ROOT / 'config' / 'mechanism.yaml').read_text()
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text.replace('type2_tol:', 'type2_tolerance:'))
    with pytest.raises(ValueError, match=r"mechanism: unknown key\(s\) \['type2_tolerance'\]"):
        Mechanism.from_yaml(bad)
    bad.write_text(text.replace('alpha: 0.0', 'angle: 0.0'))
    with pytest.raises(ValueError, match=r"prismatic\[0\]: unknown key\(s\) \['angle'\]"):
        Mechanism.from_yaml(bad)
    bad.write_text(text.replace('[right, right, right]', '[right, rihgt, right]'))
    with pytest.raises(ValueError, match=r"working_mode\[1\] .* got 'rihgt'"):
        Mechanism.from_yaml(bad)
    bad.write_text(text.replace('  base_link_lengths: [0.6, 0.6, 0.6]', ''))
    with pytest.raises(ValueError, match=r"mechanism: missing key\(s\) \['base_link_lengths'\]"):
        Mechanism.from_yaml(bad)
    bad.write_text(text.replace('error: 4.0e-05', 'error: fourty'))
    with pytest.raises(ValueError, match=r'prismatic\[0\]: prismatic.error must be a finite '
                                         r'number, got .fourty.'):
        Mechanism.from_yaml(bad)
    bad.write_text('mechanism: [1, 2')
    with pytest.raises(ValueError, match='not valid YAML'):
        Mechanism.from_yaml(bad)


@settings(max_examples=200, deadline=None)
@given(x=st.floats(0.1, 1.1), y=st.floats(-0.1, 1.0), phi=st.floats(-1.0, 1.0),
       delta=st.floats(-0.5, 0.5), mode=st.sampled_from(MODES))
def test_property_inverse_then_forward_kinematics_returns_the_pose(x, y, phi, delta, mode):
    mech = Mechanism.paper(working_mode=mode)
    pose = np.array([x, y, phi])
    ev = mech.evaluate(pose, delta)
    assume(ev.reachable and abs(ev.det_a) > 0.02)
    # the cheap single-pose path and the vectorized one agree
    batch = mech.evaluate(pose[None], delta)
    assert batch.gamma[0] == pytest.approx(ev.gamma, rel=1e-12)
    np.testing.assert_allclose(constraints(mech, pose, ev.theta, delta), 0.0, atol=1e-12)
    assert np.isfinite(ev.gamma) and ev.gamma > 0
    back = mech.forward_kinematics(ev.theta, delta, guess=pose + 1e-3)
    np.testing.assert_allclose(back, pose, atol=1e-9)
