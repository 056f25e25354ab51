"""
The redundancy manager's planning requests, computed away from its data path.

Planning a strategy takes from a few ms (``none``) to a few hundred ms
(``semi_continuous_optimal``), more than the lead time of the trajectories the manager
forwards. So the executor (:mod:`.executor`) never plans in place: it files a
:class:`PlanRequest` and goes on forwarding; the node computes it with :func:`compute` in a
worker process and hands the :class:`PlanResult` back to the executor. Tests call
:func:`compute` directly. Nothing here touches ROS.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Optional

import numpy as np

from ..strategies import get_strategy, Problem, simulate, StrategyError, verify_plan


@dataclasses.dataclass
class Prediction:
    """Offline prediction of a plan (strategies.simulate)."""

    switches: int
    reconfiguration_time: float
    max_dxy: float                 #: m
    max_dphi: float                #: rad
    min_abs_det_a: float


@dataclasses.dataclass(frozen=True)
class PlanRequest:
    """A plan to compute: ``strategy`` on ``problem`` from ``start_segment`` at ``delta``."""

    request_id: int
    strategy: str
    problem: Problem
    start_segment: int
    delta: float                   #: m, delta where the plan starts


@dataclasses.dataclass(frozen=True)
class PlanResult:
    """The answer to a :class:`PlanRequest`: a verified plan, or why there is none."""

    request_id: int
    plan: Optional[object] = None              #: strategies.Plan
    prediction: Optional[Prediction] = None    #: for plans from segment 0
    error: str = ''


#: the planning worker's niceness: below the node processes, which it would otherwise
#: preempt on a machine of few cores (a plan is CPU-bound for up to a few hundred ms)
WORKER_NICE = 10


def worker_init():
    """
    Prepare a planning worker process (Linux): background priority, end with its parent.

    It runs at niceness :data:`WORKER_NICE`, so that the node processes' callbacks are not
    delayed while it plans. A manager killed (SIGKILL) cannot stop its worker; the kernel
    then sends it SIGTERM.
    """
    import ctypes
    import os
    import signal
    try:
        os.nice(WORKER_NICE)
    except OSError:
        pass
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM))        # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() == 1:                         # the parent died before the call
        os._exit(0)


def compute(request: PlanRequest) -> PlanResult:
    """
    Plan, verify (from delta, feasible, within the limits) and predict the plan.

    A plan refused (StrategyError, ValueError) is an answer with its reason; anything else
    raised is a defect, which the manager reports as a fault.
    """
    try:
        strategy = get_strategy(request.strategy)
        plan = strategy.plan(request.problem, request.start_segment, request.delta)
        verify_plan(request.problem, plan, request.delta)
        prediction = None
        if request.start_segment == 0:
            tl = simulate(request.problem, plan, redundant=strategy.redundant)
            with np.errstate(invalid='ignore'):
                det = np.abs(tl.det_a)
            prediction = Prediction(
                plan.switches, plan.reconfiguration_time, float(np.max(tl.dxy)),
                float(np.max(tl.dphi)),
                float(np.nanmin(det)) if np.any(np.isfinite(det)) else math.nan)
    except (StrategyError, ValueError) as exc:
        return PlanResult(request.request_id, error=str(exc))
    return PlanResult(request.request_id, plan, prediction)
