"""
Input normalization and validation of the mechanism package (numpy only).

Functions here take what they check against (the prismatic actuators, whose strokes bound
delta) rather than a :class:`~rrr_redundancy.mechanism.Mechanism`. Two paths:

* :func:`single_pose` recognises one pose given as Python numbers or a ``(3,)`` array and returns
  plain floats (the cheap path of the kernels);
* :func:`pose_arrays` validates and broadcasts poses ``(..., 3)`` and delta to arrays of one
  shape ``S``.

Both raise :class:`ValueError` with the messages the tests and the nodes rely on.
"""

from __future__ import annotations

import math

import numpy as np

#: Working mode of a chain -> sign of the elbow offset (``"left"`` is counter-clockwise).
MODES = {'left': 1.0, 'right': -1.0}
#: Accepted values of the ``homogenization`` argument (eq. 7 as printed, or exact velocities).
HOMOGENIZATIONS = ('paper', 'rigid')


def finite_float(name, value):
    """Return ``value`` as a finite float, or raise ValueError naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a finite number, got {value!r}') from None
    if not math.isfinite(v):
        raise ValueError(f'{name} must be a finite number, got {value!r}')
    return v


def finite_array(name, value, shape):
    """Return ``value`` as a finite float ndarray of exactly ``shape``, or raise ValueError."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be numeric with shape {shape}, got {value!r}') from None
    if arr.shape != shape:
        raise ValueError(f'{name} must have shape {shape}, got shape {arr.shape}: {value!r}')
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return arr


def first_bad(arr, bad):
    """Return ``(index, value)`` of the first True entry of the mask ``bad`` in ``arr``."""
    idx = tuple(int(i) for i in np.argwhere(bad)[0])
    return idx, float(arr[idx])


def check_homogenization(homogenization):
    """Raise ValueError unless ``homogenization`` is one of :data:`HOMOGENIZATIONS`."""
    if homogenization not in HOMOGENIZATIONS:
        raise ValueError(f'homogenization must be one of {HOMOGENIZATIONS}, '
                         f'got {homogenization!r}')


def stroke_message(j, d, actuator):
    """Message for delta ``d`` (m) of prismatic actuator ``j`` (``actuator``) off its stroke."""
    if not math.isfinite(d):
        return f'delta[{j}] must be finite, got {d!r}'
    return (f'delta[{j}] = {d!r} m is outside the stroke [{actuator.stroke[0]}, '
            f'{actuator.stroke[1]}] m of the prismatic actuator on chain {actuator.chain}; use '
            f'Mechanism.lift_stroke() for a design study')


def single_pose(pose, delta, prismatic):
    """
    Return ``(x, y, phi, deltas)`` as floats (m, m, rad, list of m) if this is one pose, else None.

    One pose is a ``(3,)`` ndarray or a length-3 tuple/list of Python numbers, with a delta that
    fits ``prismatic`` (the mechanism's actuators, k of them): None or empty for k = 0, a number
    for k = 1, a ``()`` or ``(k,)`` ndarray or a length-k tuple/list of numbers. Anything else
    returns None (the array path). Raises ValueError for a non-finite pose or a delta off its
    stroke.
    """
    if isinstance(pose, np.ndarray):
        if pose.shape != (3,):
            return None
        pose = pose.tolist()
    elif not isinstance(pose, (tuple, list)) or len(pose) != 3 or \
            not all(isinstance(v, (float, int)) for v in pose):
        return None
    k = len(prismatic)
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
        lo, hi = prismatic[j].stroke
        if not lo <= d <= hi:
            raise ValueError(stroke_message(j, d, prismatic[j]))
    return x, y, phi, deltas


def pose_arrays(pose, delta, prismatic):
    """
    Validate and broadcast: ``(x, y, phi, [delta_j])`` arrays of one shape S.

    ``pose`` has shape ``(..., 3)`` (m, m, rad); ``delta`` (m) is broadcast against
    ``pose[..., 0]`` for one actuator of ``prismatic``, has shape ``(..., k)`` for k of them and
    must be None (or empty) for none. Every delta_j is checked against its stroke.
    """
    try:
        pose = np.asarray(pose, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'pose must be numeric with shape (..., 3), got {pose!r}') from None
    if pose.ndim == 0 or pose.shape[-1] != 3:
        raise ValueError(f'pose must have shape (..., 3), got shape {pose.shape}')
    bad = ~np.isfinite(pose)
    if bad.any():
        idx, val = first_bad(pose, bad)
        raise ValueError(f'pose must be finite, got pose{list(idx)} = {val!r}')
    shape = pose.shape[:-1]
    k = len(prismatic)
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
            lo, hi = prismatic[j].stroke
            bad = ~((c >= lo) & (c <= hi))
            if bad.any():
                idx = np.argwhere(bad)[0] if c.ndim else ()
                raise ValueError(stroke_message(j, float(c[tuple(idx)]), prismatic[j]))
            deltas.append(np.broadcast_to(c, shape))
    x = np.broadcast_to(pose[..., 0], shape)
    y = np.broadcast_to(pose[..., 1], shape)
    phi = np.broadcast_to(pose[..., 2], shape)
    return x, y, phi, deltas


def theta_array(theta):
    """Return ``theta`` (rad) as a finite float ndarray of shape ``(..., 3)``, or raise."""
    theta = np.asarray(theta, dtype=float)
    if theta.shape[-1:] != (3,):
        raise ValueError(f'theta must have shape (..., 3), got shape {theta.shape}')
    bad = ~np.isfinite(theta)
    if bad.any():
        idx, val = first_bad(theta, bad)
        raise ValueError(f'theta must be finite, got theta{list(idx)} = {val!r}')
    return theta


def geometry_arguments(base_joints, platform_points, base_link_lengths, coupler_link_lengths,
                       working_mode, revolute_errors):
    """
    Validate the geometry, working mode and revolute errors of a Mechanism, in that order.

    Returns a dict of the normalized values: float ndarrays ``base_joints`` (3, 2) and
    ``platform_points`` (3, 2) (m), ``base_link_lengths``, ``coupler_link_lengths`` (3,) (m,
    positive) and ``revolute_errors`` (3,) (rad, >= 0), and the tuple ``working_mode``. Raises
    ValueError naming the first bad argument.
    """
    out = {
        'base_joints': finite_array('base_joints', base_joints, (3, 2)),
        'platform_points': finite_array('platform_points', platform_points, (3, 2)),
        'base_link_lengths': finite_array('base_link_lengths', base_link_lengths, (3,)),
        'coupler_link_lengths': finite_array(
            'coupler_link_lengths', coupler_link_lengths, (3,)),
    }
    for name in ('base_link_lengths', 'coupler_link_lengths'):
        if np.any(out[name] <= 0.0):
            raise ValueError(f'{name} must be positive (m), got {out[name].tolist()!r}')
    if isinstance(working_mode, str) or len(working_mode) != 3:
        raise ValueError(
            f'working_mode must be three of "left"/"right", got {working_mode!r}')
    for i, m in enumerate(working_mode):
        if m not in MODES:
            raise ValueError(
                f'working_mode[{i}] must be "left" or "right", got {m!r}')
    out['working_mode'] = tuple(working_mode)
    errors = finite_array('revolute_errors', revolute_errors, (3,))
    if np.any(errors < 0.0):
        raise ValueError(f'revolute_errors must be >= 0 rad, got {errors.tolist()!r}')
    out['revolute_errors'] = errors
    return out


def homogenization_chains(homogenization_points):
    """Return the two different 1-based chains ``(a, b)`` of eq. 7 as ints, or raise."""
    try:
        ha, hb = (int(v) for v in homogenization_points)
    except (TypeError, ValueError):
        raise ValueError('homogenization_points must be two chain numbers, got '
                         f'{homogenization_points!r}') from None
    if ha not in (1, 2, 3) or hb not in (1, 2, 3) or ha == hb:
        raise ValueError('homogenization_points must be two different chains in 1..3, got '
                         f'{homogenization_points!r}')
    return ha, hb


def type2_tolerance(type2_tol):
    """Return ``type2_tol`` (``|det A|`` threshold, SI) as a float >= 0, or raise."""
    tol = finite_float('type2_tol', type2_tol)
    if tol < 0.0:
        raise ValueError(f'type2_tol must be >= 0, got {type2_tol!r}')
    return tol
