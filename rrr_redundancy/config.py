"""Configuration files: where they are, reading them, and checking their keys."""

from __future__ import annotations

import math
import os
import pathlib
import sys

__all__ = ['check_keys', 'config_file', 'read_yaml']


def config_file(name: str) -> pathlib.Path:
    """
    Return the path of ``config/<name>`` of this package.

    Looked up, in order: the source tree beside the Python package (development), the
    ``share/rrr_redundancy/config`` of the installation prefix (``pip install .``), and the
    ament index (``colcon build``, ROS install). Raises FileNotFoundError with the places tried.
    """
    here = pathlib.Path(__file__).resolve().parent
    tried = [here.parent / 'config' / name,
             pathlib.Path(sys.prefix) / 'share' / 'rrr_redundancy' / 'config' / name]
    try:
        from ament_index_python.packages import get_package_share_directory
        tried.append(pathlib.Path(get_package_share_directory('rrr_redundancy')) / 'config' / name)
    except Exception:  # noqa: B902 - not installed with ament, or AMENT_PREFIX_PATH unset
        pass
    for path in tried:
        if path.is_file():
            return path
    raise FileNotFoundError(f'config/{name} not found; tried: '
                            f'{os.pathsep.join(str(p) for p in tried)}')


def read_yaml(path):
    """Return the content of a YAML file; ValueError naming the file if it is not valid YAML."""
    import yaml
    with open(path, encoding='utf-8') as fh:
        try:
            return yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ValueError(f'{path}: not valid YAML: {exc}') from None


def interval(where: str, value, unit: str):
    """Return ``value`` as floats (lo, hi) with lo < hi, both finite, else ValueError."""
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f'{where} must be (min, max) in {unit}, got {value!r}') from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f'{where} must be a finite interval (min < max) in {unit}, got '
                         f'{value!r}')
    return lo, hi


def check_keys(where: str, entry, allowed, required=()):
    """Raise ValueError unless ``entry`` is a mapping of ``allowed`` keys with the ``required``."""
    if not isinstance(entry, dict):
        raise ValueError(f'{where} must be a mapping, got {entry!r}')
    unknown = sorted(set(entry) - set(allowed))
    if unknown:
        raise ValueError(f'{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}')
    missing = sorted(set(required) - set(entry))
    if missing:
        raise ValueError(f'{where}: missing key(s) {missing}')
