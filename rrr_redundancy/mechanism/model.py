"""
The public :class:`Mechanism` class: validation, construction helpers and thin methods.

The computations live in the back-end modules (:mod:`.kernels`, :mod:`.evaluation`,
:mod:`.forward`, :mod:`.io`); the model and the notation are described in
:mod:`rrr_redundancy.mechanism`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from . import evaluation, forward
from .inputs import (check_homogenization, finite_array, finite_float, geometry_arguments,
                     homogenization_chains, single_pose, type2_tolerance)
from .io import mechanism_dict, mechanism_from_yaml, parse_mechanism_dict
from .kernels import geometry
from .paper import paper_arguments
from .types import (DEFAULT_TYPE1_TOL, DEFAULT_TYPE2_TOL, Evaluation, Indices,
                    PrismaticActuator, WorkspaceMap)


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
        args = geometry_arguments(base_joints, platform_points, base_link_lengths,
                                  coupler_link_lengths, working_mode, revolute_errors)
        self.base_joints = args['base_joints']
        self.platform_points = args['platform_points']
        self.base_link_lengths = args['base_link_lengths']
        self.coupler_link_lengths = args['coupler_link_lengths']
        self.working_mode = args['working_mode']
        self.revolute_errors = args['revolute_errors']
        prismatic = tuple(prismatic)
        for p in prismatic:
            if not isinstance(p, PrismaticActuator):
                raise ValueError(f'prismatic entries must be PrismaticActuator, got {p!r}')
        chains = [p.chain for p in prismatic]
        if len(set(chains)) != len(chains):
            raise ValueError(f'prismatic: at most one actuator per chain, got chains {chains}')
        self.prismatic = prismatic
        self.homogenization_points = homogenization_chains(homogenization_points)
        self.type2_tol = type2_tolerance(type2_tol)
        self._geo = geometry(self.base_joints, self.platform_points, self.base_link_lengths,
                             self.coupler_link_lengths, self.working_mode, self.revolute_errors,
                             self.prismatic, self.homogenization_points)

    # ---------------------------------------------------------------- construction helpers

    @classmethod
    def paper(cls, working_mode=('left', 'left', 'left'), **overrides) -> 'Mechanism':
        """
        Table I of the paper: one prismatic actuator on G1, alpha = 0, stroke [-0.5, 0.5] m.

        Joint errors (0.025 deg, 0.025 deg, 0.025 deg, 40 um). ``overrides`` replace any
        constructor argument (e.g. ``prismatic=()`` for the plain 3RRR).
        """
        kwargs = paper_arguments(working_mode)
        kwargs.update(overrides)
        return cls(**kwargs)

    @classmethod
    def from_dict(cls, data) -> 'Mechanism':
        """Build from a mapping in the format of ``config/mechanism.yaml`` (SI units)."""
        return cls(**parse_mechanism_dict(data))

    @classmethod
    def from_yaml(cls, path) -> 'Mechanism':
        """Read ``config/mechanism.yaml`` (or a file in the same format)."""
        return mechanism_from_yaml(cls, path)

    def to_dict(self) -> dict:
        """Return the mapping that :meth:`from_dict` reads."""
        return mechanism_dict(self)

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

    # ---------------------------------------------------------------- kinematics and indices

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
        return evaluation.inverse_kinematics(self._geo, self.prismatic, pose, delta)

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
        check_homogenization(homogenization)
        return evaluation.evaluate(self._geo, self.prismatic, pose, delta, redundant,
                                   homogenization, type1_tol, self.type2_tol)

    def indices(self, pose, delta=None, redundant=True, homogenization='paper') -> 'Indices':
        """
        Compute gamma, the maximal errors and det A of many poses in one pass.

        Same inputs as :meth:`gain`; arrays of shape (...) even for one pose (the cheap path
        for one pose is :meth:`evaluate`). See :class:`Indices`.
        """
        check_homogenization(homogenization)
        if single_pose(pose, delta, self.prismatic) is not None:
            pose = np.asarray(pose, dtype=float)[None]
            delta = None if delta is None else np.asarray(delta, dtype=float)[None]
            many = self._indices(pose, delta, 'all', redundant, homogenization)
            return Indices(*(v[0] for v in many))
        return self._indices(pose, delta, 'all', redundant, homogenization)

    def _indices(self, pose, delta, which, redundant=True, homogenization='paper'):
        """Shared path of gain / max_pose_error / det_a / indices; see evaluation.indices."""
        return evaluation.indices(self._geo, self.prismatic, pose, delta, which, redundant,
                                  homogenization, self.type2_tol)

    def gain(self, pose, delta=None, redundant=True, homogenization='paper'):
        """
        Gain of the maximal homogenized pose error, gamma = || |J_h| dtheta ||_2 (eq. 6), m.

        ``homogenization`` is ``"paper"`` (eq. 7 as printed) or ``"rigid"`` (exact velocities
        of the two homogenization points). Shape (...) for poses (..., 3); a float for one
        pose. NaN where unreachable, inf where type-2 singular.
        """
        check_homogenization(homogenization)
        return evaluation.indices(self._geo, self.prismatic, pose, delta, 'gamma', redundant,
                                  homogenization, self.type2_tol)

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
        return evaluation.jacobians(self._geo, self.prismatic, pose, delta)

    def jacobian(self, pose, delta=None, redundant=True):
        """
        J = -A^-1 B, shape (..., 3, 3 + k) (3 x 3 for ``redundant=False``): x' = J theta'.

        NaN where unreachable, inf/NaN entries where det A = 0.
        """
        return evaluation.jacobian(self._geo, self.prismatic, pose, delta, redundant)

    def condition_number(self, pose, delta=None, redundant=True):
        """
        2-norm condition number of J (unhomogenized, mixed units), for comparison only.

        NaN where unreachable, inf where type-2 singular.
        """
        return evaluation.condition_number(self.evaluate(pose, delta, redundant=redundant))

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
        gx = finite_array('x', x, np.shape(x))
        gy = finite_array('y', y, np.shape(y))
        if gx.ndim != 1 or gy.ndim != 1:
            raise ValueError(f'x and y must be 1-D grids, got shapes {gx.shape} and {gy.shape}')
        phi = finite_float('phi', phi)
        k = self.n_prismatic
        d = np.zeros(k) if delta is None and k else np.atleast_1d(np.asarray(delta, float))
        if k and d.shape != (k,):
            raise ValueError(f'delta must be {k} value(s) for a workspace map, got {delta!r}')
        xx, yy = np.meshgrid(gx, gy)
        poses = np.stack([xx, yy, np.full_like(xx, phi)], axis=-1)
        dd = None if k == 0 else (d[0] if k == 1 else d)
        check_homogenization(homogenization)
        gamma = self.gain(poses, dd, redundant, homogenization)
        det = self.det_a(poses, dd)
        return WorkspaceMap(gx, gy, phi, d, ~np.isnan(det), det, gamma)

    # ---------------------------------------------------------------- forward kinematics

    def elbows(self, theta, delta=None):
        """Elbow positions M_i for actuator positions: shape (..., 3, 2) (m)."""
        return forward.elbows(self._geo, self.prismatic, theta, delta)

    def closure(self, pose, elbows):
        """
        Loop-closure residuals f (..., 3) (m^2) and A = df/dx (..., 3, 3) at fixed elbows.

        ``pose`` (..., 3) (x m, y m, phi rad), ``elbows`` (..., 3, 2) (m): no inverse
        kinematics, so it also measures how far a pose is from closing the loops.
        """
        return forward.residual(self._geo, np.asarray(pose, dtype=float),
                                np.asarray(elbows, dtype=float))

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
        return forward.forward_kinematics(self._geo, self.prismatic, theta, delta, guess, tol,
                                          max_iter)
