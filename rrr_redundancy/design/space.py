"""
The design space of the redundant actuators: rail direction, stroke, and the chains with a rail.

A :class:`Design` is one rail direction ``alpha`` (rad, from the x axis of the base frame), one
stroke interval ``[lo, hi]`` (m, delta = 0 at the nominal base joint: the placement and the
length of the rail) and the chains whose base joints ride on such a rail (1 to 3 of them, each
with the same direction and stroke). The paper's design is ``alpha = 0``, ``[-0.5, 0.5]`` m on
chain 1 (:data:`PAPER_DESIGN`).

The search encodes a design of a given chain set as ``x = (alpha, centre, length)``, with
alpha in [-90, 90) deg (a rail at alpha + 180 deg with the stroke negated is the same rail).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence, Tuple

import numpy as np

from ..mechanism import Mechanism, PrismaticActuator

__all__ = ['ALPHA_BOUNDS', 'CENTRE_BOUNDS', 'CLEARANCE', 'Design', 'LENGTH_BOUNDS',
           'PAPER_DESIGN', 'check_reach', 'inside_polygon', 'rail_clearance']

#: search bounds of the rail direction (rad)
ALPHA_BOUNDS = (-math.pi / 2, math.pi / 2)
#: search bounds of the stroke's centre (m)
CENTRE_BOUNDS = (-0.6, 0.6)
#: search bounds of the stroke's length (m)
LENGTH_BOUNDS = (0.02, 1.2)
#: the error of a design's prismatic actuators (m): the paper's 40 um
PRISMATIC_ERROR = 40e-6
#: the default clearance (m) between a rail and the region the end-effector works in
CLEARANCE = 0.05


@dataclasses.dataclass(frozen=True)
class Design:
    """
    A design of the redundant actuators; see the module docstring.

    Attributes
    ----------
    alpha : float
        Rail direction (rad) from the x axis of the base frame; delta is positive along it.
    stroke : (float, float)
        The stroke interval ``(lo, hi)`` (m), ``lo < hi``.
    chains : tuple of int
        The chains (1, 2, 3; each at most once) whose base joint rides on a rail.

    """

    alpha: float
    stroke: Tuple[float, float]
    chains: Tuple[int, ...] = (1,)

    def __post_init__(self):
        try:
            alpha = float(self.alpha)
        except (TypeError, ValueError):
            raise ValueError(f'design.alpha must be a finite number (rad), got '
                             f'{self.alpha!r}') from None
        if not math.isfinite(alpha):
            raise ValueError(f'design.alpha must be a finite number (rad), got {self.alpha!r}')
        try:
            lo, hi = (float(v) for v in self.stroke)
        except (TypeError, ValueError):
            raise ValueError(f'design.stroke must be a pair (lo, hi) in m, got '
                             f'{self.stroke!r}') from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or not hi - lo > 0.0:
            raise ValueError(f'design.stroke must be a finite interval of positive length '
                             f'(lo < hi, m), got {self.stroke!r}')
        chains = tuple(self.chains) if isinstance(self.chains, (tuple, list)) else None
        if not chains or len(set(chains)) != len(chains) or any(
                isinstance(c, bool) or c not in (1, 2, 3) for c in chains):
            raise ValueError(f'design.chains must be 1 to 3 different chains of 1, 2, 3, got '
                             f'{self.chains!r}')
        object.__setattr__(self, 'alpha', alpha)
        object.__setattr__(self, 'stroke', (lo, hi))
        object.__setattr__(self, 'chains', tuple(sorted(int(c) for c in chains)))

    @property
    def length(self) -> float:
        """Return how long the stroke is, in m."""
        return self.stroke[1] - self.stroke[0]

    @property
    def alpha_deg(self) -> float:
        """Return the rail direction (deg)."""
        return math.degrees(self.alpha)

    @property
    def initial_delta(self) -> float:
        """Delta before a run (m): 0 (the symmetric configuration) or the stroke's nearest end."""
        return min(max(0.0, self.stroke[0]), self.stroke[1])

    def mechanism(self, base: Mechanism) -> Mechanism:
        """Return ``base`` (its links, platform and encoders) with this design's actuators."""
        return base.replace(prismatic=tuple(
            PrismaticActuator(chain=c, alpha=self.alpha, stroke=self.stroke,
                              error=PRISMATIC_ERROR) for c in self.chains))

    @classmethod
    def from_vector(cls, x: Sequence[float], chains: Sequence[int]) -> 'Design':
        """Return the design of a search vector ``(alpha rad, centre m, length m)``."""
        alpha, centre, length = (float(v) for v in x)
        return cls(alpha, (centre - length / 2, centre + length / 2), tuple(chains))

    def record(self, criterion=None) -> dict:
        """Return the JSON record: ``alpha_deg``, ``stroke`` [lo, hi] (m), ``chains``, ..."""
        return {'alpha_deg': self.alpha_deg, 'stroke': list(self.stroke),
                'chains': list(self.chains), 'length_m': self.length,
                'criterion': criterion}

    def __str__(self):
        return (f'alpha {self.alpha_deg:+.1f} deg, stroke [{self.stroke[0]:+.3f}, '
                f'{self.stroke[1]:+.3f}] m on chain(s) {list(self.chains)}')


#: the paper's intuitive choice (Section IV-A): alpha = 0, [-0.5, 0.5] m on chain 1
PAPER_DESIGN = Design(0.0, (-0.5, 0.5), (1,))


def inside_polygon(points, polygon) -> np.ndarray:
    """Return whether points (n, 2) lie inside a polygon (m, 2) (even-odd rule), bool (n,)."""
    pts = np.asarray(points, dtype=float)
    poly = np.asarray(polygon, dtype=float)
    x, y = pts[:, 0][:, None], pts[:, 1][:, None]
    ax, ay = poly[:, 0][None, :], poly[:, 1][None, :]
    bx, by = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    with np.errstate(divide='ignore', invalid='ignore'):
        crosses = ((ay > y) != (by > y)) & (x < (bx - ax) * (y - ay) / (by - ay) + ax)
    return np.count_nonzero(crosses, axis=1) % 2 == 1


def check_reach(design: Design, base: Mechanism, poses) -> None:
    """
    Refuse (ValueError) a design with a rail that cannot reach the platform at any task pose.

    Chain i can close where its base joint, somewhere on the rail, lies between ``|l_i1 -
    l_i2|`` and ``l_i1 + l_i2`` from its platform point: checked on 41 points of the stroke
    against every pose of ``poses`` (n, 3).
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    s = np.linspace(design.stroke[0], design.stroke[1], 41)
    u = np.array([math.cos(design.alpha), math.sin(design.alpha)])
    c, sn = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    for chain in design.chains:
        i = chain - 1
        g = base.base_joints[i][None, :] + s[:, None] * u[None, :]          # (41, 2)
        px, py = base.platform_points[i]
        p = np.column_stack([poses[:, 0] + c * px - sn * py,
                             poses[:, 1] + sn * px + c * py])                 # (n, 2)
        d = np.linalg.norm(p[None, :, :] - g[:, None, :], axis=-1)
        l1, l2 = base.base_link_lengths[i], base.coupler_link_lengths[i]
        if not np.any((d >= abs(l1 - l2)) & (d <= l1 + l2)):
            raise ValueError(f'design ({design}): the rail of chain {chain} cannot reach the '
                             f'platform: its base joint stays {d.min():.3f} to {d.max():.3f} m '
                             f'from the platform point at every task pose, beyond the reach '
                             f'[{abs(l1 - l2):.3f}, {l1 + l2:.3f}] m of the chain')


def rail_clearance(design: Design, base: Mechanism, region) -> float:
    """
    Return the smallest distance (m) between the design's rails and a region (a polygon).

    Negative where a rail enters the region. A rail is a fixed axis on the base: on a real
    bed it must stay clear of where the platform moves, which the kinematic criteria do not
    see. Sampled on 201 points of each rail (every 6 mm at most).
    """
    poly = np.asarray(region, dtype=float)
    s = np.linspace(design.stroke[0], design.stroke[1], 201)
    u = np.array([math.cos(design.alpha), math.sin(design.alpha)])
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    worst = math.inf
    for chain in design.chains:
        pts = base.base_joints[chain - 1][None, :] + s[:, None] * u[None, :]     # (201, 2)
        t = np.clip(np.einsum('pek,ek->pe', pts[:, None, :] - a[None], ab) /
                    np.einsum('ek,ek->e', ab, ab)[None], 0.0, 1.0)
        d = np.linalg.norm(pts[:, None, :] - (a[None] + t[..., None] * ab[None]), axis=-1)
        d = d.min(axis=1)
        d = np.where(inside_polygon(pts, poly), -d, d)
        worst = min(worst, float(d.min()))
    return worst
