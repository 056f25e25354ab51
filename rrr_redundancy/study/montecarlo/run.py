"""One run checked, and the grid of (trajectory, phi, strategy) on all local cores."""

from __future__ import annotations

import concurrent.futures
import math
import os
import time
from typing import Optional

import numpy as np

from .exact import (_band, _delta_arg, _deltas, _distributions, _joint_errors, _nanmax,
                    _positive_int, check_poses, corner_errors, PoseErrors, uniform_errors)
from .poses import _timeline, probe_line, subsample_indices
from .settings import (_FAR, _MODE_CHANGED, _NO_SOLUTION, _NON_CONVERGED, _OK, BAND, CHUNK,
                       DEFAULT_STRATEGIES, DET_TARGET, DISTRIBUTIONS, FK_TOL, PROBE_TARGETS)
from ..paper import PHIS_DEG, TRAJECTORIES
from ...mechanism import Mechanism
from ...strategies import get_strategy, Problem, run_problem, StrategyError
from ...trajectories import load_trajectories


# ------------------------------------------------------------------------- one run

def _where(poses, deltas, det, t, i):
    """Location record of entry i: pose (m, deg), delta (m), |det A|, t (s)."""
    if i is None:
        return None
    d = deltas[i]
    return {'x_m': float(poses[i, 0]), 'y_m': float(poses[i, 1]),
            'phi_deg': math.degrees(float(poses[i, 2])),
            'delta_m': [float(v) for v in d] if len(d) != 1 else float(d[0]),
            'abs_det_a': float(abs(det[i])), 't_s': None if t is None else float(t[i])}


def _ratio(num, den):
    with np.errstate(invalid='ignore', divide='ignore'):
        return float(num / den) if math.isfinite(den) and den > 0.0 else math.nan


def _summary(st: PoseErrors, poses, deltas, t, uniform):
    """
    Ratios of one distribution over a set of poses (dict; errors in mm and deg).

    Only the complete poses (every sample valid, finite bound) enter the ratios; the bound
    maxima ``bound_max_*`` are over all poses, as in the study.
    """
    finite = np.isfinite(st.bound_dxy) & np.isfinite(st.bound_dphi)
    complete = finite & np.all(st.status == _OK, axis=1)
    with np.errstate(invalid='ignore', divide='ignore'):
        pr_xy = np.where(complete, st.exact_dxy / st.bound_dxy, np.nan)
        pr_phi = np.where(complete, st.exact_dphi / st.bound_dphi, np.nan)
        pr_lin = np.where(complete, st.exact_dxy / st.linear_dxy, np.nan)
        so_xy = np.where(complete, st.second_xy / st.bound_dxy, np.nan)
        so_phi = np.where(complete, st.second_phi / st.bound_dphi, np.nan)

    def arg(v):
        return None if np.all(np.isnan(v)) else int(np.nanargmax(v))

    def vmax(v, mask):
        return float(np.max(np.where(mask, v, -np.inf), initial=-np.inf))
    bmax_xy, bmax_phi = vmax(st.bound_dxy, complete), vmax(st.bound_dphi, complete)
    emax_xy, emax_phi = vmax(st.exact_dxy, complete), vmax(st.exact_dphi, complete)
    mx_xy, mx_phi, mx_lin = (float(_nanmax(v)) for v in (pr_xy, pr_phi, pr_lin))
    out = {
        'bound_max_dxy_mm': vmax(st.bound_dxy, np.isfinite(st.det_a)) * 1e3,
        'bound_max_dphi_deg': math.degrees(vmax(st.bound_dphi, np.isfinite(st.det_a))),
        'complete_poses': int(complete.sum()), 'incomplete_poses': int((~complete).sum()),
        'exact_max_dxy_mm': emax_xy * 1e3, 'exact_max_dphi_deg': math.degrees(emax_phi),
        'run_ratio_dxy': _ratio(emax_xy, bmax_xy), 'run_ratio_dphi': _ratio(emax_phi, bmax_phi),
        'max_pointwise_ratio_dxy': mx_xy, 'max_pointwise_ratio_dphi': mx_phi,
        'min_pointwise_ratio_dxy': float(-_nanmax(-pr_xy)),
        'min_pointwise_ratio_dphi': float(-_nanmax(-pr_phi)),
        'max_ratio_dxy_linear': mx_lin,
        'excess_dxy_pct': 100.0 * (mx_xy - 1.0), 'excess_dphi_pct': 100.0 * (mx_phi - 1.0),
        'excess_dxy_linear_pct': 100.0 * (mx_lin - 1.0),
        'second_order_dxy_pct': 100.0 * float(_nanmax(so_xy)),
        'second_order_dphi_pct': 100.0 * float(_nanmax(so_phi)),
        'where_dxy': _where(poses, deltas, st.det_a, t, arg(pr_xy)),
        'where_dphi': _where(poses, deltas, st.det_a, t, arg(pr_phi)),
        'where_dxy_linear': _where(poses, deltas, st.det_a, t, arg(pr_lin)),
    }
    if uniform:
        sel = complete[:, None] & (st.status == _OK)
        rx = st.sample_ratio_dxy[sel]
        rp = st.sample_ratio_dphi[sel]
        out.update({
            'p99_ratio_dxy': float(np.percentile(rx, 99)) if rx.size else math.nan,
            'p99_ratio_dphi': float(np.percentile(rp, 99)) if rp.size else math.nan,
            'max_sample_ratio_dxy': float(np.max(rx)) if rx.size else math.nan,
            'max_sample_ratio_dphi': float(np.max(rp)) if rp.size else math.nan})
    return out


def _failures(stats, det):
    """
    Failure counts over the distributions' :class:`PoseErrors` (dict).

    ``no_solution``: no solution in the nominal assembly mode within the limits (checked with
    every assembly mode); ``non_converged``, ``mode_changed``, ``far``: Newton failures left
    unchecked (beyond ``verify``); ``rescued``: Newton failures the polynomial solved (valid);
    ``poses_affected`` and the largest nominal |det A| among them.
    """
    counts = {'no_solution': 0, 'non_converged': 0, 'mode_changed': 0, 'far': 0,
              'rescued': 0, 'poses_affected': 0, 'max_abs_det_a_affected': None}
    affected = np.zeros(len(det), dtype=bool)
    for pe in stats:
        st = pe.status
        counts['no_solution'] += int(np.sum(st == _NO_SOLUTION))
        counts['non_converged'] += int(np.sum(st == _NON_CONVERGED))
        counts['mode_changed'] += int(np.sum(st == _MODE_CHANGED))
        counts['far'] += int(np.sum(st == _FAR))
        counts['rescued'] += int(pe.rescued)
        affected |= np.any(st != _OK, axis=1)
    counts['poses_affected'] = int(affected.sum())
    if affected.any():
        counts['max_abs_det_a_affected'] = float(np.nanmax(np.abs(det[affected])))
    return counts


def _check_set(mech, poses, deltas, redundant, dists, per_pose, rng, t, tol, chunk):
    """Check a set of poses with each distribution: (summaries, failures, stats)."""
    derr = _joint_errors(mech, redundant)
    out, stats = {}, {}
    for dist in dists:
        if dist == 'corners':
            errors = corner_errors(derr)
        else:
            errors = uniform_errors(rng, derr, len(poses), per_pose)
        st = check_poses(mech, poses, _delta_arg(deltas), errors, redundant, tol=tol,
                         chunk=chunk)
        stats[dist] = st
        out[dist] = _summary(st, poses, deltas, t, dist == 'uniform')
    det = next(iter(stats.values())).det_a
    return out, _failures(list(stats.values()), det), stats


def _band_summary(stats, det, band, poses, deltas, t, source):
    """
    Ratios at the poses with |det A| in the band (corner samples, else uniform).

    ``max_ratio_*`` over the complete band poses (None if none is complete); ``*_at_0p01``
    at the band pose nearest |det A| = 0.01 over its valid samples, with
    ``failed_fraction_at_0p01`` the fraction of its samples without a valid solution (per
    distribution).
    """
    lo, hi = band
    a = np.abs(det)
    inb = (a >= lo) & (a <= hi)
    rec = {'band': [lo, hi], 'source': source if inb.any() else None,
           'n_poses': int(inb.sum())}
    if not inb.any():
        return rec
    dist = 'corners' if 'corners' in stats else 'uniform'
    st = stats[dist]
    complete = inb & np.all(st.status == _OK, axis=1)
    with np.errstate(invalid='ignore', divide='ignore'):
        rxy = st.exact_dxy / st.bound_dxy
        rphi = st.exact_dphi / st.bound_dphi
        rlin = st.exact_dxy / st.linear_dxy
    near = int(np.argmin(np.where(inb, np.abs(a - DET_TARGET), np.inf)))
    imax = np.where(complete, rphi, np.nan)
    ixy = np.where(complete, rxy, np.nan)
    rec.update({
        'distribution': dist, 'n_complete': int(complete.sum()),
        'max_ratio_dxy': float(_nanmax(np.where(complete, rxy, np.nan))),
        'max_ratio_dphi': float(_nanmax(imax)),
        'max_ratio_dxy_linear': float(_nanmax(np.where(complete, rlin, np.nan))),
        'ratio_dxy_at_0p01': float(rxy[near]), 'ratio_dphi_at_0p01': float(rphi[near]),
        'ratio_dxy_linear_at_0p01': float(rlin[near]),
        'failed_fraction_at_0p01': {k: float(np.mean(v.status[near] != _OK))
                                    for k, v in stats.items()},
        'bound_dxy_mm_at_0p01': float(st.bound_dxy[near]) * 1e3,
        'bound_dphi_deg_at_0p01': math.degrees(float(st.bound_dphi[near])),
        'where_0p01': _where(poses, deltas, det, t, near),
        'where_max_dxy': _where(poses, deltas, det, t,
                                None if np.all(np.isnan(ixy)) else int(np.nanargmax(ixy))),
        'where_max_dphi': _where(poses, deltas, det, t,
                                 None if np.all(np.isnan(imax)) else int(np.nanargmax(imax)))})
    if 'uniform' in stats:
        su = stats['uniform']
        rows = inb & np.all(su.status == _OK, axis=1)       # complete band poses
        rx, rp = su.sample_ratio_dxy[rows], su.sample_ratio_dphi[rows]
        rec['p99_ratio_dxy'] = float(np.nanpercentile(rx, 99)) if rx.size else math.nan
        rec['p99_ratio_dphi'] = float(np.nanpercentile(rp, 99)) if rp.size else math.nan
    return rec


def check_run(mech: Mechanism, run, samples=100000, poses=200, rng=None,
              distributions=DISTRIBUTIONS, redundant=None, band=BAND,
              probe_targets=PROBE_TARGETS, tol=FK_TOL, chunk=CHUNK) -> dict:
    """
    Monte Carlo check of one run: the exact errors against the first-order bound.

    Parameters
    ----------
    mech : Mechanism
        The mechanism the run was planned on.
    run : RunResult or Timeline
        A run of :func:`rrr_redundancy.strategies.run` (or its ``timeline``: ``pose`` (n, 3),
        ``delta`` (n,), ``dxy``, ``dphi``, ``det_a``, ``t``).
    samples : int
        Uniform samples per run (at least), spread evenly over the checked poses.
    poses : int
        Checked poses at most (>= 4), see :func:`subsample_indices`.
    rng : numpy.random.Generator or int, optional
        The random stream of the uniform samples (an int seeds one; default seed 0).
    distributions : sequence of str
        Among ``'corners'`` and ``'uniform'``.
    redundant : bool, optional
        Whether delta's error counts; by default from the strategy of a RunResult (False for
        ``none``), True for a bare Timeline.
    band : (float, float)
        The |det A| band of "near |det A| = 0.01".
    probe_targets : sequence of float
        |det A| of the synthetic probe poses (for a run with no pose in the band).
    tol, chunk
        See :func:`exact_pose_errors`.

    Returns
    -------
    dict
        JSON-able: ``n_poses``, ``samples``, ``samples_per_pose``, ``corners_per_pose``,
        per distribution the ratios of :func:`_summary` (see the module docstring),
        ``band`` (near |det A| = 0.01, with its ``source``), ``probe`` (or None) and
        ``failures`` (counts). Errors in mm and deg.

    """
    samples = _positive_int('samples', samples)
    poses_n = _positive_int('poses', poses, 4)
    dists = _distributions(distributions)
    band = _band(band)
    if rng is None or isinstance(rng, (int, np.integer)):
        rng = np.random.default_rng(0 if rng is None else int(rng))
    tl, red = _timeline(run)
    redundant = (True if red is None else red) if redundant is None else bool(redundant)
    idx = subsample_indices(tl, poses_n)
    p = np.asarray(tl.pose, dtype=float)[idx]
    d = _deltas(mech, np.asarray(tl.delta, dtype=float)[idx], len(idx))
    t = np.asarray(tl.t, dtype=float)[idx] if getattr(tl, 't', None) is not None else None
    per_pose = int(math.ceil(samples / len(idx)))
    summ, fails, stats = _check_set(mech, p, d, redundant, dists, per_pose, rng, t, tol, chunk)
    det = next(iter(stats.values())).det_a
    m = len(_joint_errors(mech, redundant))
    rec = {'n_poses': int(len(idx)),
           'samples': per_pose * len(idx) if 'uniform' in dists else 0,
           'samples_per_pose': per_pose if 'uniform' in dists else 0,
           'corners_per_pose': 2 ** m if 'corners' in dists else 0,
           'redundant': redundant, 'distributions': list(dists)}
    rec.update(summ)
    rec['failures'] = fails
    rec['band'] = _band_summary(stats, det, band, p, d, t, 'run')
    rec['probe'] = None
    full_det = np.abs(np.asarray(tl.det_a, dtype=float))
    in_run = np.any((full_det >= band[0]) & (full_det <= band[1]))
    if rec['band']['source'] is None and not in_run:
        i0 = int(np.nanargmin(full_det))
        d0 = _deltas(mech, np.asarray(tl.delta, dtype=float)[i0:i0 + 1], 1)
        line = probe_line(mech, np.asarray(tl.pose, dtype=float)[i0], _delta_arg(d0)[0]
                          if mech.n_prismatic else None, probe_targets)
        if line is not None:
            pp, _, info = line
            dp = np.repeat(d0, len(pp), axis=0)
            psumm, pfails, pstats = _check_set(mech, pp, dp, redundant, dists, per_pose, rng,
                                               None, tol, chunk)
            pdet = next(iter(pstats.values())).det_a
            rec['band'] = _band_summary(pstats, pdet, band, pp, dp, None, 'probe')
            rec['band']['probe_line'] = info
            st = pstats['corners' if 'corners' in pstats else 'uniform']
            with np.errstate(invalid='ignore', divide='ignore'):
                rec['probe'] = {
                    'line': info, 'failures': pfails,
                    'abs_det_a': [float(v) for v in np.abs(pdet)],
                    'ratio_dxy': [float(v) for v in st.exact_dxy / st.bound_dxy],
                    'ratio_dphi': [float(v) for v in st.exact_dphi / st.bound_dphi],
                    'ratio_dxy_linear': [float(v) for v in st.exact_dxy / st.linear_dxy],
                    'bound_dxy_mm': [float(v) * 1e3 for v in st.bound_dxy],
                    'bound_dphi_deg': [math.degrees(float(v)) for v in st.bound_dphi],
                    'failed_fraction': {k: [float(v) for v in np.mean(x.status != _OK, 1)]
                                        for k, x in pstats.items()}}
    return rec


# ------------------------------------------------------------------------- the grid

def _task(args):
    """Worker: every strategy on one (trajectory, phi); returns the records in order."""
    (mech_dict, tpath, name, phi, strategies, samples, poses, seed_seq, dists, band,
     tol) = args
    mech = Mechanism.from_dict(mech_dict)
    traj = load_trajectories(tpath, names=[name])[name].with_phi(math.radians(phi))
    problem = Problem(mech, traj)
    out = []
    for strat, ss in zip(strategies, seed_seq.spawn(len(strategies))):
        t0 = time.perf_counter()
        head = {'trajectory': name, 'phi_deg': float(phi), 'strategy': strat}
        try:
            res = run_problem(problem, strat)
        except StrategyError as exc:
            out.append({**head, 'refused': str(exc)})
            continue
        rec = check_run(mech, res, samples, poses, np.random.default_rng(ss), dists,
                        band=band, tol=tol)
        out.append({**head, 'singular': bool(res.singular),
                    'study_max_dxy_mm': float(res.max_dxy_mm),
                    'study_max_dphi_deg': float(res.max_dphi_deg),
                    'min_abs_det_a': float(res.min_abs_det_a), **rec,
                    'seconds': time.perf_counter() - t0})
    return out


def _cpu_count():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:          # not on Linux
        return os.cpu_count() or 1


def run_montecarlo(mech: Mechanism, trajectories_path, names=TRAJECTORIES, phis_deg=PHIS_DEG,
                   strategies=DEFAULT_STRATEGIES, samples=100000, seed=0, poses=200,
                   workers: Optional[int] = None, distributions=DISTRIBUTIONS, band=BAND,
                   tol=FK_TOL, progress=None):
    """
    Monte Carlo check of the first-order bound over a grid of runs.

    Every strategy in ``strategies`` is planned (strategy defaults) and simulated on every
    trajectory ``names`` of ``trajectories_path`` at every orientation ``phis_deg`` (deg), and
    checked by :func:`check_run` (``samples`` uniform samples and the corners at up to
    ``poses`` poses per run). One task per (trajectory, phi), run on ``workers`` processes
    (default: every local core; 1 runs in this process); task ``i`` (grid order) draws from
    ``np.random.SeedSequence(seed).spawn(n)[i]``, each strategy from a child of it, so the
    records do not depend on ``workers``. ``progress``, if given, is called with a short text
    after each task.

    Returns the records (list of JSON-able dicts, grid order): ``trajectory``, ``phi_deg``,
    ``strategy``, ``singular`` (the first-order run meets a type-2 singularity),
    ``study_max_dxy_mm`` / ``study_max_dphi_deg`` (the study's values), the fields of
    :func:`check_run`, ``seconds``; ``refused`` (text) for a strategy that found no plan.
    """
    samples = _positive_int('samples', samples)
    poses = _positive_int('poses', poses, 4)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f'seed must be an integer >= 0, got {seed!r}')
    if workers is not None:
        workers = _positive_int('workers', workers)
    dists = _distributions(distributions)
    band = _band(band)
    if isinstance(strategies, str):
        strategies = (strategies,)
    strategies = tuple(strategies)
    if not strategies:
        raise ValueError('strategies must name at least one strategy, got none')
    for s in strategies:
        try:
            get_strategy(s)
        except ValueError as exc:
            raise ValueError(f'strategies: {exc}') from None
    names = (names,) if isinstance(names, str) else tuple(names)
    phis = []
    for p in ((phis_deg,) if isinstance(phis_deg, (int, float)) else phis_deg):
        try:
            phis.append(float(p))
        except (TypeError, ValueError):
            raise ValueError(f'phis_deg must be finite numbers (deg), got {p!r}') from None
        if not math.isfinite(phis[-1]):
            raise ValueError(f'phis_deg must be finite numbers (deg), got {p!r}')
    if not names:
        raise ValueError('names must name at least one trajectory, got none')
    try:
        known = load_trajectories(trajectories_path, names=list(names))
    except ValueError as exc:
        raise ValueError(f'names: {exc}') from None
    missing = [n for n in names if n not in known]
    if missing:
        raise ValueError(f'names: no trajectory {missing} in {trajectories_path}; known: '
                         f'{sorted(load_trajectories(trajectories_path))}')
    grid = [(n, p) for n in names for p in phis]
    seqs = np.random.SeedSequence(int(seed)).spawn(len(grid))
    mdict = mech.to_dict()
    tasks = [(mdict, str(trajectories_path), n, p, strategies, samples, poses, ss, dists,
              band, tol) for (n, p), ss in zip(grid, seqs)]
    workers = min(workers or _cpu_count(), len(tasks)) or 1
    records = []
    if workers == 1:
        for task in tasks:
            records.extend(_task(task))
            if progress:
                progress(f'{task[2]} {task[3]:+.0f} deg')
        return records
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
        for task, recs in zip(tasks, pool.map(_task, tasks)):
            records.extend(recs)
            if progress:
                progress(f'{task[2]} {task[3]:+.0f} deg')
    return records
