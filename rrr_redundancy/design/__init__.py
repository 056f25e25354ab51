"""
Design optimization of the redundant actuators: the paper's future work (Section V).

"Future work will deal with ... the design optimization of the prismatic actuator, e.g. its
orientation with respect to the x axis of (CF)_0 as well as its stroke." A :class:`Design`
is a rail direction, a stroke interval and the chains that carry a rail (:mod:`.space`); a
criterion scores it, lower is better (:mod:`.criteria`: the paper's tasks under a strategy,
or the coverage of a task region); :func:`search` runs a seeded global search over the
designs under caps on the stroke length and returns the best design and the Pareto front of
stroke length against the criterion (:mod:`.search`), evaluating on all local cores or on a
Dask cluster (:mod:`.executors`). ``rrr-design`` is the command line (:mod:`.cli`); the
figures are in :mod:`.figures`. Built on the core and the strategies, never on ROS.
"""

from .criteria import CoverageCriterion, default_region, TaskCriterion
from .executors import DaskMap, DesignEvaluationError, LocalMap, make_mapper
from .search import DesignResult, pareto_front, search
from .space import Design, PAPER_DESIGN

__all__ = ['CoverageCriterion', 'DaskMap', 'Design', 'DesignEvaluationError', 'DesignResult',
           'LocalMap', 'PAPER_DESIGN', 'TaskCriterion', 'default_region', 'make_mapper',
           'pareto_front', 'search']
