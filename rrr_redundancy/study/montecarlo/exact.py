"""Joint-error samples, the exact pose errors by forward kinematics, per-pose statistics."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .settings import (_FAR, _MODE_CHANGED, _NO_SOLUTION, _NON_CONVERGED, _OK, CHUNK,
                       DISTRIBUTIONS, FK_TOL, MAX_DISTANCE, MAX_ROTATION, VERIFY)
from ...mechanism import Mechanism


# ------------------------------------------------------------------------- validation

def _positive_int(name, value, minimum=1):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f'{name} must be an integer >= {minimum}, got {value!r}')
    return int(value)


def _distributions(distributions):
    if isinstance(distributions, str):
        distributions = (distributions,)
    try:
        out = tuple(distributions)
    except TypeError:
        raise ValueError(f'distribution must be one or more of {DISTRIBUTIONS}, got '
                         f'{distributions!r}') from None
    if not out:
        raise ValueError(f'distribution must be one or more of {DISTRIBUTIONS}, got none')
    for d in out:
        if d not in DISTRIBUTIONS:
            raise ValueError(f'distribution must be one of {DISTRIBUTIONS}, got {d!r}')
    return tuple(d for d in DISTRIBUTIONS if d in out)


def _band(band):
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ValueError(f'band must be a pair (lo, hi) of |det A|, got {band!r}') from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise ValueError(f'band must satisfy 0 <= lo < hi, got {band!r}')
    return lo, hi


def _joint_errors(mech, redundant):
    """Return dtheta (m,) of the run: (3 + k,) if delta's error counts, else (3,)."""
    return np.array(mech.joint_errors if redundant else mech.joint_errors[:3], dtype=float)


# ------------------------------------------------------------------------- samples

def corner_errors(joint_errors) -> np.ndarray:
    """
    Return all ``2^m`` corners of the box ``|e_i| <= dtheta_i``: shape (2^m, m).

    ``joint_errors`` is dtheta, shape (m,) (rad for the revolute joints, m for delta).
    """
    d = np.asarray(joint_errors, dtype=float)
    if d.ndim != 1 or d.size == 0 or not np.all(np.isfinite(d)) or np.any(d < 0.0):
        raise ValueError(f'joint_errors must be finite, >= 0, shape (m,), got {joint_errors!r}')
    m = d.size
    bits = (np.arange(2 ** m)[:, None] >> np.arange(m)[None, :]) & 1
    return (2.0 * bits - 1.0) * d


def uniform_errors(rng: np.random.Generator, joint_errors, n_poses: int,
                   per_pose: int) -> np.ndarray:
    """
    Return uniform samples in the box ``|e_i| <= dtheta_i``: shape (n_poses, per_pose, m).

    ``rng`` is a seeded :class:`numpy.random.Generator`; ``joint_errors`` dtheta (m,).
    """
    d = np.asarray(joint_errors, dtype=float)
    n_poses = _positive_int('n_poses', n_poses, 0)
    per_pose = _positive_int('per_pose', per_pose)
    return rng.uniform(-1.0, 1.0, size=(n_poses, per_pose, d.size)) * d


# ------------------------------------------------------------------------- exact errors

class ExactErrors(NamedTuple):
    """Exact pose errors of poses x samples; see :func:`exact_pose_errors`."""

    deviation: np.ndarray  #: (P, S, 3) converged pose - nominal pose (m, m, rad); NaN if invalid
    #: (P, S) int8: 0 valid; Newton failures not re-solved: 1 non-converged, 2 mode changed,
    #: 3 too far; 4 no solution in the nominal assembly mode within the limits (re-solved)
    status: np.ndarray
    det_a: np.ndarray      #: (P,) signed det A of the nominal configurations
    rescued: int = 0       #: Newton failures that the polynomial FK solved (now valid)


def _deltas(mech, deltas, n):
    """Return deltas as (n, k) floats (k = mech.n_prismatic)."""
    k = mech.n_prismatic
    if k == 0:
        return np.zeros((n, 0))
    d = np.asarray(deltas, dtype=float)
    if k == 1 and d.ndim <= 1:
        d = np.broadcast_to(d.reshape(-1) if d.ndim else d, (n,))[:, None]
    d = np.broadcast_to(d, (n, k))
    return np.array(d)


def _delta_arg(d):
    """Return the ``delta`` argument of the Mechanism methods from deltas (..., k)."""
    k = d.shape[-1]
    if k == 0:
        return None
    return d[..., 0] if k == 1 else d


def _det_from_elbows(mech, pose, elbows):
    """Signed det A (...) of poses (..., 3) against elbows (..., 3, 2) (no inverse kinematics)."""
    a = mech.closure(pose, elbows)[1]
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = (
        (a[..., i, 0], a[..., i, 1], a[..., i, 2]) for i in range(3))
    return a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)


def exact_pose_errors(mech: Mechanism, poses, deltas, errors, redundant=True, tol=FK_TOL,
                      max_distance=MAX_DISTANCE, max_rotation=MAX_ROTATION,
                      chunk=CHUNK, verify=VERIFY) -> ExactErrors:
    """
    Exact pose errors for joint errors, by the forward kinematics from the nominal pose.

    Parameters
    ----------
    mech : Mechanism
        The mechanism (its working mode, geometry and joint errors).
    poses : array_like, shape (P, 3)
        Nominal (commanded) poses (m, m, rad).
    deltas : array_like, shape (P,) or (P, k), or None
        Nominal delta (m) at each pose (None for a mechanism without prismatic actuator).
    errors : array_like, shape (S, m) or (P, S, m)
        Joint errors ``e``: m = 3 + k (rad, then m) if ``redundant``, else m = 3 (delta exact).
    redundant : bool
        Whether delta carries an error (False for the 3RRR baseline).
    tol : float
        Newton tolerance on ``max |f_i|`` (m^2).
    max_distance, max_rotation : float
        Largest position (m, hypot of x and y) and orientation (rad) change of a valid sample.
    chunk : int
        Poses x samples per Newton batch.
    verify : int
        At most this many Newton failures per pose are re-solved with every assembly mode
        (``forward_kinematics`` without guess, the degree-6 polynomial): the nearest
        solution in the nominal assembly mode within the limits makes the sample valid
        (``rescued``), none makes it ``4`` (no solution: the perturbed joints cannot be
        assembled near the pose in its mode, the first-order model has broken down).

    Returns
    -------
    ExactErrors
        ``deviation`` (P, S, 3): ``forward_kinematics(theta + e_theta, delta + e_delta,
        guess=pose) - pose`` (phi wrapped to (-pi, pi]), NaN where invalid; ``status`` (P, S);
        ``det_a`` (P,) nominal; ``rescued``. Valid: Newton converged (or the polynomial
        found the solution), the sign of det A (converged pose, perturbed elbows) equals the
        nominal one, and the pose moved at most ``max_distance`` and ``max_rotation``.

    """
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f'poses must have shape (P, 3), got shape {poses.shape}')
    n = len(poses)
    k = mech.n_prismatic
    d = _deltas(mech, deltas, n)
    m = 3 + k if redundant else 3
    e = np.asarray(errors, dtype=float)
    if e.ndim == 2:
        e = np.broadcast_to(e, (n,) + e.shape)
    if e.ndim != 3 or e.shape[0] != n or e.shape[2] != m:
        raise ValueError(f'errors must have shape (S, {m}) or ({n}, S, {m}), got shape '
                         f'{np.shape(errors)}')
    chunk = _positive_int('chunk', chunk)
    n_s = e.shape[1]
    theta, _ = mech.inverse_kinematics(poses, _delta_arg(d))
    det0 = mech.det_a(poses, _delta_arg(d))
    reach = np.all(np.isfinite(theta), axis=-1) & np.isfinite(det0)
    lifted = mech.lift_stroke()
    dev = np.full((n, n_s, 3), np.nan)
    status = np.full((n, n_s), _NON_CONVERGED, dtype=np.int8)
    rescued = 0
    step = max(1, chunk // max(n_s, 1))
    for a in range(0, n, step):
        sl = slice(a, min(a + step, n))
        ok_pose = reach[sl]
        if not ok_pose.any():
            continue
        idx = np.flatnonzero(ok_pose) + a
        es = e[idx]
        th = theta[idx][:, None, :] + es[..., :3]
        dd = np.broadcast_to(d[idx][:, None, :], es.shape[:2] + (k,)).copy()
        if redundant and k:
            dd = dd + es[..., 3:]
        darg = _delta_arg(dd)
        guess = np.broadcast_to(poses[idx][:, None, :], es.shape[:2] + (3,))
        x = lifted.forward_kinematics(th, darg, guess=guess, tol=tol)
        conv = np.all(np.isfinite(x), axis=-1)
        diff = x - poses[idx][:, None, :]
        diff[..., 2] = -np.remainder(-diff[..., 2] + math.pi, 2.0 * math.pi) + math.pi
        with np.errstate(invalid='ignore'):
            det1 = _det_from_elbows(mech, np.where(conv[..., None], x, guess),
                                    lifted.elbows(th, darg))
            same = np.sign(det1) == np.sign(det0[idx])[:, None]
            near = (np.hypot(diff[..., 0], diff[..., 1]) <= max_distance) & \
                (np.abs(diff[..., 2]) <= max_rotation)
        st = np.where(~conv, _NON_CONVERGED, np.where(~same, _MODE_CHANGED,
                                                      np.where(~near, _FAR, _OK)))
        status[idx] = st
        dev[idx] = np.where((st == _OK)[..., None], diff, np.nan)
    bad = (status != _OK) & reach[:, None]
    failed = np.argwhere(bad & (np.cumsum(bad, axis=1) <= max(int(verify), 0)))
    for i, j in failed:
        th = theta[i] + e[i, j, :3]
        dd = d[i] + (e[i, j, 3:] if redundant and k else 0.0)
        darg = None if k == 0 else (float(dd[0]) if k == 1 else dd)
        sols = lifted.forward_kinematics(th, darg)     # every assembly mode (polynomial)
        diff = sols - poses[i]
        diff[:, 2] = -np.remainder(-diff[:, 2] + math.pi, 2.0 * math.pi) + math.pi
        det1 = _det_from_elbows(mech, sols, lifted.elbows(th, darg))
        good = (np.sign(det1) == np.sign(det0[i])) & \
            (np.hypot(diff[:, 0], diff[:, 1]) <= max_distance) & \
            (np.abs(diff[:, 2]) <= max_rotation)
        if good.any():
            best = np.flatnonzero(good)[np.argmin(np.hypot(diff[good, 0], diff[good, 1]))]
            dev[i, j] = diff[best]
            status[i, j] = _OK
            rescued += 1
        else:
            status[i, j] = _NO_SOLUTION
    return ExactErrors(dev, status, det0, rescued)


# ------------------------------------------------------------------------- per-pose statistics

class PoseErrors(NamedTuple):
    """Per-pose extremes of the exact errors against the first-order model; see check_poses."""

    bound_dxy: np.ndarray    #: (P,) first-order dxy of eq. 5 (m)
    bound_dphi: np.ndarray   #: (P,) first-order dphi (rad)
    linear_dxy: np.ndarray   #: (P,) max over the samples of |(J e)_xy| (m)
    linear_dphi: np.ndarray  #: (P,) max over the samples of |(J e)_phi| (rad)
    exact_dxy: np.ndarray    #: (P,) max over the valid samples of the exact |error_xy| (m)
    exact_dphi: np.ndarray   #: (P,) max over the valid samples of the exact |error_phi| (rad)
    second_xy: np.ndarray    #: (P,) max |exact_xy - (J e)_xy| over the valid samples (m)
    second_phi: np.ndarray   #: (P,) max |exact_phi - (J e)_phi| (rad)
    det_a: np.ndarray        #: (P,) signed det A of the nominal configurations
    status: np.ndarray       #: (P, S) int8 sample status (see :class:`ExactErrors`)
    sample_ratio_dxy: np.ndarray   #: (P, S) |error_xy| / bound_dxy, NaN where invalid
    sample_ratio_dphi: np.ndarray  #: (P, S) |error_phi| / bound_dphi, NaN where invalid
    rescued: int = 0         #: Newton failures solved by the polynomial FK (see ExactErrors)


def _nanmax(a, axis=None):
    """Max ignoring NaN; NaN where everything is NaN (no warning)."""
    a = np.asarray(a, dtype=float)
    with np.errstate(invalid='ignore'):
        filled = np.where(np.isnan(a), -np.inf, a)
        out = np.max(filled, axis=axis) if a.size else np.float64(np.nan)
    return np.where(np.isneginf(out), np.nan, out)


def check_poses(mech: Mechanism, poses, deltas, errors, redundant=True, tol=FK_TOL,
                max_distance=MAX_DISTANCE, max_rotation=MAX_ROTATION,
                chunk=CHUNK, verify=VERIFY) -> PoseErrors:
    """
    Exact errors of joint-error samples at poses, against the first-order model of eq. 5.

    Same arguments as :func:`exact_pose_errors` (``errors`` (S, m) or (P, S, m)). The bound is
    :meth:`Mechanism.max_pose_error` (``redundant`` as given), the linear prediction ``J e``
    uses :meth:`Mechanism.jacobian`. Returns a :class:`PoseErrors` (SI units).
    """
    poses = np.asarray(poses, dtype=float)
    ex = exact_pose_errors(mech, poses, deltas, errors, redundant, tol, max_distance,
                           max_rotation, chunk, verify)
    n = len(poses)
    d = _delta_arg(_deltas(mech, deltas, n))
    bxy, bphi = (np.asarray(v, dtype=float).reshape(n)
                 for v in mech.max_pose_error(poses, d, redundant=redundant))
    jac = np.asarray(mech.jacobian(poses, d, redundant=redundant)).reshape(n, 3, -1)
    e = np.asarray(errors, dtype=float)
    e = np.broadcast_to(e, (n,) + e.shape) if e.ndim == 2 else e
    lin = np.einsum('pij,psj->psi', jac, e)
    dev = ex.deviation
    with np.errstate(invalid='ignore', divide='ignore'):
        exy = np.hypot(dev[..., 0], dev[..., 1])
        ephi = np.abs(dev[..., 2])
        sec_xy = np.hypot(dev[..., 0] - lin[..., 0], dev[..., 1] - lin[..., 1])
        sec_phi = np.abs(dev[..., 2] - lin[..., 2])
        r_xy = exy / bxy[:, None]
        r_phi = ephi / bphi[:, None]
    return PoseErrors(bxy, bphi, np.max(np.hypot(lin[..., 0], lin[..., 1]), axis=1),
                      np.max(np.abs(lin[..., 2]), axis=1), _nanmax(exy, 1), _nanmax(ephi, 1),
                      _nanmax(sec_xy, 1), _nanmax(sec_phi, 1), ex.det_a, ex.status,
                      r_xy, r_phi, ex.rescued)
