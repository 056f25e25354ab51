"""
Redundancy strategies: when and where the prismatic actuator (delta) moves.

Section III-A of Kotlarski et al. (ICRA 2010). Every strategy is an object with a ``name`` and a
``plan(problem, start_segment=0, current_delta=None)`` method that returns a :class:`Plan`: for
each segment of the trajectory, the reconfiguration (if any) performed at its start vertex with
the pose held, and the delta profile during the segment. :func:`run` simulates a plan and
computes the Table II metrics; the node suite executes the same plans online.

Strategies (``STRATEGIES``):

``none``
    The 3RRR baseline: delta = 0, its error not counted.
``single``
    One delta for the whole trajectory, set before the start.
``discrete``
    One delta per segment (the optimized switching pattern), reconfiguring at the vertices.
``discrete_on_demand``
    The paper's "discrete optimization in case of necessity": keep delta unless the upcoming
    segment violates ``|det A| >= det_min`` or ``gamma <= gamma_max`` somewhere (the readings
    of ``options.on_demand_trigger`` and ``on_demand_target``).
``continuous``
    Paper-style: delta tracks the pointwise optimum while the end-effector moves, within the
    actuator's velocity and acceleration limits.
``semi_continuous``
    Section III-A.5: at every vertex a reconfiguration to the upcoming segment's optimum (the
    ``discrete`` target), then ``continuous`` tracking during the segment.
``continuous_optimal``
    The globally optimal delta(t) under the same limits: dynamic programming on an exact
    lattice of bounded-acceleration motions, minimizing the maximum of gamma along the path.
``semi_continuous_optimal``
    The same reconfigurations at the vertices, then the optimal motion during each segment.
``discrete_orientation``
    Section III-A.6 / Fig. 5: delta and the end-effector orientation optimized together per
    segment (discrete approach), both reconfigured at the vertices.

Criterion (eq. 8): delta minimizing gamma; over a segment the maximum of gamma along it, so the
worst pose of the segment decides. A delta is *feasible* at a pose when every chain closes and
``sign * det A >= det_hard`` where ``sign`` is the sign of det A at the start of the run: the
robot stays in its assembly mode and at least ``det_hard`` away from a type-2 singularity.
A reconfiguration at a held pose must stay feasible along the whole delta move; a target that
would cross a singularity is replaced by the best one reachable without crossing, and if none
is feasible the plan is refused (:class:`StrategyError`).

Modules: :mod:`.options` (settings, :class:`StrategyError`), :mod:`.plan` (the plan types),
:mod:`.problem` (:class:`Problem`: the criterion, segment optimization, safe intervals and
checked reconfigurations), :mod:`.base` (the :class:`Strategy` contract), :mod:`.constant`
(the constant-delta strategies), :mod:`.lattice` (the lattice dynamic programming),
:mod:`.tracking` (the continuous strategies), :mod:`.simulation` (:func:`simulate`,
:func:`verify_plan`, :func:`metrics`) and :mod:`.registry` (:data:`STRATEGIES`, :func:`run`).
"""

from .base import Strategy
from .constant import (DiscreteOnDemand, DiscreteOptimization, NoRedundancy,
                       OrientationAndDelta, SingleOptimization)
from .options import StrategyError, StrategyOptions
from .plan import Plan, Reconfiguration, SegmentPlan
from .problem import Problem
from .registry import get_strategy, run, run_problem, RunResult, STRATEGIES
from .simulation import crosses_singularity, metrics, simulate, Timeline, verify_plan
from .tracking import (ContinuousOptimal, ContinuousTracking, SemiContinuousOptimal,
                       SemiContinuousTracking)

__all__ = [
    'ContinuousOptimal', 'ContinuousTracking', 'DiscreteOnDemand', 'DiscreteOptimization',
    'NoRedundancy', 'OrientationAndDelta', 'Plan', 'Problem', 'Reconfiguration', 'RunResult',
    'STRATEGIES', 'SegmentPlan', 'SemiContinuousOptimal', 'SemiContinuousTracking',
    'SingleOptimization', 'Strategy', 'StrategyError', 'StrategyOptions', 'Timeline',
    'crosses_singularity', 'get_strategy', 'metrics', 'run', 'run_problem', 'simulate',
    'verify_plan',
]
