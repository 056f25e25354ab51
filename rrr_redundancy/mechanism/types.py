"""Value types of the mechanism package: the prismatic actuator, the result tuples, tolerances."""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple, Tuple

import numpy as np

from .inputs import finite_float

#: |det A| at or below this (SI, squared-distance convention) counts as type-2 singular.
DEFAULT_TYPE2_TOL = 1e-9
#: sin of the elbow angle at or below this counts as a type-1 singularity (stretched or folded).
DEFAULT_TYPE1_TOL = 1e-9


@dataclasses.dataclass(frozen=True)
class PrismaticActuator:
    """
    A prismatic actuator that carries the base joint of one chain along a straight rail.

    Attributes
    ----------
    chain : int
        The chain whose base joint it carries, 1, 2 or 3 (the paper's numbering).
    alpha : float
        Rail direction angle from the x axis of the base frame (rad); delta is positive along it.
    stroke : tuple of float
        Closed interval ``(min, max)`` of delta (m). ``(-inf, inf)`` lifts the stroke.
    error : float
        Actuator error (resolution) ``d delta`` (m), used in the accuracy indices.

    """

    chain: int
    alpha: float = 0.0
    stroke: Tuple[float, float] = (-0.5, 0.5)
    error: float = 40e-6

    def __post_init__(self):
        if not isinstance(self.chain, (int, np.integer)) or isinstance(self.chain, bool) \
                or self.chain not in (1, 2, 3):
            raise ValueError(f'prismatic.chain must be 1, 2 or 3, got {self.chain!r}')
        object.__setattr__(self, 'chain', int(self.chain))
        object.__setattr__(self, 'alpha', finite_float('prismatic.alpha', self.alpha))
        try:
            lo, hi = (float(v) for v in self.stroke)
        except (TypeError, ValueError):
            raise ValueError(
                f'prismatic.stroke must be a pair (min, max) in m, got {self.stroke!r}') from None
        if math.isnan(lo) or math.isnan(hi) or not lo <= hi:
            raise ValueError(f'prismatic.stroke must satisfy min <= max, got {self.stroke!r}')
        object.__setattr__(self, 'stroke', (lo, hi))
        err = finite_float('prismatic.error', self.error)
        if err < 0.0:
            raise ValueError(f'prismatic.error must be >= 0 m, got {err!r}')
        object.__setattr__(self, 'error', err)

    @property
    def direction(self) -> Tuple[float, float]:
        """Return the unit vector of the rail, ``(cos alpha, sin alpha)``."""
        return (math.cos(self.alpha), math.sin(self.alpha))


class Evaluation(NamedTuple):
    """
    Everything the core computes at a pose; see :meth:`Mechanism.evaluate`.

    Shapes for poses of shape ``(..., 3)``; a single pose gives scalars and small arrays.
    """

    theta: np.ndarray         #: (..., 3) active revolute angles (rad), NaN where unreachable
    chain_reachable: np.ndarray  #: (..., 3) bool, chain i can close
    reachable: np.ndarray     #: (...) bool, all chains close
    det_a: np.ndarray         #: (...) signed det A (SI, squared-distance convention)
    jacobian: np.ndarray      #: (..., 3, 3 + k) or (..., 3, 3) for redundant=False
    gamma: np.ndarray         #: (...) gain of the maximal homogenized pose error (m)
    dxy: np.ndarray           #: (...) maximal translational pose error (m)
    dphi: np.ndarray          #: (...) maximal rotational pose error (rad)
    type1: np.ndarray         #: (..., 3) bool, chain i stretched or folded
    type2: np.ndarray         #: (...) bool, |det A| <= type2_tol


class Indices(NamedTuple):
    """Accuracy indices of many poses; see :meth:`Mechanism.indices`."""

    gamma: np.ndarray   #: (...) gain (m), NaN where unreachable, inf where type-2 singular
    dxy: np.ndarray     #: (...) maximal translational pose error (m)
    dphi: np.ndarray    #: (...) maximal rotational pose error (rad)
    det_a: np.ndarray   #: (...) signed det A, NaN where unreachable


class WorkspaceMap(NamedTuple):
    """Indices on a grid of positions at one orientation and delta; arrays have shape (ny, nx)."""

    x: np.ndarray          #: (nx,) grid x (m)
    y: np.ndarray          #: (ny,) grid y (m)
    phi: float             #: platform orientation (rad)
    delta: np.ndarray      #: (k,) prismatic positions (m)
    reachable: np.ndarray  #: (ny, nx) bool
    det_a: np.ndarray      #: (ny, nx) signed det A, NaN where unreachable
    gamma: np.ndarray      #: (ny, nx) gain (m), NaN where unreachable, inf where singular
