"""
The suite's Fast DDS participant profile: a 3 s lease, so a dead node leaves the graph soon.

:func:`use_suite_profile` is called before ``rclpy.init`` by every node's ``main`` and by
the test and benchmark sessions. It imports no ROS module, so it can run first.
"""

from __future__ import annotations

import os
from typing import MutableMapping, Optional

from ..config import config_file

__all__ = ['PROFILE_VARIABLES', 'use_suite_profile']

#: the variables Fast DDS reads a default XML profile from (2.x, and 3.x's new name)
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def use_suite_profile(env: Optional[MutableMapping[str, str]] = None) -> Optional[str]:
    """
    Point Fast DDS at ``config/fastdds_profile.xml`` in ``env`` (default ``os.environ``).

    Left alone when another RMW than Fast DDS is selected (``RMW_IMPLEMENTATION``), or when
    one of :data:`PROFILE_VARIABLES` is already set: a profile of the user's wins, and then
    holds the lease too. Returns the profile's path when set, else None.
    """
    env = os.environ if env is None else env
    rmw = env.get('RMW_IMPLEMENTATION', '')
    if rmw and not rmw.startswith('rmw_fastrtps'):
        return None
    if any(env.get(name) for name in PROFILE_VARIABLES):
        return None
    path = str(config_file('fastdds_profile.xml'))
    env['FASTRTPS_DEFAULT_PROFILES_FILE'] = path
    return path
