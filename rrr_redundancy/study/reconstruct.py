"""
Reconstruction of the paper's triangles t_I, t_II, t_III from the 3RRR column of Table II.

The paper shows its trajectories only in Fig. 3, which did not survive the text extraction. Table
II gives, per trajectory and orientation, the maximal translational (mm) and rotational (deg)
pose errors of the non-redundant 3RRR; they depend only on the geometry (Table I), the working
mode and the triangle (the time law does not enter a maximum over the path). So the three
vertices of each triangle are fitted to those cells with a global optimizer (scipy's
differential evolution, vectorized over its population), inside the reachable workspace at all
three orientations, clockwise, and, for t_II, with the 3RRR crossing a type-2 singularity at
-40 deg. The fit leaves a family of triangles (:func:`family_members`); :func:`choose` picks
one by the paper's ``single`` and ``discrete`` columns (and, for t_I, the time of its worst
error). The other three strategy columns were not used: they validate the pipeline. The
mirror image of a triangle (x -> 1.2 - x) in the other working mode gives the same cells with
the +-40 deg rows swapped, so the working mode follows from the sign of phi as printed.
"""

from __future__ import annotations

import math
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np
from scipy.optimize import differential_evolution, minimize

from .paper import PAPER_3RRR, PAPER_STRATEGIES, PAPER_TABLE, PHIS_DEG
from ..mechanism import Mechanism
from ..strategies import run, StrategyError
from ..trajectories import polygon

__all__ = ['FitResult', 'choose', 'describe', 'family', 'fit_triangle', 'max_residual',
           'strategy_agreement', 'triangle_errors', 'worst_point']

BOUNDS = [(0.0, 1.2), (-0.1, 1.0)] * 3
#: plausibility of a test trajectory ("well inside the workspace and of a plausible size"):
#: sides from 8 to 50 cm, no angle below 15 deg
MIN_SIDE, MAX_SIDE, MIN_ANGLE_DEG = 0.08, 0.5, 15.0


class FitResult(NamedTuple):
    """One fitted triangle."""

    name: str
    working_mode: str
    seed: int
    vertices: np.ndarray         #: (3, 2) m, clockwise
    objective: float             #: sum of squared relative residuals (+ penalties)
    cells: Dict[float, Tuple[float, float, bool]]   #: phi_deg -> (dxy mm, dphi deg, singular)
    residual_pct: Dict[float, Tuple[Optional[float], Optional[float]]]


def triangle_errors(mech, vertices, phis_deg=PHIS_DEG, n=60):
    """
    Return the 3RRR maxima of closed triangles, vectorized over a batch of triangles.

    Parameters
    ----------
    mech : Mechanism
        Evaluated with ``redundant=False`` at delta = 0.
    vertices : array_like, shape (..., 3, 2)
        Triangles in travel order (m).
    phis_deg : sequence of float
        Orientations (deg).
    n : int
        Samples per side, ends included.

    Returns
    -------
    dxy, dphi : ndarray, shape (..., n_phi)
        Maximal translational (mm) and rotational (deg) error along the path.
    singular : ndarray of bool, shape (..., n_phi)
        det A changes sign (or vanishes) along the path.
    reachable : ndarray of bool, shape (..., n_phi)
        Every sample is reachable.
    min_abs_det : ndarray, shape (..., n_phi)

    """
    v = np.asarray(vertices, dtype=float)
    s = np.linspace(0.0, 1.0, n)
    a = v
    b = np.roll(v, -1, axis=-2)
    pts = a[..., :, None, :] + s[:, None] * (b - a)[..., :, None, :]        # (..., 3, n, 2)
    pts = pts.reshape(v.shape[:-2] + (3 * n, 2))
    phis = np.radians(np.asarray(phis_deg, dtype=float))
    poses = np.empty(v.shape[:-2] + (len(phis), 3 * n, 3))
    poses[..., :2] = pts[..., None, :, :]
    poses[..., 2] = phis[:, None]
    delta = 0.0 if mech.n_prismatic else None
    ind = mech.indices(poses, delta, redundant=False)
    det = ind.det_a
    reach = np.all(np.isfinite(det), axis=-1)
    with np.errstate(invalid='ignore'):
        sign_change = np.any(np.sign(det[..., 1:]) != np.sign(det[..., :-1]), axis=-1)
        tiny = np.any(np.abs(det) <= mech.type2_tol, axis=-1)
        min_det = np.min(np.abs(np.where(np.isfinite(det), det, np.inf)), axis=-1)
    singular = reach & (sign_change | tiny)
    dxy = np.max(np.where(np.isfinite(ind.dxy), ind.dxy, np.inf), axis=-1) * 1e3
    dphi = np.degrees(np.max(np.where(np.isfinite(ind.dphi), ind.dphi, np.inf), axis=-1))
    return dxy, dphi, singular, reach, min_det


def _implausibility(v):
    """Return 0 for plausible triangles (S, 3, 2), else a positive distance to plausible."""
    sides = np.linalg.norm(v - np.roll(v, -1, axis=1), axis=-1)
    out = (np.maximum(MIN_SIDE - sides.min(axis=1), 0.0)
           + np.maximum(sides.max(axis=1) - MAX_SIDE, 0.0))
    a, b, c = sides[:, 0], sides[:, 1], sides[:, 2]
    with np.errstate(invalid='ignore', divide='ignore'):
        cosines = np.stack([(a * a + c * c - b * b) / (2 * a * c),
                            (a * a + b * b - c * c) / (2 * a * b),
                            (b * b + c * c - a * a) / (2 * b * c)], axis=1)
    angles = np.degrees(np.arccos(np.clip(cosines, -1.0, 1.0)))
    out += np.maximum(MIN_ANGLE_DEG - np.nan_to_num(angles.min(axis=1), nan=0.0), 0.0) / 90.0
    return out + np.where(out > 0.0, 1.0, 0.0)


def _objective(mech, name, n):
    targets = PAPER_3RRR[name]

    def fun(x):
        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        pop = x[:, None] if single else x                     # (6, S)
        v = pop.T.reshape(-1, 3, 2)
        dxy, dphi, sing, reach, min_det = triangle_errors(mech, v, PHIS_DEG, n)
        val = np.zeros(len(v))
        for p, phi in enumerate(PHIS_DEG):
            t = targets[phi]
            if t is None:
                val += np.where(sing[:, p], 0.0, 1.0 + 10.0 * min_det[:, p])
            else:
                with np.errstate(invalid='ignore', over='ignore'):
                    r = (dxy[:, p] / t[0] - 1.0) ** 2 + (dphi[:, p] / t[1] - 1.0) ** 2
                val += np.where(sing[:, p] | ~np.isfinite(r), 10.0, r)
            val += np.where(reach[:, p], 0.0, 100.0)
        # clockwise, with sides of a useful length
        e1 = v[:, 1] - v[:, 0]
        e2 = v[:, 2] - v[:, 0]
        area2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        val += np.where(area2 < 0.0, 0.0, 100.0 + area2)
        val += 100.0 * _implausibility(v)
        return float(val[0]) if single else val

    return fun


def fit_triangle(name, working_mode='left', seed=0, maxiter=300, popsize=20, n=60,
                 progress=None) -> FitResult:
    """
    Fit the three vertices of trajectory ``name`` to the 3RRR column of Table II.

    Differential evolution (seeded, deterministic), then Nelder-Mead polishing of the best
    member. ``progress`` is called with (generation, maxiter) if given.
    """
    if name not in PAPER_3RRR:
        raise ValueError(f'unknown trajectory {name!r}; known: {sorted(PAPER_3RRR)}')
    if working_mode not in ('left', 'right'):
        raise ValueError(f'working_mode must be "left" or "right", got {working_mode!r}')
    mech = Mechanism.paper(working_mode=(working_mode,) * 3)
    fun = _objective(mech, name, n)
    gen = [0]

    def callback(*_args, **_kw):
        gen[0] += 1
        if progress is not None:
            progress(gen[0], maxiter)

    res = differential_evolution(fun, BOUNDS, seed=seed, maxiter=maxiter, popsize=popsize,
                                 tol=1e-10, polish=False, vectorized=True,
                                 updating='deferred', callback=callback, init='sobol')
    pol = minimize(fun, res.x, method='Nelder-Mead',
                   options={'xatol': 1e-9, 'fatol': 1e-14, 'maxiter': 4000})
    x = pol.x if pol.fun < res.fun else res.x
    verts = np.asarray(x).reshape(3, 2)
    return _describe(mech, name, working_mode, seed, verts, float(min(pol.fun, res.fun)))


def _describe(mech, name, working_mode, seed, verts, objective, n=400) -> FitResult:
    dxy, dphi, sing, reach, _ = triangle_errors(mech, verts, PHIS_DEG, n)
    cells, resid = {}, {}
    for p, phi in enumerate(PHIS_DEG):
        cells[phi] = (float(dxy[p]), float(dphi[p]), bool(sing[p]))
        t = PAPER_3RRR[name][phi]
        if t is None or sing[p]:
            resid[phi] = (None, None)
        else:
            resid[phi] = (100.0 * (dxy[p] / t[0] - 1.0), 100.0 * (dphi[p] / t[1] - 1.0))
    return FitResult(name, working_mode, seed, verts, objective, cells, resid)


def describe(name, working_mode, vertices, seed=-1) -> FitResult:
    """Evaluate given vertices like a fit result (dense sampling), e.g. from the config."""
    mech = Mechanism.paper(working_mode=(working_mode,) * 3)
    return _describe(mech, name, working_mode, seed, np.asarray(vertices, dtype=float), math.nan)


def worst_point(mech, trajectory, dt=1e-3):
    """Return (time s, pose, nearest vertex index) of the largest 3RRR dxy on a trajectory."""
    s = trajectory.sample(dt)
    ind = mech.indices(s.pose, 0.0 if mech.n_prismatic else None, redundant=False)
    k = int(np.nanargmax(ind.dxy))
    d = np.linalg.norm(trajectory.vertices[:-1] - s.pose[k, :2], axis=1)
    return float(s.t[k]), s.pose[k], int(np.argmin(d))


def family(name, working_modes=('left', 'right'), seeds=range(4), **kw) -> List[FitResult]:
    """Fit from several seeds and both working modes; sorted by objective."""
    out = [fit_triangle(name, wm, seed, **kw) for wm in working_modes for seed in seeds]
    return sorted(out, key=lambda r: r.objective)


def strategy_agreement(name, vertices, working_mode='right', strategies=('single', 'discrete')):
    """
    Return the mean absolute difference (percentage points) to the paper's strategy columns.

    Runs the given strategies on the triangle at the three orientations and compares eta with
    Table II (for the singular t_II cell: the relative difference of the absolute values).
    Returns ``(score, cells)`` with ``cells[(phi, strategy)] = ((dxy, dphi) ours, paper)``.
    """
    mech = Mechanism.paper(working_mode=(working_mode,) * 3)
    diffs, cells = [], {}
    for phi in PHIS_DEG:
        traj = polygon(vertices, math.radians(phi), 1.5, name=name)
        base_p, etas = PAPER_TABLE[(name, phi)]
        base = run(mech, traj, 'none')
        for strat in strategies:
            paper = etas[PAPER_STRATEGIES.index(strat)]
            try:
                res = run(mech, traj, strat, baseline=(base.max_dxy_mm, base.max_dphi_deg))
            except StrategyError:
                diffs.append(100.0)
                continue
            if math.isinf(base_p[0]):
                ours = (res.max_dxy_mm, res.max_dphi_deg)
                diffs += [100 * abs(o / p - 1) for o, p in zip(ours, paper)]
            else:
                ours = (res.eta_dxy_pct, res.eta_dphi_pct)
                diffs += [abs(o - p) if o is not None else 100.0 for o, p in zip(ours, paper)]
            cells[(phi, strat)] = (ours, paper)
    return float(np.mean(diffs)), cells


def start_for_worst_time(vertices, working_mode='right', phi_deg=0.0, target_time=1.2):
    """
    Rotate the vertex order so that the worst 3RRR dxy comes closest to ``target_time``.

    The paper: the worst t_I error at phi = 0 occurs near the lower-left corner at about
    t = 1.2 s. Returns (vertices, worst time s, index of the vertex nearest the worst point).
    """
    mech = Mechanism.paper(working_mode=(working_mode,) * 3)
    best = None
    v = np.asarray(vertices, dtype=float)
    for k in range(3):
        rot = np.roll(v, -k, axis=0)
        t, _, near = worst_point(mech, polygon(rot, math.radians(phi_deg), 1.5))
        if best is None or abs(t - target_time) < abs(best[1] - target_time):
            best = (rot, t, near)
    return best


def max_residual(result: FitResult) -> float:
    """Return the largest absolute residual (%) of the finite 3RRR cells (inf if one is off)."""
    vals = []
    for phi in PHIS_DEG:
        want_singular = PAPER_3RRR[result.name][phi] is None
        if want_singular != result.cells[phi][2]:
            return math.inf
        vals += [abs(v) for v in result.residual_pct[phi] if v is not None]
    return max(vals) if vals else 0.0


def choose(results: List[FitResult], tolerance_pct=2.0):
    """
    Choose one triangle of a fitted family, as docs/study.md describes.

    Keep the fits whose every finite 3RRR cell is within ``tolerance_pct`` and whose singular
    cell is singular; among them take the best agreement with the paper's ``single`` and
    ``discrete`` columns (the other strategy columns stay out: they are the validation). For
    t_I the start vertex is then rotated so that the worst 3RRR error at phi = 0 comes
    closest to t = 1.2 s. Returns ``(result, vertices, agreement)`` or None.
    """
    ok = [r for r in results if max_residual(r) <= tolerance_pct]
    if not ok:
        return None
    scored = [(strategy_agreement(r.name, r.vertices, r.working_mode)[0], n, r)
              for n, r in enumerate(ok)]
    score, _, best = min(scored)
    verts = best.vertices
    if best.name == 't_I':
        verts = start_for_worst_time(verts, best.working_mode)[0]
    return best, verts, score


def family_members(results: List[FitResult], tolerance_pct=2.0, same_tol=2e-3):
    """
    Return the distinct fits of one trajectory within ``tolerance_pct``, best first.

    Fits whose vertices agree within ``same_tol`` (m), up to the start vertex, are one member;
    each member is a dict with ``vertices`` (3, 2) m, ``seeds`` and ``max_residual_pct``.
    """
    members: List[dict] = []
    for r in sorted((r for r in results if max_residual(r) <= tolerance_pct),
                    key=lambda r: r.objective):
        twin = next((m for m in members if _same_triangle(m['vertices'], r.vertices, same_tol)),
                    None)
        if twin is not None:
            twin['seeds'].append(r.seed)
            continue
        members.append({'vertices': np.asarray(r.vertices, dtype=float), 'seeds': [r.seed],
                        'max_residual_pct': max_residual(r)})
    return members


def _same_triangle(a, b, tol) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return any(float(np.abs(np.roll(a, k, axis=0) - b).max()) < tol for k in range(3))


def family_yaml(families: Dict[str, List[dict]], configured: Dict[str, np.ndarray],
                header: str = '') -> str:
    """
    Return ``config/trajectory_family.yaml``: per trajectory, its members (see above).

    ``configured`` holds the configured vertices of each trajectory (m); the member that is
    the same triangle (within 0.5 mm) is marked ``configured: true``.
    """
    lines = [f'# {ln}'.rstrip() for ln in header.splitlines()] + ['family:']
    for name, members in families.items():
        lines.append(f'  {name}:')
        for m in members:
            cfg = name in configured and _same_triangle(m['vertices'], configured[name], 5e-4)
            verts = [[round(float(x), 5), round(float(y), 5)] for x, y in m['vertices']]
            lines += [f"    - seeds: {sorted(m['seeds'])}",
                      f"      max_residual_pct: {m['max_residual_pct']:.2f}",
                      f"      configured: {'true' if cfg else 'false'}",
                      f'      vertices: {verts}']
    return '\n'.join(lines) + '\n'
