"""
The global search over designs: differential evolution under stroke-length caps, a Pareto front.

For every chain set and every cap on the stroke length (default 0.1, 0.2, 0.4, 0.7 and 1.2 m),
scipy's differential evolution minimizes the criterion over ``(alpha, centre, length)`` within
the bounds of :mod:`.space` (length at most the cap), with its population evaluated through a
mapper (:mod:`.executors`: all local cores, or a Dask cluster) and ``updating='deferred'``, so
the result depends only on the seed, never on the number of workers or where they run. Each
run gets ``budget / runs`` evaluations and its own seed spawned from ``seed``: ``atol = -1``
keeps differential evolution from stopping early, even when every energy is equal (all
infeasible, say).
Every evaluated design is kept; the Pareto front of stroke length against the criterion is
taken over all of them. A criterion with a fast approximate path (``criterion.fast``, as
:class:`~.criteria.TaskCriterion` under ``single``) has its front and the paper's design
re-scored by ``criterion.confirm`` (the full runs); designs that fail it drop out.
"""

from __future__ import annotations

import math
import time
from typing import List, NamedTuple, Sequence, Tuple

import numpy as np
from scipy.optimize import differential_evolution

from .space import ALPHA_BOUNDS, CENTRE_BOUNDS, Design, LENGTH_BOUNDS, PAPER_DESIGN

__all__ = ['CAPS', 'DesignResult', 'pareto_front', 'search']

#: the default caps on the stroke length (m), one search each
CAPS = (0.1, 0.2, 0.4, 0.7, 1.2)
#: population per dimension of differential evolution (3 dimensions)
POPSIZE = 10


class DesignResult(NamedTuple):
    """What :func:`search` found; :meth:`record` is the JSON of ``rrr-design``."""

    criterion: str
    evaluated: int
    archive: List[Tuple[Design, float]]     #: every evaluated design with its value
    best: Tuple[Design, float]
    pareto: List[Tuple[Design, float]]      #: by stroke length, shortest first
    paper: Tuple[Design, float]
    feasible: bool                          #: whether some design has a finite value
    message: str
    seconds: float
    settings: dict

    def record(self) -> dict:
        """Return the JSON-able result (values as numbers, ``null`` where infinite)."""
        def num(v):
            return float(v) if math.isfinite(v) else None
        return {'criterion': self.criterion, 'evaluated': self.evaluated,
                'feasible': self.feasible, 'message': self.message,
                'paper_design': self.paper[0].record(num(self.paper[1])),
                'best': self.best[0].record(num(self.best[1])),
                'pareto': [d.record(num(v)) for d, v in self.pareto],
                'best_by_chains': [d.record(num(v)) for d, v in self.best_by_chains()],
                'settings': self.settings, 'seconds': self.seconds}

    def best_by_chains(self) -> List[Tuple[Design, float]]:
        """Return the best design of each chain set searched, in the order searched."""
        out = {}
        for d, v in self.archive:
            if d.chains not in out or (v, d.length) < (out[d.chains][1], out[d.chains][0].length):
                out[d.chains] = (d, v)
        return list(out.values())


class _Objective:
    """The picklable objective of one run: a search vector -> the criterion of its design."""

    def __init__(self, criterion, chains):
        self.criterion = criterion
        self.chains = tuple(chains)

    def __call__(self, x) -> float:
        design = Design.from_vector(x, self.chains)
        try:
            value = self.criterion(design)
        except Exception as exc:  # noqa: B902 - any failure, named with its design
            raise RuntimeError(f'{self.criterion.name} of the design ({design}): '
                               f'{type(exc).__name__}: {exc}') from exc
        if math.isnan(value):
            raise RuntimeError(f'{self.criterion.name} of the design ({design}) is NaN')
        return value        # inf is infeasible; with an inf energy DE never stops early


class _Recorder:
    """A mapper for differential evolution that keeps every (design, value) it evaluates."""

    def __init__(self, mapper, chains, archive):
        self.mapper, self.chains, self.archive = mapper, tuple(chains), archive

    def __call__(self, func, iterable):
        xs = [np.asarray(x, dtype=float) for x in iterable]
        values = list(self.mapper(func, xs))
        for x, v in zip(xs, values):
            self.archive.append((Design.from_vector(x, self.chains), float(v)))
        return values


def pareto_front(archive: Sequence[Tuple[Design, float]]) -> List[Tuple[Design, float]]:
    """Return the designs no other beats in both stroke length and criterion, shortest first."""
    finite = sorted((p for p in archive if math.isfinite(p[1])),
                    key=lambda p: (p[0].length, p[1]))
    front, best = [], math.inf
    for d, v in finite:
        if v < best:
            front.append((d, v))
            best = v
    return front


def search(criterion, mapper, budget: int = 2000, seed: int = 0,
           chain_sets: Sequence[Sequence[int]] = ((1,),), caps: Sequence[float] = CAPS,
           popsize: int = POPSIZE) -> DesignResult:
    """
    Search the designs; see the module docstring.

    Parameters
    ----------
    criterion : callable
        ``criterion(design) -> float``, lower is better (:mod:`.criteria`), with a ``name``.
    mapper : callable
        ``mapper(func, items) -> list`` in order (:func:`.executors.make_mapper`).
    budget : int
        Designs to evaluate in all (split evenly among chain sets x caps; each run at least
        two generations).
    seed : int
        The seed of everything random; the same seed gives the same result.
    chain_sets : sequence of sequences of int
        The chain sets to search (``(1,)`` is the paper's: one rail on chain 1).
    caps : sequence of float
        The caps on the stroke length (m), within the length bounds of :mod:`.space`.
    popsize : int
        Population of differential evolution per search dimension (3 dimensions).

    """
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise ValueError(f'budget must be a positive integer, got {budget!r}')
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f'seed must be an integer >= 0, got {seed!r}')
    caps = [float(c) for c in caps]
    if not caps or any(not (LENGTH_BOUNDS[0] < c <= LENGTH_BOUNDS[1]) for c in caps):
        raise ValueError(f'caps must be stroke lengths in ({LENGTH_BOUNDS[0]}, '
                         f'{LENGTH_BOUNDS[1]}] m, got {caps!r}')
    chain_sets = [Design(0.0, (-0.1, 0.1), tuple(c)).chains for c in chain_sets]
    t0 = time.perf_counter()
    runs = [(c, cap) for c in chain_sets for cap in caps]
    per_gen = popsize * 3
    maxiter = max(1, math.ceil(budget / len(runs) / per_gen) - 1)
    archive: List[Tuple[Design, float]] = []
    for (chains, cap), child in zip(runs, np.random.SeedSequence(seed).spawn(len(runs))):
        bounds = [ALPHA_BOUNDS, CENTRE_BOUNDS, (LENGTH_BOUNDS[0], cap)]
        differential_evolution(_Objective(criterion, chains), bounds, maxiter=maxiter,
                               popsize=popsize, tol=0.0, atol=-1.0, polish=False,
                               updating='deferred', init='latinhypercube',
                               rng=int(child.generate_state(1)[0]),
                               workers=_Recorder(mapper, chains, archive))
    paper_value = mapper(criterion, [PAPER_DESIGN])[0]
    front = pareto_front(archive)
    if getattr(criterion, 'fast', False) and front:
        # a fast criterion's front (its best included) re-scored by the full runs
        designs = [d for d, _ in front]
        front = pareto_front(list(zip(designs, mapper(criterion.confirm, designs))))
        paper_value = mapper(criterion.confirm, [PAPER_DESIGN])[0]
    best = min(front or archive, key=lambda p: (p[1], p[0].length))
    feasible = math.isfinite(best[1])
    message = ('' if feasible else f'no design of the {len(archive)} evaluated meets the '
               f'criterion {criterion.name}: every one is infeasible (inf) on some task')
    settings = {'budget': budget, 'seed': seed, 'chain_sets': [list(c) for c in chain_sets],
                'caps_m': caps, 'popsize': popsize, 'generations': maxiter + 1}
    return DesignResult(criterion.name, len(archive), archive, best, front,
                        (PAPER_DESIGN, float(paper_value)), feasible, message,
                        time.perf_counter() - t0, settings)
