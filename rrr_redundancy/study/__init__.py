"""
The paper's study: Table II and Figs. 3 to 5, the reconstruction of its trajectories, reports.

Built on the core and the strategies, never on ROS:

* :mod:`.paper` -- the paper's numbers (Table II, its trajectories, orientations and strategy
  columns), written once for every module below;
* :mod:`.table` -- :func:`run_study` (every strategy on every trajectory and orientation) and
  the Markdown, CSV and JSON tables beside the paper's;
* :mod:`.reconstruct` -- the fit of the lost triangles t_I, t_II, t_III to the 3RRR column;
* :mod:`.figures` -- the analogues of Figs. 3, 4 and 5 (matplotlib, imported only there);
* :mod:`.report` -- ``rrr-accuracy-report``: workspace areas, |det A| and gamma at a few poses;
* :mod:`.cli` -- ``rrr-study`` (also ``python -m rrr_redundancy.study``).
"""

from .cli import main, Progress
from .paper import PAPER_3RRR, PAPER_STRATEGIES, PAPER_TABLE, PHIS_DEG, TRAJECTORIES
from .table import JSON_KEYS, run_study, STUDY_STRATEGIES, write_outputs

__all__ = [
    'JSON_KEYS', 'PAPER_3RRR', 'PAPER_STRATEGIES', 'PAPER_TABLE', 'PHIS_DEG', 'Progress',
    'STUDY_STRATEGIES', 'TRAJECTORIES', 'main', 'run_study', 'write_outputs',
]
