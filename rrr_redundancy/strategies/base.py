"""
The interface every strategy implements, and the start-of-plan check they share.

A strategy decides when and where the prismatic actuator (delta) moves: see :class:`Strategy`
for what every plan guarantees.
"""

from __future__ import annotations

from typing import Optional

from .plan import Plan
from .problem import Problem


class Strategy:
    """
    Interface of every strategy: a ``name``, ``redundant`` and :meth:`plan`.

    :meth:`plan` returns a :class:`Plan` with one :class:`SegmentPlan` per segment from
    ``start_segment`` on, in order. Every plan guarantees:

    * Reconfigurations only at vertices (the start vertex of a segment), as rest-to-rest moves
      with the position held (phi may turn with delta), each checked safe along its whole
      (delta, phi) path by :meth:`Problem.reconfiguration`: every chain closes and
      ``sign * det A >= det_hard`` (the robot keeps its assembly mode and crosses no type-2
      singularity).
    * Delta continuous over the whole plan (a reconfiguration starts where delta is at rest
      and its segment starts at rest where it ends), inside the stroke (m) and within the
      actuator's velocity (m/s) and acceleration (m/s^2) limits.
    * A strategy that finds no safe plan raises :class:`StrategyError`; it never returns an
      unsafe plan. Exceptions, documented: the paper-style heuristics ``continuous`` and
      ``semi_continuous`` can return a delta(t) that runs into a singularity during a segment,
      and the 3RRR baseline ``none`` keeps delta = 0 whatever the segments need; both are
      reported as they are (``singular``, infinite errors), and :func:`verify_plan`, which
      anything commanding hardware must call first, refuses such a plan.

    The feasibility of the segments is planned on their sample poses
    (``options.samples_per_segment``, or the lattice steps of ``options.lattice_dt`` for the
    continuous strategies); :func:`verify_plan` checks it every ``options.dt``.

    Attributes
    ----------
    name : str
        The strategy's key in :data:`STRATEGIES`.
    redundant : bool
        Whether delta's own error counts (False only for the 3RRR baseline ``none``).

    """

    name = ''
    #: whether delta's own error counts (False only for the 3RRR baseline)
    redundant = True

    def plan(self, problem: Problem, start_segment: int = 0,
             current_delta: Optional[float] = None) -> Plan:
        """
        Plan the trajectory from ``start_segment`` on, starting at ``current_delta``.

        ``current_delta`` (m) defaults to ``options.initial_delta``. The reconfiguration at
        the start vertex of ``start_segment`` is marked initial when ``start_segment == 0``.
        Raises :class:`StrategyError` if no safe plan is found, and ValueError for a
        ``start_segment`` out of range or a ``current_delta`` outside the stroke.
        """
        raise NotImplementedError

    def __repr__(self):
        return f'<strategy {self.name}>'


def _start(problem, start_segment, current_delta):
    """Check ``start_segment`` and return the delta (m) the plan starts from."""
    n = len(problem.trajectory.segments)
    if not 0 <= start_segment < n:
        raise ValueError(f'start_segment must be in 0..{n - 1}, got {start_segment!r}')
    d = problem.options.initial_delta if current_delta is None else float(current_delta)
    problem.actuator.check_position(d, 'current_delta')
    return d
