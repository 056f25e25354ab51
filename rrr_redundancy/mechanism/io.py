"""
Reading and writing a mechanism: the mapping of ``config/mechanism.yaml`` (SI units).

:func:`parse_mechanism_dict` turns the mapping into constructor arguments of
:class:`~rrr_redundancy.mechanism.Mechanism` (checking its keys), :func:`mechanism_dict` is its
inverse; both are behind ``Mechanism.from_dict``, ``Mechanism.from_yaml`` and
``Mechanism.to_dict``.
"""

from __future__ import annotations

from .types import PrismaticActuator
from ..config import check_keys, read_yaml

#: keys of the ``mechanism`` mapping (the constructor arguments)
MECH_KEYS = {
    'base_joints', 'platform_points', 'base_link_lengths', 'coupler_link_lengths',
    'working_mode', 'revolute_errors', 'prismatic', 'homogenization_points', 'type2_tol',
}
#: keys of one entry of its ``prismatic`` list (the PrismaticActuator fields)
PRISMATIC_KEYS = {'chain', 'alpha', 'stroke', 'error'}


def parse_mechanism_dict(data) -> dict:
    """
    Return the constructor keyword arguments of the mapping ``data`` (``mechanism.yaml``).

    ``data`` is the mechanism mapping itself or ``{'mechanism': mapping}``. Raises ValueError
    for unknown or missing keys and malformed prismatic entries.
    """
    if isinstance(data, dict) and set(data) == {'mechanism'}:
        data = data['mechanism']
    required = MECH_KEYS - {'homogenization_points', 'type2_tol', 'prismatic',
                            'revolute_errors', 'working_mode'}
    check_keys('mechanism', data, MECH_KEYS, required)
    kwargs = dict(data)
    pris = kwargs.pop('prismatic', None) or []
    if not isinstance(pris, list):
        raise ValueError(f'prismatic must be a list of actuators, got {pris!r}')
    actuators = []
    for n, entry in enumerate(pris):
        check_keys(f'prismatic[{n}]', entry, PRISMATIC_KEYS, ('chain',))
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


def mechanism_from_yaml(cls, path):
    """Return ``cls.from_dict`` of the YAML file ``path``; a ValueError names the file."""
    data = read_yaml(path)
    try:
        return cls.from_dict(data)
    except ValueError as exc:
        raise ValueError(f'{path}: {exc}') from None


def mechanism_dict(mech) -> dict:
    """Return the mapping of ``mech`` (a Mechanism) that :func:`parse_mechanism_dict` reads."""
    return {
        'base_joints': mech.base_joints.tolist(),
        'platform_points': mech.platform_points.tolist(),
        'base_link_lengths': mech.base_link_lengths.tolist(),
        'coupler_link_lengths': mech.coupler_link_lengths.tolist(),
        'working_mode': list(mech.working_mode),
        'revolute_errors': mech.revolute_errors.tolist(),
        'prismatic': [{'chain': p.chain, 'alpha': p.alpha, 'stroke': list(p.stroke),
                       'error': p.error} for p in mech.prismatic],
        'homogenization_points': list(mech.homogenization_points),
        'type2_tol': mech.type2_tol,
    }
