"""
Drivers of the kernels: evaluation of poses, the accuracy indices, the Jacobians.

Each function takes the precomputed :class:`~.kernels.Geometry`, the prismatic actuators (for
the strokes of delta) and the inputs of the matching :class:`~rrr_redundancy.mechanism.Mechanism`
method, dispatches one pose to the float kernels and many to the array kernels, and masks
unreachable (NaN) and type-2 singular (inf) poses.
"""

from __future__ import annotations

import math

import numpy as np

from .inputs import pose_arrays, single_pose
from .kernels import (a_rows, adjugate, ArrayNS, b_raw, chains, FloatNS, gamma_raw,
                      jacobian_raw, kernel_inputs, pose_error_raw, stack_matrix, weights)
from .types import Evaluation, Indices

#: poses per block in the vectorized indices: keeps the temporaries in the CPU cache
CHUNK = 8192


def inverse_kinematics(geo, prismatic, pose, delta):
    """Return ``(theta, reachable)``, both (..., 3); see :meth:`Mechanism.inverse_kinematics`."""
    single, ns, x, y, c, s, deltas = kernel_inputs(pose, delta, prismatic)
    with np.errstate(all='ignore'):
        ch = chains(ns, geo, x, y, c, s, deltas)
        theta = [ns.atan2(t.ly, t.lx) for t in ch]
    theta = np.array(theta) if single else np.stack(theta, axis=-1)
    return theta, ~np.isnan(theta)


def evaluate(geo, prismatic, pose, delta, redundant, homogenization, type1_tol, type2_tol):
    """Return the :class:`Evaluation` of poses; see :meth:`Mechanism.evaluate`."""
    single = single_pose(pose, delta, prismatic)
    if single is not None:
        return evaluate_single(geo, single, redundant, homogenization, type1_tol, type2_tol)
    x, y, phi, deltas = pose_arrays(pose, delta, prismatic)
    with np.errstate(all='ignore'):
        c, s = np.cos(phi), np.sin(phi)
        ch = chains(ArrayNS, geo, x, y, c, s, deltas)
        cols, det = adjugate(ch)
        w = weights(ArrayNS, geo, ch, redundant)
        gamma = gamma_raw(ArrayNS, geo, ch, cols, det, c, s, w, homogenization)
        dxy, dphi = pose_error_raw(ArrayNS, cols, det, w)
        jac = stack_matrix(jacobian_raw(ArrayNS, geo, ch, cols, det, redundant), np.shape(x))
        theta = np.stack([np.arctan2(t.ly, t.lx) for t in ch], axis=-1)
        type1 = np.stack([t.k2r2 <= type1_tol * geo.l1l2[i] for i, t in enumerate(ch)],
                         axis=-1)
        chain_ok = ~np.isnan(theta)
        ok = chain_ok.all(axis=-1)
        type2 = ok & (np.abs(det) <= type2_tol)
    det = np.where(ok, det, np.nan)
    jac = np.where(ok[..., None, None], jac, np.nan)
    gamma, dxy, dphi = (np.where(type2, np.inf, np.where(ok, v, np.nan))
                        for v in (gamma, dxy, dphi))
    return Evaluation(theta, chain_ok, ok, det, jac, gamma, dxy, dphi, type1, type2)


def evaluate_single(geo, single, redundant, homogenization, type1_tol, type2_tol):
    """:func:`evaluate` of one pose ``(x, y, phi, deltas)`` in floats (Python scalars out)."""
    x, y, phi, deltas = single
    ns = FloatNS
    c, s = math.cos(phi), math.sin(phi)
    ch = chains(ns, geo, x, y, c, s, deltas)
    theta = [math.atan2(t.ly, t.lx) for t in ch]
    chain_ok = [not math.isnan(v) for v in theta]
    type1 = [t.k2r2 <= type1_tol * geo.l1l2[i] for i, t in enumerate(ch)]
    ok = all(chain_ok)
    if not ok:
        k = geo.k if redundant else 0
        nan = math.nan
        return Evaluation(np.array(theta), np.array(chain_ok), False, nan,
                          np.full((3, 3 + k), nan), nan, nan, nan, np.array(type1), False)
    cols, det = adjugate(ch)
    jac = np.array(jacobian_raw(ns, geo, ch, cols, det, redundant))
    if abs(det) <= type2_tol:
        inf = math.inf
        return Evaluation(np.array(theta), np.array(chain_ok), True, det, jac, inf, inf, inf,
                          np.array(type1), True)
    w = weights(ns, geo, ch, redundant)
    gamma = gamma_raw(ns, geo, ch, cols, det, c, s, w, homogenization)
    dxy, dphi = pose_error_raw(ns, cols, det, w)
    return Evaluation(np.array(theta), np.array(chain_ok), True, det, jac, gamma, dxy, dphi,
                      np.array(type1), False)


def indices(geo, prismatic, pose, delta, which, redundant, homogenization, type2_tol):
    """
    Shared cheap path of the indices of Mechanism, chunked over the flattened poses.

    ``which`` is ``'gamma'`` (gamma, m), ``'error'`` (``(dxy m, dphi rad)``), ``'det'``
    (det A) or ``'all'`` (:class:`Indices`); arrays of the pose shape, floats for one pose.
    """
    single = single_pose(pose, delta, prismatic)
    if single is not None:
        return indices_single(geo, single, which, redundant, homogenization, type2_tol)
    x, y, phi, deltas = pose_arrays(pose, delta, prismatic)
    shape = np.shape(x)
    x, y, phi = (np.ravel(v) for v in (x, y, phi))
    deltas = [np.ravel(d) for d in deltas]
    n = x.size
    nout = {'error': 2, 'all': 4}.get(which, 1)
    outs = [np.empty(n) for _ in range(nout)]
    with np.errstate(all='ignore'):
        for a in range(0, n, CHUNK):
            sl = slice(a, a + CHUNK)
            c, s = np.cos(phi[sl]), np.sin(phi[sl])
            ch = chains(ArrayNS, geo, x[sl], y[sl], c, s, [d[sl] for d in deltas])
            cols, det = adjugate(ch)
            ok = ~(np.isnan(ch[0].b) | np.isnan(ch[1].b) | np.isnan(ch[2].b))
            if which == 'det':
                outs[0][sl] = np.where(ok, det, np.nan)
                continue
            w = weights(ArrayNS, geo, ch, redundant)
            vals = ()
            if which in ('gamma', 'all'):
                vals = (gamma_raw(ArrayNS, geo, ch, cols, det, c, s, w, homogenization),)
            if which in ('error', 'all'):
                vals = vals + pose_error_raw(ArrayNS, cols, det, w)
            sing = ok & (np.abs(det) <= type2_tol)
            for out, v in zip(outs, vals):
                out[sl] = np.where(sing, np.inf, np.where(ok, v, np.nan))
            if which == 'all':
                outs[3][sl] = np.where(ok, det, np.nan)
    outs = [o.reshape(shape) for o in outs]
    if which == 'all':
        return Indices(*outs)
    return outs[0] if nout == 1 else tuple(outs)


def indices_single(geo, single, which, redundant, homogenization, type2_tol):
    """:func:`indices` of one pose ``(x, y, phi, deltas)`` in floats (``'all'`` excluded)."""
    x, y, phi, deltas = single
    c, s = math.cos(phi), math.sin(phi)
    ch = chains(FloatNS, geo, x, y, c, s, deltas)
    if math.isnan(ch[0].b) or math.isnan(ch[1].b) or math.isnan(ch[2].b):
        return (math.nan, math.nan) if which == 'error' else math.nan
    cols, det = adjugate(ch)
    if which == 'det':
        return det
    if abs(det) <= type2_tol:
        return (math.inf, math.inf) if which == 'error' else math.inf
    w = weights(FloatNS, geo, ch, redundant)
    if which == 'gamma':
        return gamma_raw(FloatNS, geo, ch, cols, det, c, s, w, homogenization)
    return pose_error_raw(FloatNS, cols, det, w)


def jacobians(geo, prismatic, pose, delta):
    """Return ``(A, B)`` of shapes (..., 3, 3) and (..., 3, 3 + k); see Mechanism.jacobians."""
    single, ns, x, y, c, s, deltas = kernel_inputs(pose, delta, prismatic)
    with np.errstate(all='ignore'):
        ch = chains(ns, geo, x, y, c, s, deltas)
        a = a_rows(ch)
        b = b_raw(geo, ch)
    if single:
        return np.array(a), np.array(b)
    shape = np.shape(x)
    return stack_matrix(a, shape), stack_matrix(b, shape)


def jacobian(geo, prismatic, pose, delta, redundant):
    """J = -A^-1 B, shape (..., 3, 3 + k) or (..., 3, 3); see :meth:`Mechanism.jacobian`."""
    single, ns, x, y, c, s, deltas = kernel_inputs(pose, delta, prismatic)
    with np.errstate(all='ignore'):
        ch = chains(ns, geo, x, y, c, s, deltas)
        cols, det = adjugate(ch)
        jac = jacobian_raw(ns, geo, ch, cols, det, redundant)
    if single:
        return np.array(jac)
    return stack_matrix(jac, np.shape(x))


def condition_number(ev):
    """2-norm condition number of the Jacobians of an :class:`Evaluation` (NaN, inf masked)."""
    jac = np.asarray(ev.jacobian)
    ok = np.asarray(ev.reachable) & ~np.asarray(ev.type2)
    out = np.full(ok.shape, np.nan)
    out[np.asarray(ev.type2)] = np.inf
    if ok.any():
        sv = np.linalg.svd(jac[ok], compute_uv=False)
        with np.errstate(divide='ignore'):
            out[ok] = sv[..., 0] / sv[..., -1]
    return float(out) if out.ndim == 0 else out
