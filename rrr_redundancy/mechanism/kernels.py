"""
Numeric kernels of the mechanism package: per-chain terms, adj(A), J and the accuracy indices.

The kernels are written once and evaluated either on numpy arrays (:class:`ArrayNS`, every
quantity an array of one shape ``S``) or, for a single pose, on Python floats
(:class:`FloatNS`, several times faster than numpy on 0-d arrays). They read the mechanism
only through its precomputed :class:`Geometry`. See :mod:`rrr_redundancy.mechanism` for the
model and the notation.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Tuple

import numpy as np

from .inputs import MODES, pose_arrays, single_pose


def _msqrt(v):
    return math.sqrt(v) if v >= 0.0 else math.nan


def _mrecip(v):
    return 1.0 / v if v != 0.0 else math.inf


class FloatNS:
    """Math functions on Python floats (NaN for the square root of a negative, 1/0 = inf)."""

    sqrt = staticmethod(_msqrt)
    recip = staticmethod(_mrecip)
    atan2 = staticmethod(math.atan2)
    cos = staticmethod(math.cos)
    sin = staticmethod(math.sin)
    fabs = staticmethod(abs)


class ArrayNS:
    """The same math functions on numpy arrays (elementwise)."""

    sqrt = staticmethod(np.sqrt)
    recip = staticmethod(np.reciprocal)
    atan2 = staticmethod(np.arctan2)
    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)
    fabs = staticmethod(np.abs)


class Geometry(NamedTuple):
    """
    Geometry of a mechanism precomputed as Python floats for the kernels (immutable).

    Per-chain fields are tuples indexed by the 0-based chain i; lengths in m, angles in rad.
    Built once by :func:`geometry` when the Mechanism is constructed.
    """

    g: Tuple[Tuple[float, float], ...]
    """(3,) nominal base joints G_i at delta = 0, (x, y) (m)."""
    p: Tuple[Tuple[float, float], ...]
    """(3,) platform points P'_i in the platform frame, (x, y) (m)."""
    l1: Tuple[float, ...]
    """(3,) base link lengths l_i1 (m)."""
    l1sq: Tuple[float, ...]
    """(3,) l_i1^2 (m^2)."""
    l2sq: Tuple[float, ...]
    """(3,) l_i2^2 (m^2)."""
    lsq_diff: Tuple[float, ...]
    """(3,) l_i1^2 - l_i2^2 (m^2)."""
    l1l2: Tuple[float, ...]
    """(3,) l_i1 l_i2 (m^2), the scale of the type-1 test."""
    sigma: Tuple[float, ...]
    """(3,) +1.0 for the working mode ``"left"``, -1.0 for ``"right"``."""
    dtheta: Tuple[float, ...]
    """(3,) errors of the active revolute joints (rad)."""
    carried: Tuple[Tuple[Tuple[int, float, float, float], ...], ...]
    """(3,) per chain, the prismatic actuators carrying G_i: ``(j, ux, uy, error)`` (j the index
    in delta, ``(ux, uy)`` the rail direction, error in m)."""
    k: int
    """Number of prismatic actuators (length of delta)."""
    ha: int
    """0-based chain of the first homogenization point (eq. 7)."""
    hb: int
    """0-based chain of the second homogenization point."""
    hom_len: float
    """|P'_b - P'_a| (m)."""
    hom_beta0: Tuple[float, float]
    """Unit vector of P'_b - P'_a in the platform frame."""


def geometry(base_joints, platform_points, base_link_lengths, coupler_link_lengths,
             working_mode, revolute_errors, prismatic, homogenization_points) -> Geometry:
    """Precompute the :class:`Geometry` of validated constructor arguments (SI units)."""
    g = base_joints
    p = platform_points
    l1 = base_link_lengths
    l2 = coupler_link_lengths
    carried = [[] for _ in range(3)]
    for j, pa in enumerate(prismatic):
        ux, uy = pa.direction
        carried[pa.chain - 1].append((j, ux, uy, pa.error))
    ha, hb = (h - 1 for h in homogenization_points)
    vx = p[hb, 0] - p[ha, 0]
    vy = p[hb, 1] - p[ha, 1]
    hom_len = float(math.hypot(vx, vy))
    return Geometry(
        g=tuple((float(g[i, 0]), float(g[i, 1])) for i in range(3)),
        p=tuple((float(p[i, 0]), float(p[i, 1])) for i in range(3)),
        l1=tuple(float(v) for v in l1),
        l1sq=tuple(float(v) ** 2 for v in l1),
        l2sq=tuple(float(v) ** 2 for v in l2),
        lsq_diff=tuple(float(a * a - b * b) for a, b in zip(l1, l2)),
        l1l2=tuple(float(a * b) for a, b in zip(l1, l2)),
        sigma=tuple(MODES[m] for m in working_mode),
        dtheta=tuple(float(v) for v in revolute_errors),
        carried=tuple(tuple(c) for c in carried),
        k=len(prismatic),
        ha=ha, hb=hb,
        hom_len=hom_len,
        hom_beta0=(float(vx / hom_len), float(vy / hom_len)),
    )


class ChainTerms(NamedTuple):
    """
    Per-chain terms of the inverse kinematics and the Jacobians, from :func:`chains`.

    Each field is a float (one pose) or an array of the pose shape S; NaN where the chain
    cannot close.
    """

    sx: float
    """x of the rotated platform vector s_i = R(phi) P'_i (m)."""
    sy: float
    """y of s_i (m)."""
    ex: float
    """x of e_i = P_i - M_i, the coupler link (m)."""
    ey: float
    """y of e_i (m)."""
    lx: float
    """x of L_i = M_i - G_i, the base link (m)."""
    ly: float
    """y of L_i (m)."""
    b: float
    """B_ii = -2 L_i x e_i (m^2), the theta_i entry of B = df/dtheta."""
    k2r2: float
    """|L_i x e_i| = l_i1 l_i2 |sin| of the elbow angle (m^2), for the type-1 test."""


_new_tuple = tuple.__new__   # ChainTerms without the Python-level __new__ (the hot path)


def kernel_inputs(pose, delta, prismatic):
    """Return ``(single, ns, x, y, cos phi, sin phi, deltas)`` for the kernels."""
    single = single_pose(pose, delta, prismatic)
    if single is not None:
        x, y, phi, deltas = single
        return True, FloatNS, x, y, math.cos(phi), math.sin(phi), deltas
    x, y, phi, deltas = pose_arrays(pose, delta, prismatic)
    return False, ArrayNS, x, y, np.cos(phi), np.sin(phi), deltas


def chains(ns, geo, x, y, c, s, deltas):
    """
    Per-chain terms of the inverse kinematics and the Jacobians.

    ``x``, ``y`` (m), ``c``, ``s`` (cos and sin of phi) and each of ``deltas`` (m) are floats
    (``ns = FloatNS``) or arrays of one shape S (``ns = ArrayNS``). Returns a list of three
    :class:`ChainTerms`.
    """
    out = []
    g_, p_, carried = geo.g, geo.p, geo.carried
    lsq_diff, l1sq, sigma = geo.lsq_diff, geo.l1sq, geo.sigma
    for i in range(3):
        px, py = p_[i]
        gx, gy = g_[i]
        sx = c * px - s * py
        sy = s * px + c * py
        dx = x + sx - gx
        dy = y + sy - gy
        for j, ux, uy, _ in carried[i]:
            dx = dx - deltas[j] * ux
            dy = dy - deltas[j] * uy
        r2 = dx * dx + dy * dy
        inv = ns.recip(r2 + r2)
        k1 = (lsq_diff[i] + r2) * inv
        k2 = ns.sqrt(l1sq[i] * (inv + inv) - k1 * k1)
        sk2 = k2 if sigma[i] > 0 else -k2
        lx = k1 * dx - sk2 * dy
        ly = k1 * dy + sk2 * dx
        ex = dx - lx
        ey = dy - ly
        k2r2 = k2 * r2
        out.append(_new_tuple(ChainTerms, (sx, sy, ex, ey, lx, ly, 2.0 * (sk2 * r2), k2r2)))
    return out


def a_rows(ch):
    """Rows of A = df/dx, ``2 (e_ix, e_iy, s_i x e_i)``, from chain terms (nested tuples)."""
    return [(2.0 * t.ex, 2.0 * t.ey, 2.0 * (t.sx * t.ey - t.sy * t.ex)) for t in ch]


def adjugate_rows(rows):
    """Columns C_i of adj(A) (A^-1 = [C_0 C_1 C_2] / det) and det A, from the rows of A."""
    cols = []
    for i in range(3):
        a = rows[(i + 1) % 3]
        b = rows[(i + 2) % 3]
        cols.append((a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]))
    r0 = rows[0]
    c0 = cols[0]
    det = r0[0] * c0[0] + r0[1] * c0[1] + r0[2] * c0[2]
    return cols, det


def adjugate(ch):
    """Columns C_i of adj(A) (A^-1 = [C_0 C_1 C_2] / det) and det A, from chain terms."""
    return adjugate_rows([(2.0 * t.ex, 2.0 * t.ey, 2.0 * (t.sx * t.ey - t.sy * t.ex))
                          for t in ch])


def weights(ns, geo, ch, redundant):
    """
    Per-chain column weights ``|B_ii| dtheta_i + sum_j |B_i,3+j| ddelta_j``.

    Every prismatic column of J is proportional to the theta column of its chain (both are
    ``-C_i B_i. / det``), so ``|J| dtheta = sum_i |C_i| w_i / |det A|``.
    """
    w = []
    dtheta, carried = geo.dtheta, geo.carried
    for i in range(3):
        t = ch[i]
        wi = ns.fabs(t.b) * dtheta[i]
        if redundant:
            for _, ux, uy, err in carried[i]:
                wi = wi + ns.fabs(2.0 * (t.ex * ux + t.ey * uy)) * err
        w.append(wi)
    return w


def hom_matrix(geo, c, s, ch, homogenization):
    """Entries (cb, sb, h13, h23, h33) of the eq. 7 matrix H (J_h = H J)."""
    bx, by = geo.hom_beta0
    cb = c * bx - s * by
    sb = s * bx + c * by
    if homogenization == 'paper':
        return cb, sb, 0.0, 0.0, geo.hom_len
    ta = ch[geo.ha]
    sx, sy = ta.sx, ta.sy
    h13 = sb * sx - cb * sy              # e1 . perp(s_a)
    h23 = sb * sy + cb * sx              # e2 . perp(s_a)
    return cb, sb, h13, h23, h23 + geo.hom_len


def gamma_raw(ns, geo, ch, cols, det, c, s, w, homogenization):
    """Gain gamma = || |H J| dtheta ||_2 (m) from adj(A), det A and the weights (no masking)."""
    cb, sb, h13, h23, h33 = hom_matrix(geo, c, s, ch, homogenization)
    g0 = g1 = g2 = 0.0
    for i in range(3):
        cx, cy, cp = cols[i]
        q = cb * cy - sb * cx
        g0 = g0 + ns.fabs(cb * cx + sb * cy + h13 * cp) * w[i]
        g1 = g1 + ns.fabs(q + h23 * cp) * w[i]
        g2 = g2 + ns.fabs(q + h33 * cp) * w[i]
    return ns.sqrt(g0 * g0 + g1 * g1 + g2 * g2) * ns.fabs(ns.recip(det))


def pose_error_raw(ns, cols, det, w):
    """Maximal pose error |J| dtheta as ``(dxy m, dphi rad)`` (no masking)."""
    ex = ey = ep = 0.0
    for i in range(3):
        cx, cy, cp = cols[i]
        ex = ex + ns.fabs(cx) * w[i]
        ey = ey + ns.fabs(cy) * w[i]
        ep = ep + ns.fabs(cp) * w[i]
    inv = ns.fabs(ns.recip(det))
    return ns.sqrt(ex * ex + ey * ey) * inv, ep * inv


def jacobian_raw(ns, geo, ch, cols, det, redundant):
    """J entries as nested lists [row][col] (each a float or array), 3 x (3 + k) or 3 x 3."""
    k = geo.k if redundant else 0
    jac = [[None] * (3 + k) for _ in range(3)]
    inv = -ns.recip(det)
    for i in range(3):
        t = ch[i]
        ci = cols[i]
        bi = t.b * inv
        for r in range(3):
            jac[r][i] = ci[r] * bi
        if redundant:
            for j, ux, uy, _ in geo.carried[i]:
                bj = -2.0 * (t.ex * ux + t.ey * uy) * inv
                for r in range(3):
                    jac[r][3 + j] = ci[r] * bj
    return jac


def b_raw(geo, ch):
    """B = df/dtheta entries as nested lists [row][col], 3 x (3 + k) (0.0 off the chain)."""
    b = [[0.0] * (3 + geo.k) for _ in range(3)]
    for i, t in enumerate(ch):
        b[i][i] = t.b
        for j, ux, uy, _ in geo.carried[i]:
            b[i][3 + j] = -2.0 * (t.ex * ux + t.ey * uy)
    return b


def stack_matrix(entries, shape):
    """Nested lists [row][col] of scalars/arrays -> ndarray (*shape, rows, cols)."""
    rows = len(entries)
    cols = len(entries[0])
    out = np.empty(tuple(shape) + (rows, cols))
    for r in range(rows):
        for c in range(cols):
            out[..., r, c] = entries[r][c]
    return out
