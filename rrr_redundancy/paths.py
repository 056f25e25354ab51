"""Where the package's configuration files are: the source tree, or the installed share dir."""

from __future__ import annotations

import os
import pathlib
import sys

__all__ = ['config_file']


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
