"""
The paper's numbers that the study compares against: Table II and its axes.

Kotlarski et al., ICRA 2010, Table II (read from ``../shared/reference`` with its reading
notes). Every other module of the study takes the paper's data from here, so each number is
written once: :mod:`.table` sets the study's results beside it, :mod:`.reconstruct` fits the
lost trajectories to its 3RRR column.
"""

from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

__all__ = ['PAPER_3RRR', 'PAPER_STRATEGIES', 'PAPER_TABLE', 'PHIS_DEG', 'TRAJECTORIES']

#: the paper's test trajectories, in Table II's row order
TRAJECTORIES = ('t_I', 't_II', 't_III')
#: the end-effector orientations of Table II (deg)
PHIS_DEG = (-40.0, 0.0, 40.0)
#: the paper's strategies 1 to 5, in Table II's column order
PAPER_STRATEGIES = ('single', 'discrete', 'discrete_on_demand', 'continuous', 'semi_continuous')

#: Table II of the paper, keyed by (trajectory, phi deg): the 3RRR's maximal errors (mm, deg)
#: and eta (%) of strategies 1..5 as (dxy, dphi) pairs; for t_II at -40 deg the 3RRR is
#: singular (inf) and the strategies' absolute errors (mm, deg) are given instead (inf:
#: singular too)
PAPER_TABLE = {
    ('t_I', -40.0): ((1.70, 0.52), [(-47.7, -56.8), (-47.7, -56.8), (-47.7, -56.8),
                                    (-47.6, -51.0), (-47.9, -49.4)]),
    ('t_I', 0.0): ((0.77, 0.36), [(-4.7, -19.0), (-7.1, -30.9), (-7.1, -30.9), (-3.6, -13.9),
                                  (-6.8, -27.8)]),
    ('t_I', 40.0): ((1.05, 0.56), [(7.0, -6.8), (7.0, -6.8), (7.0, -6.8), (5.2, -6.5),
                                   (6.0, -7.2)]),
    ('t_II', -40.0): ((math.inf, math.inf), [(0.47, 0.12), (0.47, 0.12), (0.47, 0.12),
                                             (math.inf, math.inf), (0.47, 0.12)]),
    ('t_II', 0.0): ((2.24, 1.50), [(-78.1, -84.4), (-77.7, -84.4), (-78.1, -84.4), (2.5, 2.8),
                                   (-78.9, -84.3)]),
    ('t_II', 40.0): ((0.87, 0.54), [(-5.9, -13.4), (-5.9, -13.4), (-5.9, -13.4), (-6.3, -13.4),
                                    (-6.3, -13.4)]),
    ('t_III', -40.0): ((1.93, 0.63), [(-15.5, -11.5), (-15.5, -11.5), (-15.5, -11.5),
                                      (-13.5, -10.2), (-13.9, -10.2)]),
    ('t_III', 0.0): ((0.81, 0.41), [(-3.1, -15.9), (-3.1, -19.4), (9.4, -29.3), (-2.4, -12.8),
                                    (-2.4, -12.8)]),
    ('t_III', 40.0): ((0.88, 0.53), [(19.0, 16.2), (18.7, 11.7), (18.7, 11.7), (3.3, 2.4),
                                     (15.8, 10.9)]),
}


def _column_3rrr() -> Dict[str, Dict[float, Optional[Tuple[float, float]]]]:
    out: Dict[str, Dict[float, Optional[Tuple[float, float]]]] = {}
    for (name, phi), (base, _) in PAPER_TABLE.items():
        out.setdefault(name, {})[phi] = None if math.isinf(base[0]) else base
    return out


#: Table II's 3RRR column by trajectory and phi (deg): (max dxy mm, max dphi deg); None where
#: the 3RRR is singular. Derived from :data:`PAPER_TABLE`.
PAPER_3RRR = _column_3rrr()
