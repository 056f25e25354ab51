"""
The planning problem: mechanism, trajectory, delta actuator and options, with cached work.

:class:`Problem` evaluates the criterion (the maximum of gamma over a segment's sample poses,
inf where infeasible), optimizes a segment's delta, finds the deltas reachable at a held pose
without crossing a singularity, and builds checked reconfigurations.
"""

from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

import numpy as np

from .lattice import _Lattice
from .options import StrategyError, StrategyOptions
from .plan import _common_profile, between, Reconfiguration
from ..actuator import DeltaActuator
from ..optimize import minimize_bracketed
from ..trajectories import Trajectory


class Problem:
    """A mechanism, a trajectory, the delta actuator and the options, with cached evaluations."""

    def __init__(self, mechanism, trajectory: Trajectory, actuator: Optional[DeltaActuator] = None,
                 options: Optional[StrategyOptions] = None):
        if mechanism.n_prismatic != 1:
            raise ValueError('the strategies need a mechanism with exactly one prismatic '
                             f'actuator, got {mechanism.n_prismatic}')
        self.mech = mechanism
        self.trajectory = trajectory
        self.actuator = actuator or DeltaActuator.for_mechanism(mechanism)
        self.options = options or StrategyOptions()
        self.actuator.check_position(self.options.initial_delta, 'options.initial_delta')
        start = trajectory.vertex_pose(0)
        det0 = mechanism.det_a(start, self.options.initial_delta)
        self.sign = -1.0 if (math.isfinite(det0) and det0 < 0.0) else 1.0
        self._segment_poses: Dict[Tuple[int, float], np.ndarray] = {}
        self._lattice = None

    @property
    def stroke(self) -> Tuple[float, float]:
        """Position limits of delta (m)."""
        return self.actuator.stroke

    def segment_poses(self, k: int, phi: Optional[float] = None) -> np.ndarray:
        """Return the sample poses (n, 3) of segment k, equally spaced along it."""
        seg = self.trajectory.segments[k]
        phi = seg.phi if phi is None else float(phi)
        key = (k, phi)
        if key not in self._segment_poses:
            s = np.linspace(0.0, 1.0, self.options.samples_per_segment)
            xy = seg.start + s[:, None] * (seg.end - seg.start)
            self._segment_poses[key] = np.column_stack([xy, np.full(len(s), phi)])
        return self._segment_poses[key]

    def feasible_gamma(self, poses, deltas):
        """Return gamma (m) of poses and deltas (broadcast), inf where infeasible."""
        o = self.options
        ind = self.mech.indices(poses, deltas, homogenization=o.homogenization)
        with np.errstate(invalid='ignore'):
            ok = np.isfinite(ind.gamma) & (self.sign * ind.det_a >= o.det_hard)
        return np.where(ok, ind.gamma, np.inf)

    def cost(self, poses, delta: float) -> float:
        """Return the max of gamma over poses (n, 3) at one delta; inf if any is infeasible."""
        return float(np.max(self.feasible_gamma(poses, delta)))

    def cost_many(self, poses, deltas) -> np.ndarray:
        """Return the cost (n_delta,) of poses (n, 3) for several deltas."""
        return np.max(self.feasible_gamma(poses[None], np.asarray(deltas)[:, None]), axis=1)

    def safe_interval(self, pose, delta, phi_free=False) -> Tuple[float, float]:
        """
        Return the delta interval reachable from ``delta`` at a held pose without a singularity.

        The connected set of feasible deltas containing ``delta``, on a 1 mm grid plus the
        current point. Raises StrategyError if the current delta itself is infeasible.
        """
        lo, hi = self.stroke
        grid = np.union1d(np.linspace(lo, hi, int(round((hi - lo) / 1e-3)) + 1), [delta])
        ok = np.isfinite(self.feasible_gamma(np.asarray(pose)[None], grid))
        i = int(np.searchsorted(grid, delta))
        if not ok[i]:
            raise StrategyError(f'delta = {delta:.6f} m is not feasible at the pose '
                                f'{np.round(pose, 6).tolist()}: |det A| below the hard limit '
                                f'{self.options.det_hard} or a chain cannot close')
        a = i
        while a > 0 and ok[a - 1]:
            a -= 1
        b = i
        while b < len(grid) - 1 and ok[b + 1]:
            b += 1
        return float(grid[a]), float(grid[b])

    def move_is_safe(self, xy, phi0, phi1, d0, d1) -> bool:
        """Check a held-position reconfiguration along its whole path (0.5 mm / 0.1 deg)."""
        n = int(max(abs(d1 - d0) / 5e-4, abs(phi1 - phi0) / math.radians(0.1), 1)) + 1
        s = np.linspace(0.0, 1.0, n + 1)
        poses = np.column_stack([np.full(n + 1, xy[0]), np.full(n + 1, xy[1]),
                                 between(phi0, phi1, s)])
        return bool(np.all(np.isfinite(self.feasible_gamma(poses, between(d0, d1, s)))))

    def reconfiguration(self, k, d0, d1, phi0, phi1, initial) -> Reconfiguration:
        """Return the time-optimal reconfiguration at vertex k, after checking its safety."""
        xy = tuple(float(v) for v in self.trajectory.vertices[k])
        if not self.move_is_safe(xy, phi0, phi1, d0, d1):
            raise StrategyError(f'reconfiguration at vertex {k} from delta = {d0:.4f} m to '
                                f'{d1:.4f} m would cross a type-2 singularity or leave the '
                                f'workspace at the held pose; refused')
        a = self.actuator
        o = self.options
        dur = _common_profile(d0, d1, phi0, phi1, a.v_max, a.a_max, o.phi_v_max,
                              o.phi_a_max).duration
        return Reconfiguration(k, xy, float(d0), float(d1), float(phi0), float(phi1), dur,
                               bool(initial), a.v_max, a.a_max, o.phi_v_max, o.phi_a_max)

    def optimize_segment(self, k, lo, hi, phi=None):
        """Return the optimum (DeltaOptimum) of segment k for delta in [lo, hi]."""
        poses = self.segment_poses(k, phi)
        return minimize_bracketed(lambda g: self.cost_many(poses, g),
                                  lambda d: self.cost(poses, d), lo, hi, self.options.scan,
                                  self.options.xatol)

    def lattice(self, start_segment=0):
        """Return the time/delta lattice of the continuous strategies, with gamma on it."""
        if self._lattice is None or self._lattice.start_segment != start_segment:
            self._lattice = _Lattice(self, start_segment)
        return self._lattice
