"""The registry of the strategies by name, and :func:`run`: plan, simulate, Table II metrics."""

from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from .base import Strategy
from .constant import (DiscreteOnDemand, DiscreteOptimization, NoRedundancy,
                       OrientationAndDelta, SingleOptimization)
from .options import StrategyOptions
from .plan import Plan
from .problem import Problem
from .simulation import metrics, simulate, Timeline
from .tracking import (ContinuousOptimal, ContinuousTracking, SemiContinuousOptimal,
                       SemiContinuousTracking)
from ..actuator import DeltaActuator
from ..trajectories import Trajectory


STRATEGIES: Dict[str, Strategy] = {s.name: s for s in (
    NoRedundancy(), SingleOptimization(), DiscreteOptimization(), DiscreteOnDemand(),
    ContinuousTracking(), SemiContinuousTracking(), ContinuousOptimal(),
    SemiContinuousOptimal(), OrientationAndDelta())}


def get_strategy(name: str) -> Strategy:
    """Return the strategy called ``name``; ValueError with the known names otherwise."""
    try:
        return STRATEGIES[name]
    except (KeyError, TypeError):
        raise ValueError(f'unknown strategy {name!r}; known: {sorted(STRATEGIES)}') from None


class RunResult(NamedTuple):
    """Metrics of a simulated run (Table II) and its timeline."""

    trajectory: str
    strategy: str
    phi_deg: Optional[float]
    max_dxy_mm: float
    max_dphi_deg: float
    eta_dxy_pct: Optional[float]   #: None where the 3RRR passes a singularity
    eta_dphi_pct: Optional[float]
    switches: int
    reconfiguration_time_s: float
    min_abs_det_a: float
    singular: bool
    deltas: Optional[List[float]]  #: delta per segment (constant-delta strategies)
    phis_deg: Optional[List[float]]
    initial_delta: float
    baseline_dxy_mm: float
    baseline_dphi_deg: float
    notes: List[str]
    timeline: Timeline
    plan: Plan

    def record(self) -> dict:
        """Return the JSON record of the study (the contract keys first)."""
        def num(v):
            return None if v is None else (v if math.isfinite(v) else math.inf)
        return {
            'trajectory': self.trajectory, 'phi_deg': self.phi_deg, 'strategy': self.strategy,
            'max_dxy_mm': num(self.max_dxy_mm), 'max_dphi_deg': num(self.max_dphi_deg),
            'eta_dxy_pct': num(self.eta_dxy_pct), 'eta_dphi_pct': num(self.eta_dphi_pct),
            'switches': self.switches, 'reconfiguration_time_s': self.reconfiguration_time_s,
            'min_abs_det_a': self.min_abs_det_a, 'singular': self.singular,
            'deltas': self.deltas, 'phis_deg': self.phis_deg,
            'initial_delta': self.initial_delta, 'notes': list(self.notes),
            'max_gamma_mm': self.max_gamma_mm,
        }

    @property
    def max_gamma_mm(self) -> float:
        """Return the largest gamma of the run (mm), the criterion itself; inf if singular."""
        if self.singular:
            return math.inf
        return float(np.max(self.timeline.gamma)) * 1e3


def _eta(value, base):
    """Return the change (%) of ``value`` against ``base``, None if ``base`` is not finite."""
    if not math.isfinite(base):
        return None
    return 100.0 * (value - base) / base


def run(mechanism, trajectory: Trajectory, strategy_name: str,
        actuator: Optional[DeltaActuator] = None, options: Optional[StrategyOptions] = None,
        baseline: Optional[Tuple[float, float]] = None, **option_overrides) -> RunResult:
    """
    Plan and simulate one strategy on one trajectory; Table II metrics and the timeline.

    Parameters
    ----------
    mechanism : Mechanism
        With one prismatic actuator.
    trajectory : Trajectory
        See :func:`rrr_redundancy.trajectories.polygon`.
    strategy_name : str
        A key of :data:`STRATEGIES`.
    actuator : DeltaActuator, optional
        The delta actuator (default: the mechanism's stroke and error, 3 m/s, 15 m/s^2).
    options : StrategyOptions, optional
        Strategy settings; ``option_overrides`` replace single fields (e.g. ``det_min=0.02``).
    baseline : (float, float), optional
        The 3RRR's (max dxy mm, max dphi deg) for eta, if already known; else computed (for
        ``discrete_orientation`` at phi = 0, as in Fig. 5).

    The maxima are taken over the whole run, reconfigurations at the vertices included and
    the initial reconfiguration excluded, as in the paper; inf where the run passes a type-2
    singularity. eta is the change in percent against the 3RRR, None where the 3RRR is
    singular. A strategy that finds no safe plan raises :class:`StrategyError`; the paper-style
    ``continuous`` and ``semi_continuous`` heuristics can return a plan that runs into a
    singularity (reported with ``singular=True`` and infinite errors, as the paper's strategy 4
    on t_II): call :func:`verify_plan` before commanding hardware.

    """
    options = options or StrategyOptions()
    if option_overrides:
        fields = {f.name for f in dataclasses.fields(StrategyOptions)}
        unknown = sorted(set(option_overrides) - fields)
        if unknown:
            raise ValueError(f'unknown strategy option(s) {unknown}; allowed: {sorted(fields)}')
        options = dataclasses.replace(options, **option_overrides)
    return run_problem(Problem(mechanism, trajectory, actuator, options), strategy_name,
                       baseline)


def run_problem(problem: Problem, strategy_name: str,
                baseline: Optional[Tuple[float, float]] = None) -> RunResult:
    """Run a strategy on a prepared :class:`Problem` (which caches work shared by strategies)."""
    strategy = get_strategy(strategy_name)
    mechanism, trajectory = problem.mech, problem.trajectory
    plan = strategy.plan(problem)
    tl = simulate(problem, plan, redundant=strategy.redundant)
    max_dxy, max_dphi, min_det, singular = metrics(tl, mechanism.type2_tol)
    phis = np.unique(trajectory.phi)
    phi_deg = round(math.degrees(float(phis[0])), 6) if len(phis) == 1 else None
    if strategy.name == 'discrete_orientation':
        phi_deg = None
    if strategy.name == 'none':
        base = (max_dxy, max_dphi)
    elif baseline is not None:
        base = baseline
    else:
        ref = trajectory if strategy.name != 'discrete_orientation' else \
            trajectory.with_phi(0.0)
        b = run_problem(Problem(mechanism, ref, problem.actuator, problem.options), 'none')
        base = (b.max_dxy_mm, b.max_dphi_deg)
    constant = all(sp.constant for sp in plan.segments)
    deltas = [sp.delta_start for sp in plan.segments] if constant else None
    phis_deg = [math.degrees(sp.phi) for sp in plan.segments] \
        if strategy.name == 'discrete_orientation' else None
    return RunResult(trajectory.name, strategy.name, phi_deg, max_dxy, max_dphi,
                     _eta(max_dxy, base[0]), _eta(max_dphi, base[1]), plan.switches,
                     plan.reconfiguration_time, min_det, singular, deltas, phis_deg,
                     plan.segments[0].delta_start, base[0], base[1], plan.notes, tl, plan)
