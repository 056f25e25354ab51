"""
Planar 3(P)RRR parallel mechanism: geometry, kinematics, Jacobians, accuracy indices.

This is the numerical core of the package. It imports numpy, scipy and PyYAML only, never ROS.
The public API is the :class:`Mechanism` class and the types below (``__all__``); the modules
of this package are its back-ends:

* :mod:`.model` -- :class:`Mechanism`, thin methods over the back-ends;
* :mod:`.types` -- :class:`PrismaticActuator`, the result tuples, the default tolerances;
* :mod:`.inputs` -- normalization and validation of poses, delta and constructor arguments;
* :mod:`.kernels` -- the precomputed :class:`~.kernels.Geometry` and the numeric kernels,
  written once for Python floats (one pose) and numpy arrays;
* :mod:`.evaluation` -- the drivers of the kernels: inverse kinematics, Jacobians, indices;
* :mod:`.forward` -- forward kinematics (Newton, and all assembly modes by a polynomial);
* :mod:`.io` -- the mapping of ``config/mechanism.yaml``;
* :mod:`.paper` -- the geometry of the paper's Table I.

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

from .model import Mechanism
from .types import (DEFAULT_TYPE1_TOL, DEFAULT_TYPE2_TOL, Evaluation, Indices, PrismaticActuator,
                    WorkspaceMap)

__all__ = [
    'DEFAULT_TYPE1_TOL',
    'DEFAULT_TYPE2_TOL',
    'Evaluation',
    'Indices',
    'Mechanism',
    'PrismaticActuator',
    'WorkspaceMap',
]
