"""Settings shared by the strategies and the error by which a strategy refuses a plan."""

from __future__ import annotations

import dataclasses
import math
from typing import Tuple

from ..config import interval


#: the values of :attr:`StrategyOptions.on_demand_trigger` and ``on_demand_target``
ON_DEMAND_TRIGGERS = ('segment', 'vertex')
ON_DEMAND_TARGETS = ('segment', 'rest')


class StrategyError(ValueError):
    """A strategy cannot produce a safe plan (reported, never commanded)."""


@dataclasses.dataclass(frozen=True)
class StrategyOptions:
    """
    Settings shared by the strategies (SI units).

    Attributes
    ----------
    det_min, gamma_max : float
        Thresholds of ``discrete_on_demand`` (lambda_1,min on |det A|, lambda_2,max on gamma,
        0.01 and 0.75 mm in the paper).
    det_hard : float
        Hard limit on ``sign * det A`` for anything a strategy plans (segments and moves).
    samples_per_segment : int
        Poses per segment, equally spaced along it, over which the maximum of gamma is taken.
    scan : int
        Coarse-scan points before the Brent search.
    xatol : float
        Tolerance (m) of the Brent search on delta (10 um: a quarter of the actuator error).
    switch_tol : float
        A new delta closer than this (m) to the current one is no switch.
    initial_delta : float
        Delta before the plan starts (m); the symmetric configuration by default.
    dt : float
        Time step (s) of the simulated timeline.
    lattice_dt : float
        Time step (s) of the continuous strategies; segment durations must be multiples of it.
    phi_bounds : (float, float)
        Orientation range (rad) of ``discrete_orientation``.
    phi_v_max, phi_a_max : float
        Rotation limits of the end-effector (rad/s, rad/s^2) for the orientation changes of
        ``discrete_orientation`` at held positions (assumed: the paper gives none).
    homogenization : str
        ``"paper"`` or ``"rigid"``, see :meth:`Mechanism.gain`.
    on_demand_trigger : str
        Where ``discrete_on_demand`` checks its thresholds at the current delta before the
        upcoming segment (Section III-A.3 leaves it open): ``"segment"`` over all the sample
        poses of the segment, ``"vertex"`` at its start pose (the vertex, position held) only.
        Whatever the trigger, a delta that leaves the upcoming segment infeasible (a chain
        cannot close or ``sign * det A < det_hard``) is never held.
    on_demand_target : str
        Where ``discrete_on_demand`` reconfigures to when the trigger fires: ``"segment"`` the
        optimum of the upcoming segment (as ``discrete``), ``"rest"`` one delta optimal over
        the rest of the trajectory from this vertex on (as ``single`` from there). Both within
        the deltas reachable at the held vertex without crossing a singularity.

    """

    det_min: float = 0.01
    gamma_max: float = 0.75e-3
    det_hard: float = 0.005
    samples_per_segment: int = 101
    scan: int = 41
    xatol: float = 1e-5
    switch_tol: float = 1e-4
    initial_delta: float = 0.0
    dt: float = 1e-3
    lattice_dt: float = 0.01
    phi_bounds: Tuple[float, float] = (-math.radians(60.0), math.radians(60.0))
    phi_v_max: float = 3.0
    phi_a_max: float = 15.0
    homogenization: str = 'paper'
    on_demand_trigger: str = 'segment'
    on_demand_target: str = 'segment'

    def __post_init__(self):
        def number(v):
            return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        for name in ('det_min', 'gamma_max', 'det_hard', 'switch_tol', 'dt', 'lattice_dt',
                     'phi_v_max', 'phi_a_max', 'xatol'):
            v = getattr(self, name)
            if not (number(v) and v >= 0.0):
                raise ValueError(f'options.{name} must be a finite number >= 0, got {v!r}')
        if not number(self.initial_delta):
            raise ValueError(f'options.initial_delta must be a finite number (m), got '
                             f'{self.initial_delta!r}')
        interval('options.phi_bounds', self.phi_bounds, 'rad')
        for name in ('dt', 'lattice_dt', 'phi_v_max', 'phi_a_max', 'xatol'):
            if not getattr(self, name) > 0.0:
                raise ValueError(f'options.{name} must be positive, got {getattr(self, name)!r}')
        for name, low in (('samples_per_segment', 2), ('scan', 3)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < low:
                raise ValueError(f'options.{name} must be an integer >= {low}, got {v!r}')
        if self.homogenization not in ('paper', 'rigid'):
            raise ValueError(f'options.homogenization must be "paper" or "rigid", got '
                             f'{self.homogenization!r}')
        for name, allowed in (('on_demand_trigger', ON_DEMAND_TRIGGERS),
                              ('on_demand_target', ON_DEMAND_TARGETS)):
            v = getattr(self, name)
            if not isinstance(v, str) or v not in allowed:
                raise ValueError(f'options.{name} must be one of {list(allowed)}, got {v!r}')
