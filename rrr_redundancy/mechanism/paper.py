"""
The geometry of Table I of Kotlarski et al. (ICRA 2010): the paper's 3(P)RRR.

Base joints on an equilateral triangle of side 1.2 m, platform points on an equilateral
triangle of side 0.2 m (its centroid the pose reference), all links 0.6 m, active revolute
errors 0.025 deg and one prismatic actuator carrying G1 along x (alpha = 0) with a stroke of
[-0.5, 0.5] m and an error of 40 um.
"""

from __future__ import annotations

import math

from .types import PrismaticActuator


def paper_arguments(working_mode=('left', 'left', 'left')) -> dict:
    """
    Return the Mechanism constructor arguments of Table I (SI units) as a fresh dict.

    ``base_joints`` (3, 2) and ``platform_points`` (3, 2) in m, link lengths (3,) in m,
    ``revolute_errors`` (3,) in rad, ``prismatic`` a 1-tuple of PrismaticActuator; the
    ``working_mode`` as given.
    """
    h_base = math.sqrt(27.0) / 5.0
    h_plat = math.sqrt(0.03) / 3.0
    return {
        'base_joints': [[0.6, h_base], [0.0, 0.0], [1.2, 0.0]],
        'platform_points': [[0.0, math.sqrt(0.12) / 3.0], [-0.1, -h_plat], [0.1, -h_plat]],
        'base_link_lengths': [0.6, 0.6, 0.6],
        'coupler_link_lengths': [0.6, 0.6, 0.6],
        'working_mode': working_mode,
        'revolute_errors': [math.radians(0.025)] * 3,
        'prismatic': (PrismaticActuator(chain=1, alpha=0.0, stroke=(-0.5, 0.5),
                                        error=40e-6),),
    }
