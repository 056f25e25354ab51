"""
``rrr-study sensitivity``: how Table II moves when the assumptions behind it move.

Each sweep reruns strategies on the nine (trajectory, phi) cases of Table II with one thing
changed, and gives flat JSON records (:data:`RECORD_KEYS`):

``prismatic_error``
    The extra actuator's own error ``dtheta_delta`` from 0 to 4 x 40 um: the paper explains
    its positive eta by it.
``encoder_error``
    The rotary encoders' error from 0.5 to 2 x 0.025 deg (eta against the 3RRR with the same
    encoders).
``thresholds``
    lambda_1,min (on |det A|) and lambda_2,max (on gamma) of ``discrete_on_demand``, with
    the four readings of its trigger and target scored against Table II at every pair
    (:func:`rrr_redundancy.study.readings.score_readings`; these records have its keys).
``dynamics``
    ``continuous`` and ``continuous_optimal`` with the v/a limits of the delta actuator at 1,
    3 and 10 times the paper's (3 m/s, 15 m/s^2), and unlimited: delta at the pointwise
    optimum of every sample (:func:`pointwise_optimum_run`), the lower bound of every strategy.
    The paper: "unrealistic high dynamics, e.g. unlimited dynamics, ... do not significantly
    further improve" the maximal error.
``time_law``
    The quintic time law of the segments against the cubic and the trapezoidal velocity
    profile at equal motion time (only the moving strategies can depend on it).
``family``
    Every member of each trajectory's fitted family (``config/trajectory_family.yaml``):
    Table II as each of the reconstructions that fit the 3RRR column within 2 % gives it.

The sweeps run as independent tasks on all local cores (processes); the records do not depend
on the number of workers.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import os
from typing import Dict, List, Optional, Sequence

import numpy as np

from .paper import PAPER_STRATEGIES, PHIS_DEG, TRAJECTORIES
from .readings import score_readings
from .table import finite_or_none
from ..actuator import DeltaActuator
from ..config import config_file, read_yaml
from ..mechanism import Mechanism
from ..optimize import refined_argmin
from ..strategies import metrics, Problem, run_problem, StrategyError, StrategyOptions, Timeline
from ..trajectories import load_trajectories, polygon, TIME_LAWS, Trajectory

__all__ = ['RECORD_KEYS', 'SWEEPS', 'load_family', 'pointwise_optimum_run', 'record_cases',
           'record_index', 'record_values', 'run_sensitivity', 'value_key']

SWEEPS = ('prismatic_error', 'encoder_error', 'thresholds', 'dynamics', 'time_law', 'family')
#: the keys of every record
RECORD_KEYS = ('sweep', 'parameter', 'value', 'trajectory', 'phi_deg', 'strategy',
               'max_dxy_mm', 'max_dphi_deg', 'eta_dxy_pct', 'eta_dphi_pct', 'max_gamma_mm',
               'switches', 'refused')
PRISMATIC_FACTORS = (0.0, 1.0, 2.0, 3.0, 4.0)
ENCODER_FACTORS = (0.5, 1.0, 1.5, 2.0)
DET_MINS = (0.005, 0.01, 0.02, 0.05)
GAMMA_MAXS_MM = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0)
#: (factor on v_max and a_max, lattice time step s): the step keeps the lattice fine enough
DYNAMICS = ((1.0, 0.01), (3.0, 0.005), (10.0, 0.005))
MOVING = ('continuous', 'semi_continuous', 'continuous_optimal', 'semi_continuous_optimal')
#: the paper's actuator limits (Section IV-A)
V_MAX, A_MAX = 3.0, 15.0


def _record(sweep, parameter, value, name, phi, strategy, res=None, refused=None) -> dict:
    rec = dict.fromkeys(RECORD_KEYS)
    rec.update(sweep=sweep, parameter=parameter, value=value, trajectory=name, phi_deg=phi,
               strategy=strategy, refused=refused)
    if res is not None:
        rec.update(max_dxy_mm=res['max_dxy_mm'], max_dphi_deg=res['max_dphi_deg'],
                   eta_dxy_pct=res['eta_dxy_pct'], eta_dphi_pct=res['eta_dphi_pct'],
                   max_gamma_mm=res['max_gamma_mm'], switches=res['switches'])
    return rec


def record_cases(records) -> List[tuple]:
    """Return the (trajectory, phi_deg) cases of records, in their order."""
    out: List[tuple] = []
    for r in records:
        if (r['trajectory'], r['phi_deg']) not in out:
            out.append((r['trajectory'], r['phi_deg']))
    return out


def record_index(records) -> Dict[tuple, dict]:
    """Return records by (trajectory, phi_deg, strategy, value); a list value as a tuple."""
    return {(r['trajectory'], r['phi_deg'], r['strategy'], value_key(r['value'])): r
            for r in records}


def record_values(records) -> list:
    """Return the distinct swept values of records (as :func:`value_key`), in their order."""
    out: list = []
    for r in records:
        if value_key(r['value']) not in out:
            out.append(value_key(r['value']))
    return out


def value_key(v):
    """Return a record's swept value as a dict key (a list, e.g. two thresholds, as a tuple)."""
    return tuple(v) if isinstance(v, list) else v


def _result(r) -> dict:
    return {'max_dxy_mm': r.max_dxy_mm, 'max_dphi_deg': r.max_dphi_deg,
            'eta_dxy_pct': finite_or_none(r.eta_dxy_pct),
            'eta_dphi_pct': finite_or_none(r.eta_dphi_pct),
            'max_gamma_mm': r.max_gamma_mm, 'switches': r.switches}


def _runs(problem, strategies, sweep, parameter, value, baseline=None) -> List[dict]:
    """Run strategies on one problem; the 3RRR baseline first unless given."""
    name = problem.trajectory.name
    phi = round(math.degrees(float(problem.trajectory.phi[0])), 6)
    out = []
    if baseline is None:
        base = run_problem(problem, 'none')
        baseline = (base.max_dxy_mm, base.max_dphi_deg)
        if 'none' in strategies:
            out.append(_record(sweep, parameter, value, name, phi, 'none', _result(base)))
    for s in strategies:
        if s == 'none':
            continue
        try:
            res = _result(run_problem(problem, s, baseline))
        except StrategyError as exc:
            out.append(_record(sweep, parameter, value, name, phi, s, refused=str(exc)))
            continue
        out.append(_record(sweep, parameter, value, name, phi, s, res))
    return out


def pointwise_optimum_run(problem: Problem, step: float = 1e-3) -> dict:
    """
    Metrics of delta at the pointwise optimum of every sample: unlimited actuator dynamics.

    At every ``options.dt`` sample of the motion (reconfigurations take no time), delta is
    the feasible minimizer of gamma on a ``step`` (m) grid over the stroke, refined by a
    parabola through its neighbours. No strategy within any limits does better on the
    maximum of gamma. Returns the fields of a result record (eta against the 3RRR).
    """
    o = problem.options
    samples = problem.trajectory.sample(o.dt)
    lo, hi = problem.stroke
    grid = np.linspace(lo, hi, int(round((hi - lo) / step)) + 1)
    best = np.empty(len(samples.t))
    for a in range(0, len(best), 64):
        g = problem.feasible_gamma(samples.pose[a:a + 64, None, :], grid[None, :])
        best[a:a + 64] = refined_argmin(g, grid, step)
    ind = problem.mech.indices(samples.pose, best, homogenization=o.homogenization)
    n = len(best)
    tl = Timeline(samples.t, samples.t, samples.pose, best, np.gradient(best, samples.t),
                  ind.gamma, ind.det_a, ind.dxy, ind.dphi, np.full(n, 'moving'),
                  samples.segment)
    max_dxy, max_dphi, _, singular = metrics(tl, problem.mech.type2_tol)
    base = run_problem(problem, 'none')

    def eta(v, b):
        return None if not (math.isfinite(b) and math.isfinite(v)) else 100.0 * (v - b) / b
    return {'max_dxy_mm': max_dxy, 'max_dphi_deg': max_dphi,
            'eta_dxy_pct': eta(max_dxy, base.max_dxy_mm),
            'eta_dphi_pct': eta(max_dphi, base.max_dphi_deg),
            'max_gamma_mm': math.inf if singular else float(np.max(ind.gamma)) * 1e3,
            'switches': 0}


def _scaled_errors(mech: Mechanism, prismatic: float = 1.0, encoder: float = 1.0):
    pris = tuple(dataclasses.replace(p, error=p.error * prismatic) for p in mech.prismatic)
    return mech.replace(revolute_errors=mech.revolute_errors * encoder, prismatic=pris)


def _task(sweep: str, mech: Mechanism, traj: Trajectory, value) -> List[dict]:
    """One task: one sweep value on one (trajectory, phi) case."""
    paper = ('none',) + PAPER_STRATEGIES
    if sweep == 'prismatic_error':
        problem = Problem(_scaled_errors(mech, prismatic=value), traj)
        return _runs(problem, paper, sweep, 'factor on 40 um', value)
    if sweep == 'encoder_error':
        problem = Problem(_scaled_errors(mech, encoder=value), traj)
        return _runs(problem, paper, sweep, 'factor on 0.025 deg', value)
    if sweep == 'thresholds':
        det_min, gamma_max_mm, path, names, phis = value
        recs = score_readings(mech, path, names, phis, det_min=det_min,
                              gamma_max=gamma_max_mm * 1e-3)
        for r in recs:
            r.update(sweep=sweep, gamma_max_mm=gamma_max_mm)
        return recs
    if sweep == 'dynamics':
        if value == 'unlimited':
            problem = Problem(mech, traj)
            name, phi = traj.name, round(math.degrees(float(traj.phi[0])), 6)
            return [_record(sweep, 'factor on v_max and a_max', 'unlimited', name, phi,
                            'pointwise_optimum', pointwise_optimum_run(problem))]
        factor, lattice_dt = value
        act = DeltaActuator.for_mechanism(mech, V_MAX * factor, A_MAX * factor)
        problem = Problem(mech, traj, act, StrategyOptions(lattice_dt=lattice_dt))
        return _runs(problem, ('continuous', 'continuous_optimal'), sweep,
                     'factor on v_max and a_max', factor)
    if sweep == 'time_law':
        problem = Problem(mech, traj.with_time_law(value))
        return _runs(problem, ('discrete',) + MOVING, sweep, 'time law', value)
    if sweep == 'family':
        member, vertices = value
        fam = polygon(vertices, float(traj.phi[0]), traj.duration, name=traj.name)
        return _runs(Problem(mech, fam), paper, sweep, 'family member', member)
    raise ValueError(f'sweep must be one of {SWEEPS}, got {sweep!r}')


def load_family(path) -> Dict[str, List[List[List[float]]]]:
    """Read ``config/trajectory_family.yaml``: per trajectory, its fitted triangles (m)."""
    data = read_yaml(path)
    fam = data.get('family') if isinstance(data, dict) else None
    if not isinstance(fam, dict) or not fam:
        raise ValueError(f'{path}: expected a mapping "family" of trajectory names to lists of '
                         f'triangles, got {fam!r}')
    out = {}
    for name, members in fam.items():
        if not isinstance(members, list) or not members:
            raise ValueError(f'{path}: family.{name} must be a non-empty list, got {members!r}')
        out[name] = []
        for n, m in enumerate(members):
            v = m.get('vertices') if isinstance(m, dict) else None
            if np.shape(v) != (3, 2):
                raise ValueError(f'{path}: family.{name}[{n}].vertices must be three [x, y] '
                                 f'pairs (m), got {v!r}')
            out[name].append([[float(a), float(b)] for a, b in v])
    return out


def _tasks(sweeps, mech, base, path, names, phis_deg, family):
    tasks = []
    for sweep in sweeps:
        if sweep not in SWEEPS:
            raise ValueError(f'sweeps: unknown sweep {sweep!r}; known: {list(SWEEPS)}')
        if sweep == 'thresholds':        # one task per pair: each scores all nine cases
            tasks += [(sweep, mech, None, (d, g, path, tuple(names), tuple(phis_deg)))
                      for d in DET_MINS for g in GAMMA_MAXS_MM]
            continue
        values = {'prismatic_error': PRISMATIC_FACTORS, 'encoder_error': ENCODER_FACTORS,
                  'dynamics': DYNAMICS + ('unlimited',), 'time_law': tuple(TIME_LAWS)}.get(sweep)
        for name in names:
            if sweep == 'family':
                values = [(f'{name}[{n}]', v) for n, v in enumerate(family.get(name, []))]
            for phi in phis_deg:
                traj = base[name].with_phi(math.radians(phi))
                tasks += [(sweep, mech, traj, v) for v in values]
    return tasks


def run_sensitivity(mech: Mechanism, trajectories_path, sweeps: Sequence[str] = SWEEPS,
                    names: Sequence[str] = TRAJECTORIES, phis_deg: Sequence[float] = PHIS_DEG,
                    family_path=None, workers: Optional[int] = None) -> Dict[str, List[dict]]:
    """
    Run the sweeps; return ``{sweep: [record, ...]}`` in a fixed order.

    ``workers``: processes (default: all local cores; 1 runs in this process). The records
    are the same whatever the number of workers. ``family_path``: the families of the
    ``family`` sweep (default ``config/trajectory_family.yaml``).
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ValueError(f'workers must be a positive integer, got {workers!r}')
    base = load_trajectories(trajectories_path, names=list(names))
    family = load_family(family_path or config_file('trajectory_family.yaml')) \
        if 'family' in sweeps else {}
    tasks = _tasks(sweeps, mech, base, trajectories_path, names, phis_deg, family)
    workers = workers or len(os.sched_getaffinity(0))
    if workers == 1:
        results = [_task(*t) for t in tasks]
    else:
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
            results = list(pool.map(_task, *zip(*tasks), chunksize=1))
    out: Dict[str, List[dict]] = {s: [] for s in sweeps}
    for (sweep, *_), recs in zip(tasks, results):
        out[sweep] += recs
    return out
