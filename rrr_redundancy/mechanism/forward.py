"""
Forward kinematics of the mechanism package: platform poses for given actuator positions.

Two methods, both on the precomputed :class:`~.kernels.Geometry`:

* local: Newton's method on the constraints ``f_i = |P_i - M_i|^2 - l_i2^2`` from a guess,
  vectorized (:func:`newton`) or in plain floats for one pose (:func:`newton_single`, the
  control-rate path of the mock driver);
* global (:func:`fk_all`): every assembly mode of one actuator position, from the real roots of
  the degree-6 polynomial in ``t = tan(phi/2)``, polished by Newton.
"""

from __future__ import annotations

import math

import numpy as np

from .inputs import pose_arrays, single_pose, theta_array
from .kernels import adjugate_rows


def elbows(geo, prismatic, theta, delta=None):
    """
    Elbow positions M_i for actuator positions: shape (..., 3, 2) (m).

    ``theta`` (rad) has shape (..., 3); ``delta`` (m) is validated against the strokes of
    ``prismatic`` and broadcast as in :func:`~.inputs.pose_arrays`.
    """
    theta = theta_array(theta)
    zero = np.zeros(theta.shape[:-1] + (3,))
    _, _, _, deltas = pose_arrays(zero, delta, prismatic)
    m = np.empty(np.broadcast_shapes(theta.shape[:-1], np.shape(zero[..., 0])) + (3, 2))
    for i in range(3):
        gx, gy = geo.g[i]
        for j, ux, uy, _ in geo.carried[i]:
            gx = gx + deltas[j] * ux
            gy = gy + deltas[j] * uy
        m[..., i, 0] = gx + geo.l1[i] * np.cos(theta[..., i])
        m[..., i, 1] = gy + geo.l1[i] * np.sin(theta[..., i])
    return m


def residual(geo, pose, m):
    """Return f (..., 3) (m^2) and A (..., 3, 3) of poses (..., 3) against fixed elbows m."""
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    f = np.empty(pose.shape[:-1] + (3,))
    a = np.empty(pose.shape[:-1] + (3, 3))
    for i in range(3):
        px, py = geo.p[i]
        sx = c * px - s * py
        sy = s * px + c * py
        ex = pose[..., 0] + sx - m[..., i, 0]
        ey = pose[..., 1] + sy - m[..., i, 1]
        f[..., i] = ex * ex + ey * ey - geo.l2sq[i]
        a[..., i, 0] = 2.0 * ex
        a[..., i, 1] = 2.0 * ey
        a[..., i, 2] = 2.0 * (sx * ey - sy * ex)
    return f, a


def forward_kinematics(geo, prismatic, theta, delta=None, guess=None, tol=1e-12, max_iter=30):
    """Platform pose(s) for actuator positions; see :meth:`Mechanism.forward_kinematics`."""
    if guess is None:
        return fk_all(geo, prismatic, theta, delta, tol)
    single = single_pose(guess, delta, prismatic)
    if single is not None and np.shape(theta) == (3,):
        return newton_single(geo, theta, single, tol, max_iter)
    guess = np.asarray(guess, dtype=float)
    if guess.shape[-1:] != (3,) or not np.all(np.isfinite(guess)):
        raise ValueError(f'guess must be finite with shape (..., 3), got {guess!r}')
    m = elbows(geo, prismatic, theta, delta)
    shape = np.broadcast_shapes(guess.shape[:-1], m.shape[:-2])
    x = np.array(np.broadcast_to(guess, shape + (3,)))
    m = np.broadcast_to(m, shape + (3, 2))
    return newton(geo, x, m, tol, max_iter)


def newton_single(geo, theta, single, tol, max_iter):
    """
    Float-only Newton iteration for one pose (the control-rate path of the mock driver).

    ``single`` is the guess ``(x, y, phi, deltas)`` of :func:`~.inputs.single_pose`. Returns the
    pose (3,) with phi in [-pi, pi], or NaN if Newton does not converge.
    """
    x, y, phi, deltas = single
    th = [float(v) for v in theta]
    if not all(math.isfinite(v) for v in th):
        raise ValueError(f'theta must be finite, got {list(theta)!r}')
    elb = []
    for i in range(3):
        gx, gy = geo.g[i]
        for j, ux, uy, _ in geo.carried[i]:
            gx += deltas[j] * ux
            gy += deltas[j] * uy
        elb.append((gx + geo.l1[i] * math.cos(th[i]),
                    gy + geo.l1[i] * math.sin(th[i])))
    p_, l2sq = geo.p, geo.l2sq
    for _ in range(max_iter + 1):
        c, s = math.cos(phi), math.sin(phi)
        rows = []
        f = []
        for i in range(3):
            px, py = p_[i]
            sx = c * px - s * py
            sy = s * px + c * py
            ex = x + sx - elb[i][0]
            ey = y + sy - elb[i][1]
            f.append(ex * ex + ey * ey - l2sq[i])
            rows.append((2.0 * ex, 2.0 * ey, 2.0 * (sx * ey - sy * ex)))
        if max(abs(v) for v in f) <= tol:
            return np.array([x, y, math.remainder(phi, 2.0 * math.pi)])
        cols, det = adjugate_rows(rows)
        if det == 0.0 or not math.isfinite(det):
            break
        x -= (cols[0][0] * f[0] + cols[1][0] * f[1] + cols[2][0] * f[2]) / det
        y -= (cols[0][1] * f[0] + cols[1][1] * f[1] + cols[2][1] * f[2]) / det
        phi -= (cols[0][2] * f[0] + cols[1][2] * f[1] + cols[2][2] * f[2]) / det
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(phi)):
            break
    return np.full(3, math.nan)


def newton(geo, x, m, tol, max_iter):
    """
    Vectorized Newton iteration from poses x (..., 3) against elbows m (..., 3, 2).

    Returns the poses (..., 3) with phi in [-pi, pi), NaN where ``max |f_i| <= tol`` (m^2) is
    not reached within ``max_iter`` iterations.
    """
    done = np.zeros(x.shape[:-1], dtype=bool)
    with np.errstate(all='ignore'):
        for _ in range(max_iter):
            f, a = residual(geo, x, m)
            conv = np.max(np.abs(f), axis=-1) <= tol
            done = done | conv
            if done.all():
                break
            step = np.linalg.solve(np.where(done[..., None, None], np.eye(3), a),
                                   np.where(done[..., None], 0.0, f)[..., None])[..., 0]
            x = x - np.where(np.isfinite(step), step, np.nan)
        f, _ = residual(geo, x, m)
        done = np.max(np.abs(f), axis=-1) <= tol
    x = np.where(done[..., None], x, np.nan)
    x[..., 2] = np.where(done, np.remainder(x[..., 2] + np.pi, 2.0 * np.pi) - np.pi, np.nan)
    return x


def fk_all(geo, prismatic, theta, delta, tol):
    """
    Every assembly mode of one actuator position theta (3,): shape (n, 3), n <= 6, by phi.

    Eliminating x and y between the three constraints (two of them linear in x, y after
    subtracting the first) leaves a polynomial of degree 6 in ``t = tan(phi/2)``; its real roots,
    and phi = pi (t = inf), are polished by :func:`newton` and deduplicated.
    """
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (3,):
        raise ValueError('theta must have shape (3,) for all assembly modes (give guess= '
                         f'for many), got shape {theta.shape}')
    m = elbows(geo, prismatic, theta, delta)
    mx, my = m[:, 0], m[:, 1]
    p = np.array(geo.p)
    l2sq = np.array(geo.l2sq)
    # Affine forms v0 + vc cos(phi) + vs sin(phi), as rows (v0, vc, vs).
    kk = (p ** 2).sum(1) + mx ** 2 + my ** 2 - l2sq
    alpha = p[:, 0] * mx + p[:, 1] * my     # coefficient of cos in (R p_i) . M_i
    beta = p[:, 0] * my - p[:, 1] * mx      # coefficient of sin
    lin = []
    for i in (1, 2):
        dpx, dpy = p[i] - p[0]
        ax = np.array([-(mx[i] - mx[0]), dpx, -dpy]) * 2.0
        ay = np.array([-(my[i] - my[0]), dpy, dpx]) * 2.0
        r = -np.array([kk[i] - kk[0], -2.0 * (alpha[i] - alpha[0]),
                       -2.0 * (beta[i] - beta[0])])
        lin.append((ax, ay, r))
    ux = np.array([-mx[0], p[0, 0], -p[0, 1]])
    uy = np.array([-my[0], p[0, 1], p[0, 0]])
    q = np.array([kk[0], -2.0 * alpha[0], -2.0 * beta[0]])
    P = np.polynomial.polynomial

    def tpoly(v):   # v0 W + vc (1 - t^2) + vs 2t, with W = 1 + t^2 (increasing powers)
        return np.array([v[0] + v[1], 2.0 * v[2], v[0] - v[1]])

    (a2, b2, r2), (a3, b3, r3) = [tuple(tpoly(v) for v in row) for row in lin]
    den = P.polysub(P.polymul(a2, b3), P.polymul(a3, b2))
    num_x = P.polysub(P.polymul(r2, b3), P.polymul(r3, b2))
    num_y = P.polysub(P.polymul(a2, r3), P.polymul(a3, r2))
    w = np.array([1.0, 0.0, 1.0])
    poly = P.polyadd(
        P.polyadd(P.polymul(P.polyadd(P.polymul(num_x, num_x), P.polymul(num_y, num_y)), w),
                  2.0 * P.polymul(den, P.polyadd(P.polymul(num_x, tpoly(ux)),
                                                 P.polymul(num_y, tpoly(uy))))),
        P.polymul(P.polymul(den, den), tpoly(q)))
    poly = np.trim_zeros(poly, 'b')
    scale = np.max(np.abs(poly)) if poly.size else 0.0
    cands = []
    if scale > 0.0:
        roots = P.polyroots(poly / scale)
        for t in roots:
            if abs(t.imag) <= 1e-5 * (1.0 + abs(t)):
                phi = 2.0 * math.atan(t.real)
                d = P.polyval(t.real, den)
                if d == 0.0:
                    continue
                cands.append((P.polyval(t.real, num_x) / d, P.polyval(t.real, num_y) / d,
                              phi))
    # phi = pi is t = inf, where the polynomial only loses degree: always try it too
    cands.extend(fk_at_pi(lin))
    if not cands:
        return np.zeros((0, 3))
    sols = newton(geo, np.array(cands), np.broadcast_to(m, (len(cands), 3, 2)), tol, 30)
    sols = sols[np.isfinite(sols).all(axis=1)]
    unique = []
    for s_ in sols[np.argsort(sols[:, 2])]:
        if all(np.abs(s_ - u).max() > 1e-7 for u in unique):
            unique.append(s_)
    return np.array(unique).reshape(-1, 3)


def fk_at_pi(lin):
    """Position candidate for phi = pi from the two linear equations (cos = -1, sin = 0)."""
    rows = []
    for ax, ay, r in lin:
        rows.append((ax[0] - ax[1], ay[0] - ay[1], r[0] - r[1]))
    (a2, b2, r2), (a3, b3, r3) = rows
    d = a2 * b3 - a3 * b2
    if d == 0.0:
        return []
    return [((r2 * b3 - r3 * b2) / d, (a2 * r3 - a3 * r2) / d, math.pi)]
