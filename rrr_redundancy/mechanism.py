"""
Planar 3(P)RRR parallel mechanism: geometry, kinematics, Jacobians, accuracy indices.

This is the numerical core of the package. It imports numpy, scipy and PyYAML only, never ROS.

Model (Kotlarski et al., ICRA 2010, Section II)
-----------------------------------------------
Chain ``i`` (1, 2, 3) runs from the base joint ``G_i`` through the elbow ``M_i`` to the platform
point ``P_i``::

    G_i = G_i,nominal + sum_j delta_j u_j           (prismatic actuators carrying G_i)
    M_i = G_i + l_i1 (cos theta_i, sin theta_i)      (active revolute angle theta_i, CCW from x)
    P_i = E + R(phi) P'_i                            (platform pose x = (x_E, y_E, phi_E))

with ``u_j = (cos alpha_j, sin alpha_j)`` the rail direction of prismatic actuator ``j``. The
constraints, with the passive angles eliminated, are ``f_i = |P_i - M_i|^2 - l_i2^2 = 0``, so::

    A = df/dx      (3 x 3),   B = df/dtheta   (3 x (3 + k)),   J = -A^-1 B,   x' = J theta'

where ``theta = (theta_1, theta_2, theta_3, delta_1, ..., delta_k)``. With ``e_i = P_i - M_i``,
``s_i = R(phi) P'_i`` and ``L_i = M_i - G_i``::

    A[i] = 2 (e_ix, e_iy, s_i x e_i)         B[i, i] = -2 L_i x e_i       B[i, 3+j] = -2 e_i . u_j

(``a x b = a_x b_y - a_y b_x``). The working mode of chain ``i`` says on which side of the directed
line ``G_i -> P_i`` the elbow lies: ``"left"`` is the counter-clockwise side.

Indices (Section III-B)
-----------------------
* maximal pose error (eq. 5): ``|J| dtheta``; its translational norm ``dxy = hypot`` of the x and y
  rows, and its rotational part ``dphi`` (rad);
* gain (eq. 6): ``gamma = || |J_h| dtheta ||_2`` (m) with the homogenized Jacobian ``J_h = H J``
  of eq. 7, either as printed (``homogenization="paper"``: velocity of the pose reference taken as
  the velocity of P_a, in a frame along P_a -> P_b, plus the normal velocity of P_b) or the exact
  rigid-body velocities of the two points (``homogenization="rigid"``); ``(a, b)`` are the
  homogenization points, (1, 2) in the paper;
* ``det A`` in the squared-distance convention above (SI units; about 0.45 at the centre of the
  paper's workspace); type-2 singular where it vanishes;
* type-1 (chain stretched or folded) flags; 2-norm condition number of ``J``.

Array conventions: poses have shape ``(..., 3)`` (m, m, rad); ``delta`` is a scalar or an array
broadcast against ``pose[..., 0]`` for one prismatic actuator, shape ``(..., k)`` for ``k`` of
them. A single pose (shape ``(3,)``) takes a cheap path in plain Python floats.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple, Sequence, Tuple

import numpy as np

__all__ = [
    'Evaluation',
    'Indices',
    'Mechanism',
    'PrismaticActuator',
    'WorkspaceMap',
]

_MODES = {'left': 1.0, 'right': -1.0}
_HOMOGENIZATIONS = ('paper', 'rigid')
#: |det A| at or below this (SI, squared-distance convention) counts as type-2 singular.
DEFAULT_TYPE2_TOL = 1e-9
#: sin of the elbow angle at or below this counts as a type-1 singularity (stretched or folded).
DEFAULT_TYPE1_TOL = 1e-9


# --------------------------------------------------------------------------------------------
# Numeric namespaces: the kernels below are written once and evaluated either on numpy arrays
# or, for a single pose, on Python floats (several times faster than numpy on 0-d arrays).
# --------------------------------------------------------------------------------------------

def _msqrt(v):
    return math.sqrt(v) if v >= 0.0 else math.nan


def _mrecip(v):
    return 1.0 / v if v != 0.0 else math.inf


class _FloatNS:
    sqrt = staticmethod(_msqrt)
    recip = staticmethod(_mrecip)
    atan2 = staticmethod(math.atan2)
    cos = staticmethod(math.cos)
    sin = staticmethod(math.sin)
    fabs = staticmethod(abs)


class _ArrayNS:
    sqrt = staticmethod(np.sqrt)
    recip = staticmethod(np.reciprocal)
    atan2 = staticmethod(np.arctan2)
    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)
    fabs = staticmethod(np.abs)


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
        object.__setattr__(self, 'alpha', _finite_float('prismatic.alpha', self.alpha))
        try:
            lo, hi = (float(v) for v in self.stroke)
        except (TypeError, ValueError):
            raise ValueError(
                f'prismatic.stroke must be a pair (min, max) in m, got {self.stroke!r}') from None
        if math.isnan(lo) or math.isnan(hi) or not lo <= hi:
            raise ValueError(f'prismatic.stroke must satisfy min <= max, got {self.stroke!r}')
        object.__setattr__(self, 'stroke', (lo, hi))
        err = _finite_float('prismatic.error', self.error)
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


def _finite_float(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a finite number, got {value!r}') from None
    if not math.isfinite(v):
        raise ValueError(f'{name} must be a finite number, got {value!r}')
    return v


def _finite_array(name, value, shape):
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be numeric with shape {shape}, got {value!r}') from None
    if arr.shape != shape:
        raise ValueError(f'{name} must have shape {shape}, got shape {arr.shape}: {value!r}')
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return arr


def _first_bad(arr, bad):
    idx = tuple(int(i) for i in np.argwhere(bad)[0])
    return idx, float(arr[idx])


class Mechanism:
    """
    A planar 3RRR with 0 to 3 prismatic actuators carrying base joints (a 3(P)RRR).

    Parameters
    ----------
    base_joints : array_like, shape (3, 2)
        Nominal base joint positions ``G_i`` (m), at delta = 0.
    platform_points : array_like, shape (3, 2)
        Platform points ``P'_i`` in the platform frame (m); the pose reference is its origin.
    base_link_lengths, coupler_link_lengths : array_like, shape (3,)
        ``l_i1`` (G_i to M_i) and ``l_i2`` (M_i to P_i), m, positive.
    working_mode : sequence of str, length 3
        ``"left"`` or ``"right"`` per chain: the side of the directed line G_i -> P_i on which
        the elbow M_i lies ("left" is counter-clockwise).
    revolute_errors : array_like, shape (3,)
        Errors (resolution) of the active revolute joints (rad), >= 0.
    prismatic : sequence of PrismaticActuator
        0 to 3 prismatic actuators, at most one per chain. Their order is the order of delta.
    homogenization_points : pair of int
        Chains ``(a, b)`` (1-based) whose platform points define eq. 7; the paper uses (1, 2).
    type2_tol : float
        ``|det A|`` at or below this is type-2 singular: the indices are infinite there.

    """

    def __init__(self, base_joints, platform_points, base_link_lengths, coupler_link_lengths,
                 working_mode=('left', 'left', 'left'), revolute_errors=(0.0, 0.0, 0.0),
                 prismatic: Sequence[PrismaticActuator] = (), homogenization_points=(1, 2),
                 type2_tol: float = DEFAULT_TYPE2_TOL):
        self.base_joints = _finite_array('base_joints', base_joints, (3, 2))
        self.platform_points = _finite_array('platform_points', platform_points, (3, 2))
        self.base_link_lengths = _finite_array('base_link_lengths', base_link_lengths, (3,))
        self.coupler_link_lengths = _finite_array(
            'coupler_link_lengths', coupler_link_lengths, (3,))
        for name, arr in (('base_link_lengths', self.base_link_lengths),
                          ('coupler_link_lengths', self.coupler_link_lengths)):
            if np.any(arr <= 0.0):
                raise ValueError(f'{name} must be positive (m), got {arr.tolist()!r}')
        if isinstance(working_mode, str) or len(working_mode) != 3:
            raise ValueError(
                f'working_mode must be three of "left"/"right", got {working_mode!r}')
        for i, m in enumerate(working_mode):
            if m not in _MODES:
                raise ValueError(
                    f'working_mode[{i}] must be "left" or "right", got {m!r}')
        self.working_mode = tuple(working_mode)
        self.revolute_errors = _finite_array('revolute_errors', revolute_errors, (3,))
        if np.any(self.revolute_errors < 0.0):
            raise ValueError(
                f'revolute_errors must be >= 0 rad, got {self.revolute_errors.tolist()!r}')
        prismatic = tuple(prismatic)
        for p in prismatic:
            if not isinstance(p, PrismaticActuator):
                raise ValueError(f'prismatic entries must be PrismaticActuator, got {p!r}')
        chains = [p.chain for p in prismatic]
        if len(set(chains)) != len(chains):
            raise ValueError(f'prismatic: at most one actuator per chain, got chains {chains}')
        self.prismatic = prismatic
        try:
            ha, hb = (int(v) for v in homogenization_points)
        except (TypeError, ValueError):
            raise ValueError('homogenization_points must be two chain numbers, got '
                             f'{homogenization_points!r}') from None
        if ha not in (1, 2, 3) or hb not in (1, 2, 3) or ha == hb:
            raise ValueError('homogenization_points must be two different chains in 1..3, got '
                             f'{homogenization_points!r}')
        self.homogenization_points = (ha, hb)
        self.type2_tol = _finite_float('type2_tol', type2_tol)
        if self.type2_tol < 0.0:
            raise ValueError(f'type2_tol must be >= 0, got {type2_tol!r}')
        self._precompute()

    # ---------------------------------------------------------------- construction helpers

    @classmethod
    def paper(cls, working_mode=('left', 'left', 'left'), **overrides) -> 'Mechanism':
        """
        Table I of the paper: one prismatic actuator on G1, alpha = 0, stroke [-0.5, 0.5] m.

        Joint errors (0.025 deg, 0.025 deg, 0.025 deg, 40 um). ``overrides`` replace any
        constructor argument (e.g. ``prismatic=()`` for the plain 3RRR).
        """
        h_base = math.sqrt(27.0) / 5.0
        h_plat = math.sqrt(0.03) / 3.0
        kwargs = {
            'base_joints': [[0.6, h_base], [0.0, 0.0], [1.2, 0.0]],
            'platform_points': [[0.0, math.sqrt(0.12) / 3.0], [-0.1, -h_plat], [0.1, -h_plat]],
            'base_link_lengths': [0.6, 0.6, 0.6],
            'coupler_link_lengths': [0.6, 0.6, 0.6],
            'working_mode': working_mode,
            'revolute_errors': [math.radians(0.025)] * 3,
            'prismatic': (PrismaticActuator(chain=1, alpha=0.0, stroke=(-0.5, 0.5),
                                            error=40e-6),),
        }
        kwargs.update(overrides)
        return cls(**kwargs)

    @classmethod
    def from_dict(cls, data) -> 'Mechanism':
        """Build from a mapping in the format of ``config/mechanism.yaml`` (SI units)."""
        return cls(**_parse_mechanism_dict(data))

    @classmethod
    def from_yaml(cls, path) -> 'Mechanism':
        """Read ``config/mechanism.yaml`` (or a file in the same format)."""
        from .config import read_yaml
        data = read_yaml(path)
        try:
            return cls.from_dict(data)
        except ValueError as exc:
            raise ValueError(f'{path}: {exc}') from None

    def to_dict(self) -> dict:
        """Return the mapping that :meth:`from_dict` reads."""
        return {
            'base_joints': self.base_joints.tolist(),
            'platform_points': self.platform_points.tolist(),
            'base_link_lengths': self.base_link_lengths.tolist(),
            'coupler_link_lengths': self.coupler_link_lengths.tolist(),
            'working_mode': list(self.working_mode),
            'revolute_errors': self.revolute_errors.tolist(),
            'prismatic': [{'chain': p.chain, 'alpha': p.alpha, 'stroke': list(p.stroke),
                           'error': p.error} for p in self.prismatic],
            'homogenization_points': list(self.homogenization_points),
            'type2_tol': self.type2_tol,
        }

    def replace(self, **changes) -> 'Mechanism':
        """Return a copy with some constructor arguments changed."""
        kwargs = {
            'base_joints': self.base_joints, 'platform_points': self.platform_points,
            'base_link_lengths': self.base_link_lengths,
            'coupler_link_lengths': self.coupler_link_lengths,
            'working_mode': self.working_mode, 'revolute_errors': self.revolute_errors,
            'prismatic': self.prismatic, 'homogenization_points': self.homogenization_points,
            'type2_tol': self.type2_tol}
        kwargs.update(changes)
        return Mechanism(**kwargs)

    def lift_stroke(self) -> 'Mechanism':
        """Return a copy whose prismatic actuators have an unbounded stroke (design studies)."""
        return self.replace(prismatic=tuple(
            dataclasses.replace(p, stroke=(-math.inf, math.inf)) for p in self.prismatic))

    def non_redundant(self) -> 'Mechanism':
        """Return the 3RRR obtained by locking every prismatic actuator at delta = 0 (no delta)."""
        return self.replace(prismatic=())

    def __repr__(self):
        pris = ', '.join(f'chain {p.chain} alpha={p.alpha:g} stroke={p.stroke}'
                         for p in self.prismatic) or 'none'
        return (f'Mechanism(working_mode={self.working_mode}, prismatic=[{pris}], '
                f'homogenization_points={self.homogenization_points})')

    @property
    def n_prismatic(self) -> int:
        """Return the number k of prismatic actuators (length of delta)."""
        return len(self.prismatic)

    @property
    def joint_errors(self) -> np.ndarray:
        """``dtheta`` of eq. 5, shape (3 + k,): revolute errors (rad), then prismatic (m)."""
        return np.concatenate([self.revolute_errors, [p.error for p in self.prismatic]])

    def _precompute(self):
        g = self.base_joints
        p = self.platform_points
        l1 = self.base_link_lengths
        l2 = self.coupler_link_lengths
        self._g = [(float(g[i, 0]), float(g[i, 1])) for i in range(3)]
        self._p = [(float(p[i, 0]), float(p[i, 1])) for i in range(3)]
        self._l1 = [float(v) for v in l1]
        self._l1sq = [float(v) ** 2 for v in l1]
        self._l2sq = [float(v) ** 2 for v in l2]
        self._lsq_diff = [float(a * a - b * b) for a, b in zip(l1, l2)]
        self._l1l2 = [float(a * b) for a, b in zip(l1, l2)]
        self._sigma = [_MODES[m] for m in self.working_mode]
        self._dtheta = [float(v) for v in self.revolute_errors]
        # prismatic actuators carried by each chain: lists of (index j, ux, uy, error)
        self._carried = [[] for _ in range(3)]
        for j, pa in enumerate(self.prismatic):
            ux, uy = pa.direction
            self._carried[pa.chain - 1].append((j, ux, uy, pa.error))
        self._strokes = [p.stroke for p in self.prismatic]
        ha, hb = (h - 1 for h in self.homogenization_points)
        self._ha, self._hb = ha, hb
        vx = p[hb, 0] - p[ha, 0]
        vy = p[hb, 1] - p[ha, 1]
        self._hom_len = float(math.hypot(vx, vy))
        self._hom_beta0 = (float(vx / self._hom_len), float(vy / self._hom_len))

    # ---------------------------------------------------------------- input handling

    def _single(self, pose, delta):
        """Return ``(x, y, phi, deltas)`` as floats if this is one pose, else None."""
        if isinstance(pose, np.ndarray):
            if pose.shape != (3,):
                return None
            pose = pose.tolist()
        elif not isinstance(pose, (tuple, list)) or len(pose) != 3 or \
                not all(isinstance(v, (float, int)) for v in pose):
            return None
        k = self.n_prismatic
        if k == 0:
            if delta is None or (isinstance(delta, (tuple, list)) and len(delta) == 0):
                deltas = []
            elif isinstance(delta, np.ndarray) and delta.size == 0:
                deltas = []
            else:
                return None
        elif k == 1 and isinstance(delta, (float, int)):
            deltas = [delta]
        elif isinstance(delta, np.ndarray) and delta.shape in ((), (k,)):
            deltas = delta.reshape(-1).tolist()
        elif isinstance(delta, (tuple, list)) and len(delta) == k and \
                all(isinstance(v, (float, int)) for v in delta):
            deltas = list(delta)
        else:
            return None
        x, y, phi = (float(v) for v in pose)
        for name, v in (('pose[0] (x)', x), ('pose[1] (y)', y), ('pose[2] (phi)', phi)):
            if not math.isfinite(v):
                raise ValueError(f'{name} must be finite, got {v!r}')
        deltas = [float(d) for d in deltas]
        for j, d in enumerate(deltas):
            lo, hi = self._strokes[j]
            if not lo <= d <= hi:
                raise ValueError(self._stroke_message(j, d))
        return x, y, phi, deltas

    def _stroke_message(self, j, d):
        pa = self.prismatic[j]
        if not math.isfinite(d):
            return f'delta[{j}] must be finite, got {d!r}'
        return (f'delta[{j}] = {d!r} m is outside the stroke [{pa.stroke[0]}, {pa.stroke[1]}] m '
                f'of the prismatic actuator on chain {pa.chain}; use Mechanism.lift_stroke() '
                f'for a design study')

    def _arrays(self, pose, delta):
        """Validate and broadcast: ``(x, y, phi, [delta_j])`` arrays of one shape S."""
        try:
            pose = np.asarray(pose, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f'pose must be numeric with shape (..., 3), got {pose!r}') from None
        if pose.ndim == 0 or pose.shape[-1] != 3:
            raise ValueError(f'pose must have shape (..., 3), got shape {pose.shape}')
        bad = ~np.isfinite(pose)
        if bad.any():
            idx, val = _first_bad(pose, bad)
            raise ValueError(f'pose must be finite, got pose{list(idx)} = {val!r}')
        shape = pose.shape[:-1]
        k = self.n_prismatic
        deltas = []
        if k == 0:
            if delta is not None and np.size(delta) != 0:
                raise ValueError(
                    f'delta must be None: this mechanism has no prismatic actuator, got {delta!r}')
        else:
            try:
                d = np.asarray(delta, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f'delta must be numeric, got {delta!r}') from None
            if k > 1:
                if d.ndim == 0 or d.shape[-1] != k:
                    raise ValueError(
                        f'delta must have shape (..., {k}) for {k} prismatic actuators, '
                        f'got shape {d.shape}')
                cols = [d[..., j] for j in range(k)]
            else:
                cols = [d]
            try:
                shape = np.broadcast_shapes(shape, *(c.shape for c in cols))
            except ValueError:
                raise ValueError(f'delta of shape {d.shape} does not broadcast against pose of '
                                 f'shape {pose.shape}') from None
            for j, c in enumerate(cols):
                lo, hi = self._strokes[j]
                bad = ~((c >= lo) & (c <= hi))
                if bad.any():
                    idx = np.argwhere(bad)[0] if c.ndim else ()
                    raise ValueError(self._stroke_message(j, float(c[tuple(idx)])))
                deltas.append(np.broadcast_to(c, shape))
        x = np.broadcast_to(pose[..., 0], shape)
        y = np.broadcast_to(pose[..., 1], shape)
        phi = np.broadcast_to(pose[..., 2], shape)
        return x, y, phi, deltas

    def _inputs(self, pose, delta):
        """Return ``(single, ns, x, y, cos phi, sin phi, deltas)`` for the kernels."""
        single = self._single(pose, delta)
        if single is not None:
            x, y, phi, deltas = single
            return True, _FloatNS, x, y, math.cos(phi), math.sin(phi), deltas
        x, y, phi, deltas = self._arrays(pose, delta)
        return False, _ArrayNS, x, y, np.cos(phi), np.sin(phi), deltas

    @staticmethod
    def _check_homogenization(homogenization):
        if homogenization not in _HOMOGENIZATIONS:
            raise ValueError(f'homogenization must be one of {_HOMOGENIZATIONS}, '
                             f'got {homogenization!r}')

    # ---------------------------------------------------------------- kernels

    def _chains(self, ns, x, y, c, s, deltas):
        """
        Per-chain terms of the inverse kinematics and the Jacobians.

        Returns a list of three tuples ``(sx, sy, ex, ey, lx, ly, b, k2r2)``: rotated platform
        vector s_i, e_i = P_i - M_i, L_i = M_i - G_i, B_ii and |L_i x e_i| (NaN if unreachable).
        """
        out = []
        for i in range(3):
            px, py = self._p[i]
            gx, gy = self._g[i]
            sx = c * px - s * py
            sy = s * px + c * py
            dx = x + sx - gx
            dy = y + sy - gy
            for j, ux, uy, _ in self._carried[i]:
                dx = dx - deltas[j] * ux
                dy = dy - deltas[j] * uy
            r2 = dx * dx + dy * dy
            inv = ns.recip(r2 + r2)
            k1 = (self._lsq_diff[i] + r2) * inv
            k2 = ns.sqrt(self._l1sq[i] * (inv + inv) - k1 * k1)
            sk2 = k2 if self._sigma[i] > 0 else -k2
            lx = k1 * dx - sk2 * dy
            ly = k1 * dy + sk2 * dx
            ex = dx - lx
            ey = dy - ly
            k2r2 = k2 * r2
            out.append((sx, sy, ex, ey, lx, ly, 2.0 * (sk2 * r2), k2r2))
        return out

    @staticmethod
    def _adjugate(ch):
        """Columns C_i of adj(A) (A^-1 = [C_0 C_1 C_2] / det) and det A, from chain terms."""
        rows = [(2.0 * t[2], 2.0 * t[3], 2.0 * (t[0] * t[3] - t[1] * t[2])) for t in ch]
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

    def _weights(self, ns, ch, redundant):
        """
        Per-chain column weights ``|B_ii| dtheta_i + sum_j |B_i,3+j| ddelta_j``.

        Every prismatic column of J is proportional to the theta column of its chain (both are
        ``-C_i B_i. / det``), so ``|J| dtheta = sum_i |C_i| w_i / |det A|``.
        """
        w = []
        for i in range(3):
            t = ch[i]
            wi = ns.fabs(t[6]) * self._dtheta[i]
            if redundant:
                for _, ux, uy, err in self._carried[i]:
                    wi = wi + ns.fabs(2.0 * (t[2] * ux + t[3] * uy)) * err
            w.append(wi)
        return w

    def _hom_matrix(self, c, s, ch, homogenization):
        """Entries (cb, sb, h13, h23, h33) of the eq. 7 matrix H (J_h = H J)."""
        bx, by = self._hom_beta0
        cb = c * bx - s * by
        sb = s * bx + c * by
        if homogenization == 'paper':
            return cb, sb, 0.0, 0.0, self._hom_len
        sx, sy = ch[self._ha][0], ch[self._ha][1]
        h13 = sb * sx - cb * sy              # e1 . perp(s_a)
        h23 = sb * sy + cb * sx              # e2 . perp(s_a)
        return cb, sb, h13, h23, h23 + self._hom_len

    def _gamma_raw(self, ns, ch, cols, det, c, s, w, homogenization):
        cb, sb, h13, h23, h33 = self._hom_matrix(c, s, ch, homogenization)
        g0 = g1 = g2 = 0.0
        for i in range(3):
            cx, cy, cp = cols[i]
            q = cb * cy - sb * cx
            g0 = g0 + ns.fabs(cb * cx + sb * cy + h13 * cp) * w[i]
            g1 = g1 + ns.fabs(q + h23 * cp) * w[i]
            g2 = g2 + ns.fabs(q + h33 * cp) * w[i]
        return ns.sqrt(g0 * g0 + g1 * g1 + g2 * g2) * ns.fabs(ns.recip(det))

    @staticmethod
    def _pose_error_raw(ns, cols, det, w):
        ex = ey = ep = 0.0
        for i in range(3):
            cx, cy, cp = cols[i]
            ex = ex + ns.fabs(cx) * w[i]
            ey = ey + ns.fabs(cy) * w[i]
            ep = ep + ns.fabs(cp) * w[i]
        inv = ns.fabs(ns.recip(det))
        return ns.sqrt(ex * ex + ey * ey) * inv, ep * inv

    def _jacobian_raw(self, ns, ch, cols, det, redundant):
        """J entries as nested lists [row][col] (each a float or array)."""
        k = self.n_prismatic if redundant else 0
        jac = [[None] * (3 + k) for _ in range(3)]
        inv = -ns.recip(det)
        for i in range(3):
            t = ch[i]
            ci = cols[i]
            bi = t[6] * inv
            for r in range(3):
                jac[r][i] = ci[r] * bi
            if redundant:
                for j, ux, uy, _ in self._carried[i]:
                    bj = -2.0 * (t[2] * ux + t[3] * uy) * inv
                    for r in range(3):
                        jac[r][3 + j] = ci[r] * bj
        return jac

    # ---------------------------------------------------------------- public API

    def inverse_kinematics(self, pose, delta=None):
        """
        Active revolute angles for platform poses.

        Parameters
        ----------
        pose : array_like, shape (..., 3)
            Platform poses (x m, y m, phi rad).
        delta : float or array_like
            Prismatic positions (m): broadcast against ``pose[..., 0]`` for one actuator,
            shape ``(..., k)`` for k; ``None`` for a mechanism without prismatic actuator.

        Returns
        -------
        theta : ndarray, shape (..., 3)
            theta_i (rad, CCW from the x axis, in (-pi, pi]) in the mechanism's working mode;
            NaN for a chain that cannot close.
        reachable : ndarray of bool, shape (..., 3)
            Whether each chain can close.

        """
        single, ns, x, y, c, s, deltas = self._inputs(pose, delta)
        with np.errstate(all='ignore'):
            ch = self._chains(ns, x, y, c, s, deltas)
            theta = [ns.atan2(t[5], t[4]) for t in ch]
        theta = np.array(theta) if single else np.stack(theta, axis=-1)
        return theta, ~np.isnan(theta)

    def evaluate(self, pose, delta=None, redundant=True, homogenization='paper',
                 type1_tol=DEFAULT_TYPE1_TOL) -> Evaluation:
        """
        Inverse kinematics, Jacobian and all accuracy indices in one pass.

        Same inputs as :meth:`inverse_kinematics`. ``redundant=False`` evaluates the 3RRR with
        delta locked (its error does not count; J is 3 x 3). See :class:`Evaluation`: for one
        pose its scalar fields are Python floats and bools. Unreachable poses give NaN
        indices and Jacobian; type-2 singular ones (``|det A| <= type2_tol``) infinite gamma
        and maximal errors.
        """
        self._check_homogenization(homogenization)
        single = self._single(pose, delta)
        if single is not None:
            return self._evaluate_single(single, redundant, homogenization, type1_tol)
        x, y, phi, deltas = self._arrays(pose, delta)
        with np.errstate(all='ignore'):
            c, s = np.cos(phi), np.sin(phi)
            ch = self._chains(_ArrayNS, x, y, c, s, deltas)
            cols, det = self._adjugate(ch)
            w = self._weights(_ArrayNS, ch, redundant)
            gamma = self._gamma_raw(_ArrayNS, ch, cols, det, c, s, w, homogenization)
            dxy, dphi = self._pose_error_raw(_ArrayNS, cols, det, w)
            jac = _stack_matrix(self._jacobian_raw(_ArrayNS, ch, cols, det, redundant),
                                np.shape(x))
            theta = np.stack([np.arctan2(t[5], t[4]) for t in ch], axis=-1)
            type1 = np.stack([t[7] <= type1_tol * self._l1l2[i] for i, t in enumerate(ch)],
                             axis=-1)
            chain_ok = ~np.isnan(theta)
            ok = chain_ok.all(axis=-1)
            type2 = ok & (np.abs(det) <= self.type2_tol)
        det = np.where(ok, det, np.nan)
        jac = np.where(ok[..., None, None], jac, np.nan)
        gamma, dxy, dphi = (np.where(type2, np.inf, np.where(ok, v, np.nan))
                            for v in (gamma, dxy, dphi))
        return Evaluation(theta, chain_ok, ok, det, jac, gamma, dxy, dphi, type1, type2)

    def _evaluate_single(self, single, redundant, homogenization, type1_tol):
        x, y, phi, deltas = single
        ns = _FloatNS
        c, s = math.cos(phi), math.sin(phi)
        ch = self._chains(ns, x, y, c, s, deltas)
        theta = [math.atan2(t[5], t[4]) for t in ch]
        chain_ok = [not math.isnan(v) for v in theta]
        type1 = [t[7] <= type1_tol * self._l1l2[i] for i, t in enumerate(ch)]
        ok = all(chain_ok)
        if not ok:
            k = self.n_prismatic if redundant else 0
            nan = math.nan
            return Evaluation(np.array(theta), np.array(chain_ok), False, nan,
                              np.full((3, 3 + k), nan), nan, nan, nan, np.array(type1), False)
        cols, det = self._adjugate(ch)
        jac = np.array(self._jacobian_raw(ns, ch, cols, det, redundant))
        if abs(det) <= self.type2_tol:
            inf = math.inf
            return Evaluation(np.array(theta), np.array(chain_ok), True, det, jac, inf, inf, inf,
                              np.array(type1), True)
        w = self._weights(ns, ch, redundant)
        gamma = self._gamma_raw(ns, ch, cols, det, c, s, w, homogenization)
        dxy, dphi = self._pose_error_raw(ns, cols, det, w)
        return Evaluation(np.array(theta), np.array(chain_ok), True, det, jac, gamma, dxy, dphi,
                          np.array(type1), False)

    def _indices_single(self, single, which, redundant, homogenization):
        x, y, phi, deltas = single
        c, s = math.cos(phi), math.sin(phi)
        ch = self._chains(_FloatNS, x, y, c, s, deltas)
        if math.isnan(ch[0][6]) or math.isnan(ch[1][6]) or math.isnan(ch[2][6]):
            return (math.nan, math.nan) if which == 'error' else math.nan
        cols, det = self._adjugate(ch)
        if which == 'det':
            return det
        if abs(det) <= self.type2_tol:
            return (math.inf, math.inf) if which == 'error' else math.inf
        w = self._weights(_FloatNS, ch, redundant)
        if which == 'gamma':
            return self._gamma_raw(_FloatNS, ch, cols, det, c, s, w, homogenization)
        return self._pose_error_raw(_FloatNS, cols, det, w)

    #: poses per block in the vectorized indices: keeps the temporaries in the CPU cache
    _CHUNK = 8192

    def _indices(self, pose, delta, which, redundant=True, homogenization='paper'):
        """Cheap shared path of gain / max_pose_error / det_a (chunked over flat poses)."""
        single = self._single(pose, delta)
        if single is not None:
            return self._indices_single(single, which, redundant, homogenization)
        x, y, phi, deltas = self._arrays(pose, delta)
        shape = np.shape(x)
        x, y, phi = (np.ravel(v) for v in (x, y, phi))
        deltas = [np.ravel(d) for d in deltas]
        n = x.size
        nout = {'error': 2, 'all': 4}.get(which, 1)
        outs = [np.empty(n) for _ in range(nout)]
        with np.errstate(all='ignore'):
            for a in range(0, n, self._CHUNK):
                sl = slice(a, a + self._CHUNK)
                c, s = np.cos(phi[sl]), np.sin(phi[sl])
                ch = self._chains(_ArrayNS, x[sl], y[sl], c, s, [d[sl] for d in deltas])
                cols, det = self._adjugate(ch)
                ok = ~(np.isnan(ch[0][6]) | np.isnan(ch[1][6]) | np.isnan(ch[2][6]))
                if which == 'det':
                    outs[0][sl] = np.where(ok, det, np.nan)
                    continue
                w = self._weights(_ArrayNS, ch, redundant)
                vals = ()
                if which in ('gamma', 'all'):
                    vals = (self._gamma_raw(_ArrayNS, ch, cols, det, c, s, w, homogenization),)
                if which in ('error', 'all'):
                    vals = vals + self._pose_error_raw(_ArrayNS, cols, det, w)
                sing = ok & (np.abs(det) <= self.type2_tol)
                for out, v in zip(outs, vals):
                    out[sl] = np.where(sing, np.inf, np.where(ok, v, np.nan))
                if which == 'all':
                    outs[3][sl] = np.where(ok, det, np.nan)
        outs = [o.reshape(shape) for o in outs]
        if which == 'all':
            return Indices(*outs)
        return outs[0] if nout == 1 else tuple(outs)

    def indices(self, pose, delta=None, redundant=True, homogenization='paper') -> 'Indices':
        """
        Compute gamma, the maximal errors and det A of many poses in one pass.

        Same inputs as :meth:`gain`; arrays of shape (...) even for one pose (the cheap path
        for one pose is :meth:`evaluate`). See :class:`Indices`.
        """
        self._check_homogenization(homogenization)
        if self._single(pose, delta) is not None:
            pose = np.asarray(pose, dtype=float)[None]
            delta = None if delta is None else np.asarray(delta, dtype=float)[None]
            many = self._indices(pose, delta, 'all', redundant, homogenization)
            return Indices(*(v[0] for v in many))
        return self._indices(pose, delta, 'all', redundant, homogenization)

    def gain(self, pose, delta=None, redundant=True, homogenization='paper'):
        """
        Gain of the maximal homogenized pose error, gamma = || |J_h| dtheta ||_2 (eq. 6), m.

        ``homogenization`` is ``"paper"`` (eq. 7 as printed) or ``"rigid"`` (exact velocities
        of the two homogenization points). Shape (...) for poses (..., 3); a float for one
        pose. NaN where unreachable, inf where type-2 singular.
        """
        self._check_homogenization(homogenization)
        return self._indices(pose, delta, 'gamma', redundant, homogenization)

    def max_pose_error(self, pose, delta=None, redundant=True):
        """
        Maximal pose error |J| dtheta (eq. 5) as ``(dxy, dphi)``.

        ``dxy`` (m) is the norm of its x and y components, ``dphi`` (rad) its rotational one.
        Each of shape (...) for poses (..., 3), floats for one pose.
        """
        return self._indices(pose, delta, 'error', redundant)

    def det_a(self, pose, delta=None):
        """
        Signed det A of the constraints f_i = |P_i - M_i|^2 - l_i2^2 (SI units).

        ``abs()`` of it is the paper's index |det A| (about 0.45 at the centre of the paper's
        workspace at phi = 0, 0 on the type-2 singularity loci). NaN where unreachable.
        """
        return self._indices(pose, delta, 'det')

    def jacobians(self, pose, delta=None):
        """
        Return the constraint Jacobians ``(A, B)``: shapes (..., 3, 3) and (..., 3, 3 + k).

        A = df/dx with x = (x, y, phi); B = df/dtheta with theta = (theta_1..3, delta_1..k).
        NaN where a chain cannot close.
        """
        single, ns, x, y, c, s, deltas = self._inputs(pose, delta)
        k = self.n_prismatic
        with np.errstate(all='ignore'):
            ch = self._chains(ns, x, y, c, s, deltas)
            a = [[2.0 * t[2], 2.0 * t[3], 2.0 * (t[0] * t[3] - t[1] * t[2])] for t in ch]
            b = [[0.0] * (3 + k) for _ in range(3)]
            for i, t in enumerate(ch):
                b[i][i] = t[6]
                for j, ux, uy, _ in self._carried[i]:
                    b[i][3 + j] = -2.0 * (t[2] * ux + t[3] * uy)
        if single:
            return np.array(a), np.array(b)
        shape = np.shape(x)
        return _stack_matrix(a, shape), _stack_matrix(b, shape)

    def jacobian(self, pose, delta=None, redundant=True):
        """
        J = -A^-1 B, shape (..., 3, 3 + k) (3 x 3 for ``redundant=False``): x' = J theta'.

        NaN where unreachable, inf/NaN entries where det A = 0.
        """
        single, ns, x, y, c, s, deltas = self._inputs(pose, delta)
        with np.errstate(all='ignore'):
            ch = self._chains(ns, x, y, c, s, deltas)
            cols, det = self._adjugate(ch)
            jac = self._jacobian_raw(ns, ch, cols, det, redundant)
        if single:
            return np.array(jac)
        return _stack_matrix(jac, np.shape(x))

    def condition_number(self, pose, delta=None, redundant=True):
        """
        2-norm condition number of J (unhomogenized, mixed units), for comparison only.

        NaN where unreachable, inf where type-2 singular.
        """
        ev = self.evaluate(pose, delta, redundant=redundant)
        jac = np.asarray(ev.jacobian)
        ok = np.asarray(ev.reachable) & ~np.asarray(ev.type2)
        out = np.full(ok.shape, np.nan)
        out[np.asarray(ev.type2)] = np.inf
        if ok.any():
            sv = np.linalg.svd(jac[ok], compute_uv=False)
            with np.errstate(divide='ignore'):
                out[ok] = sv[..., 0] / sv[..., -1]
        return float(out) if out.ndim == 0 else out

    def singularities(self, pose, delta=None, type1_tol=DEFAULT_TYPE1_TOL):
        """
        Singularity flags ``(type1, type2)``: shapes (..., 3) and (...), bool.

        type1: chain i is stretched or folded (sin of its elbow angle <= ``type1_tol``);
        type2: ``|det A| <= type2_tol`` (the platform gains a DOF). Unreachable poses are
        flagged neither way (see ``inverse_kinematics``).
        """
        ev = self.evaluate(pose, delta, type1_tol=type1_tol)
        return ev.type1, ev.type2

    def workspace_map(self, x, y, phi=0.0, delta=None, redundant=True,
                      homogenization='paper') -> WorkspaceMap:
        """
        Reachability, det A and gamma on the grid ``x`` (nx,) by ``y`` (ny,) at one phi/delta.

        Arrays of the result have shape (ny, nx) (``meshgrid`` indexing ``xy``).
        """
        gx = _finite_array('x', x, np.shape(x))
        gy = _finite_array('y', y, np.shape(y))
        if gx.ndim != 1 or gy.ndim != 1:
            raise ValueError(f'x and y must be 1-D grids, got shapes {gx.shape} and {gy.shape}')
        phi = _finite_float('phi', phi)
        k = self.n_prismatic
        d = np.zeros(k) if delta is None and k else np.atleast_1d(np.asarray(delta, float))
        if k and d.shape != (k,):
            raise ValueError(f'delta must be {k} value(s) for a workspace map, got {delta!r}')
        xx, yy = np.meshgrid(gx, gy)
        poses = np.stack([xx, yy, np.full_like(xx, phi)], axis=-1)
        dd = None if k == 0 else (d[0] if k == 1 else d)
        self._check_homogenization(homogenization)
        gamma = self.gain(poses, dd, redundant, homogenization)
        det = self.det_a(poses, dd)
        return WorkspaceMap(gx, gy, phi, d, ~np.isnan(det), det, gamma)

    # ---------------------------------------------------------------- forward kinematics

    def elbows(self, theta, delta=None):
        """Elbow positions M_i for actuator positions: shape (..., 3, 2) (m)."""
        theta = np.asarray(theta, dtype=float)
        if theta.shape[-1:] != (3,):
            raise ValueError(f'theta must have shape (..., 3), got shape {theta.shape}')
        bad = ~np.isfinite(theta)
        if bad.any():
            idx, val = _first_bad(theta, bad)
            raise ValueError(f'theta must be finite, got theta{list(idx)} = {val!r}')
        zero = np.zeros(theta.shape[:-1] + (3,))
        _, _, _, deltas = self._arrays(zero, delta)
        m = np.empty(np.broadcast_shapes(theta.shape[:-1], np.shape(zero[..., 0])) + (3, 2))
        for i in range(3):
            gx, gy = self._g[i]
            for j, ux, uy, _ in self._carried[i]:
                gx = gx + deltas[j] * ux
                gy = gy + deltas[j] * uy
            m[..., i, 0] = gx + self._l1[i] * np.cos(theta[..., i])
            m[..., i, 1] = gy + self._l1[i] * np.sin(theta[..., i])
        return m

    def _residual(self, pose, m):
        """Return f (..., 3) and A (..., 3, 3) of poses against fixed elbows m (..., 3, 2)."""
        c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
        f = np.empty(pose.shape[:-1] + (3,))
        a = np.empty(pose.shape[:-1] + (3, 3))
        for i in range(3):
            px, py = self._p[i]
            sx = c * px - s * py
            sy = s * px + c * py
            ex = pose[..., 0] + sx - m[..., i, 0]
            ey = pose[..., 1] + sy - m[..., i, 1]
            f[..., i] = ex * ex + ey * ey - self._l2sq[i]
            a[..., i, 0] = 2.0 * ex
            a[..., i, 1] = 2.0 * ey
            a[..., i, 2] = 2.0 * (sx * ey - sy * ex)
        return f, a

    def forward_kinematics(self, theta, delta=None, guess=None, tol=1e-12, max_iter=30):
        """
        Platform pose(s) for actuator positions.

        Parameters
        ----------
        theta : array_like, shape (3,) or (..., 3) with ``guess``
            Active revolute angles (rad).
        delta : float or array_like
            Prismatic positions (m), as in :meth:`inverse_kinematics`.
        guess : array_like, shape (..., 3), optional
            Without it: every assembly mode of one actuator position, shape (n, 3), n <= 6,
            sorted by phi (from the real roots of the degree-6 polynomial in tan(phi/2),
            polished by Newton). With it: the local solution nearest ``guess`` (Newton from
            ``guess``, the fast path for following a motion); shape of ``guess``; NaN where
            Newton does not converge within ``max_iter`` (e.g. at a type-2 singularity).
        tol : float
            Convergence threshold on ``max |f_i|`` (m^2).
        max_iter : int
            Newton iterations at most.

        """
        if guess is None:
            return self._fk_all(theta, delta, tol)
        single = self._single(guess, delta)
        if single is not None and np.shape(theta) == (3,):
            return self._newton_single(theta, single, tol, max_iter)
        guess = np.asarray(guess, dtype=float)
        if guess.shape[-1:] != (3,) or not np.all(np.isfinite(guess)):
            raise ValueError(f'guess must be finite with shape (..., 3), got {guess!r}')
        m = self.elbows(theta, delta)
        shape = np.broadcast_shapes(guess.shape[:-1], m.shape[:-2])
        x = np.array(np.broadcast_to(guess, shape + (3,)))
        m = np.broadcast_to(m, shape + (3, 2))
        return self._newton(x, m, tol, max_iter)

    def _newton_single(self, theta, single, tol, max_iter):
        """Float-only Newton iteration for one pose (the control-rate path of the mock driver)."""
        x, y, phi, deltas = single
        th = [float(v) for v in theta]
        if not all(math.isfinite(v) for v in th):
            raise ValueError(f'theta must be finite, got {list(theta)!r}')
        elbows = []
        for i in range(3):
            gx, gy = self._g[i]
            for j, ux, uy, _ in self._carried[i]:
                gx += deltas[j] * ux
                gy += deltas[j] * uy
            elbows.append((gx + self._l1[i] * math.cos(th[i]),
                           gy + self._l1[i] * math.sin(th[i])))
        for _ in range(max_iter + 1):
            c, s = math.cos(phi), math.sin(phi)
            rows = []
            f = []
            for i in range(3):
                px, py = self._p[i]
                sx = c * px - s * py
                sy = s * px + c * py
                ex = x + sx - elbows[i][0]
                ey = y + sy - elbows[i][1]
                f.append(ex * ex + ey * ey - self._l2sq[i])
                rows.append((sx, sy, ex, ey))
            if max(abs(v) for v in f) <= tol:
                return np.array([x, y, math.remainder(phi, 2.0 * math.pi)])
            cols, det = self._adjugate(rows)
            if det == 0.0 or not math.isfinite(det):
                break
            x -= (cols[0][0] * f[0] + cols[1][0] * f[1] + cols[2][0] * f[2]) / det
            y -= (cols[0][1] * f[0] + cols[1][1] * f[1] + cols[2][1] * f[2]) / det
            phi -= (cols[0][2] * f[0] + cols[1][2] * f[1] + cols[2][2] * f[2]) / det
            if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(phi)):
                break
        return np.full(3, math.nan)

    def _newton(self, x, m, tol, max_iter):
        done = np.zeros(x.shape[:-1], dtype=bool)
        with np.errstate(all='ignore'):
            for _ in range(max_iter):
                f, a = self._residual(x, m)
                conv = np.max(np.abs(f), axis=-1) <= tol
                done = done | conv
                if done.all():
                    break
                step = np.linalg.solve(np.where(done[..., None, None], np.eye(3), a),
                                       np.where(done[..., None], 0.0, f)[..., None])[..., 0]
                x = x - np.where(np.isfinite(step), step, np.nan)
            f, _ = self._residual(x, m)
            done = np.max(np.abs(f), axis=-1) <= tol
        x = np.where(done[..., None], x, np.nan)
        x[..., 2] = np.where(done, np.remainder(x[..., 2] + np.pi, 2.0 * np.pi) - np.pi, np.nan)
        return x

    def _fk_all(self, theta, delta, tol):
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (3,):
            raise ValueError('theta must have shape (3,) for all assembly modes (give guess= '
                             f'for many), got shape {theta.shape}')
        m = self.elbows(theta, delta)
        mx, my = m[:, 0], m[:, 1]
        p = self.platform_points
        l2sq = np.array(self._l2sq)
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
        cands.extend(self._fk_at_pi(lin))
        if not cands:
            return np.zeros((0, 3))
        sols = self._newton(np.array(cands), np.broadcast_to(m, (len(cands), 3, 2)), tol, 30)
        sols = sols[np.isfinite(sols).all(axis=1)]
        unique = []
        for s_ in sols[np.argsort(sols[:, 2])]:
            if all(np.abs(s_ - u).max() > 1e-7 for u in unique):
                unique.append(s_)
        return np.array(unique).reshape(-1, 3)

    @staticmethod
    def _fk_at_pi(lin):
        """Position candidate for phi = pi from the two linear equations (cos = -1, sin = 0)."""
        rows = []
        for ax, ay, r in lin:
            rows.append((ax[0] - ax[1], ay[0] - ay[1], r[0] - r[1]))
        (a2, b2, r2), (a3, b3, r3) = rows
        d = a2 * b3 - a3 * b2
        if d == 0.0:
            return []
        return [((r2 * b3 - r3 * b2) / d, (a2 * r3 - a3 * r2) / d, math.pi)]


def _stack_matrix(entries, shape):
    """Nested lists [row][col] of scalars/arrays -> ndarray (*shape, rows, cols)."""
    rows = len(entries)
    cols = len(entries[0])
    out = np.empty(tuple(shape) + (rows, cols))
    for r in range(rows):
        for c in range(cols):
            out[..., r, c] = entries[r][c]
    return out


_MECH_KEYS = {
    'base_joints', 'platform_points', 'base_link_lengths', 'coupler_link_lengths',
    'working_mode', 'revolute_errors', 'prismatic', 'homogenization_points', 'type2_tol',
}
_PRISMATIC_KEYS = {'chain', 'alpha', 'stroke', 'error'}


def _parse_mechanism_dict(data) -> dict:
    from .config import check_keys

    if isinstance(data, dict) and set(data) == {'mechanism'}:
        data = data['mechanism']
    required = _MECH_KEYS - {'homogenization_points', 'type2_tol', 'prismatic',
                             'revolute_errors', 'working_mode'}
    check_keys('mechanism', data, _MECH_KEYS, required)
    kwargs = dict(data)
    pris = kwargs.pop('prismatic', None) or []
    if not isinstance(pris, list):
        raise ValueError(f'prismatic must be a list of actuators, got {pris!r}')
    actuators = []
    for n, entry in enumerate(pris):
        check_keys(f'prismatic[{n}]', entry, _PRISMATIC_KEYS, ('chain',))
        try:
            actuators.append(PrismaticActuator(**entry))
        except ValueError as exc:
            raise ValueError(f'prismatic[{n}]: {exc}') from None
    kwargs['prismatic'] = tuple(actuators)
    for key in ('base_joints', 'platform_points', 'base_link_lengths', 'coupler_link_lengths',
                'revolute_errors'):
        if key in kwargs and not isinstance(kwargs[key], (list, tuple)):
            raise ValueError(f'{key} must be a list, got {kwargs[key]!r}')
    return kwargs
