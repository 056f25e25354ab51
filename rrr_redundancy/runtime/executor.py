"""
The redundancy manager's plan executor: runs a strategy's plan on the planner's trajectory.

Inputs are events: a piece of the planner's trajectory (:class:`~.planner.Chunk`: poses and
motion times at absolute times, published ahead of time), the planner's state, a measured
delta, the time. Outputs: the same poses with their delta (:class:`TaskChunk`), requests to
grant a vertex, to hold or resume the planner, the manager's state string and log lines.
Nothing here spins or touches ROS.

delta is a function of each sample, so pose and delta never have to be paired: while the
planner runs segment k, delta is the plan's ``delta_at`` at the sample's motion time (a
constant for the discrete strategies); at a vertex v the planner waits at (its motion time
stops at the vertex time), delta is the plan's value before v until the reconfiguration's
rest-to-rest move (``DeltaActuator.move``), then the move as a function of the absolute time
from its start. Protocol (docs/nodes.md):

* A chunk shows where the planner will arrive at vertex v (v >= 1; vertex 0 is the start,
  seen on the planner's state): the executor (re)plans there if a strategy change is
  pending, then schedules the plan's reconfiguration at v to start when the planner arrives
  (or ``lead_ns`` from now, whichever is later), so the pose is held exactly during it. A
  later chunk that shows the arrival later (a hold) moves a move that has not started yet.
* After the move, it waits until the measured delta has settled within ``settle_tol``
  (and ``settle_vel_tol``) on ``settle_count`` consecutive measurements, then asks to grant
  vertex v. While segment k runs, the vertices after it that need no reconfiguration are
  granted in advance, one after the other (a continuous delta moves through them, and
  could not stop there); a pending strategy change withholds the grant of a vertex where
  delta is at rest, and takes effect there.

* Before the work at a start's vertex 0, or at the vertex (or held pose) of a reset, the
  executor moves the robot there when it stands elsewhere (``approaching``,
  :mod:`.approach`): from the end of what kinematics sent, which the controller holds
  (:meth:`PlanExecutor.on_commanded_end`), or from the measured positions when nothing was
  sent. The poses forwarded are then the approach's own, while the planner waits. No safe
  approach: the start, or the reset, is refused with the reason.

Faults (``phase == 'fault'``, with the reason): a plan refused, delta not settled within
``settle_timeout``, no measured delta for ``state_timeout`` or no planner trajectory for
``planner_timeout`` during a run, kinematics sending nothing of what was forwarded for
``kinematics_timeout`` (its trajectory to the controller ran out: stopped, refusing, or
gone), or the manager started while the planner was in the middle of a run. A fault asks
to hold the planner (``want_hold``), starts and grants nothing, and keeps delta the same
function of the samples, so the planner's hold brings pose and delta to rest together.
It is left by a new start or by :meth:`PlanExecutor.reset` (``~/reset``): with the planner
held in segment k, delta is moved (pose held) to the plan's value at the held motion time,
settles, and then the planner is resumed (``want_resume``). Nothing is published before
the first measured delta, which becomes the commanded one.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from typing import Callable, Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from .approach import Approach, ApproachError, ApproachLimits, plan_approach
from .planner import grid_ceil, VERTEX_EPS
from .planning import compute, PlanRequest, PlanResult, Prediction
from .timeline import Timeline
from .trajectory_gate import JOINT_NAMES
from ..actuator import RestToRestMove
from ..strategies import get_strategy, Problem, StrategyOptions

__all__ = ['check_strategy', 'compute', 'Move', 'PlanExecutor', 'PlanRequest', 'PlanResult',
           'Prediction', 'TaskChunk']

#: verified plans the executor keeps for repeated runs (:meth:`PlanExecutor.cached_answer`)
PLAN_CACHE_SIZE = 16
#: strategies the node suite refuses, with the reason
OFFLINE_ONLY = {
    'discrete_orientation': 'discrete_orientation changes the end-effector orientation at the '
                            'vertices, which the planner does not stream; it is offline-only '
                            '(rrr_redundancy.strategies.run)',
}


def _plan_key(req: PlanRequest) -> tuple:
    """Return what a plan depends on for one trajectory: strategy, start segment, delta."""
    return req.strategy, req.start_segment, req.delta


class TaskChunk(NamedTuple):
    """Poses with their delta at absolute times: what kinematics turns into actuators."""

    t_ns: np.ndarray      #: (n,) absolute times (ns)
    pose: np.ndarray      #: (n, 3) x, y (m), phi (rad)
    delta: np.ndarray     #: (n,) delta (m)


@dataclasses.dataclass
class Move:
    """A rest-to-rest move of delta with the pose held at motion time ``tau``."""

    profile: RestToRestMove
    tau: float                 #: motion time (s) of the held pose
    t0_ns: int                 #: start (absolute, ns)

    @property
    def end_ns(self) -> int:
        """Return the end of the move (ns)."""
        return self.t0_ns + int(math.ceil(self.profile.duration * 1e9))

    def at(self, t_ns: np.ndarray) -> np.ndarray:
        """Return delta (m) at absolute times ``t_ns`` (before the start: its start value)."""
        tau = np.clip((np.asarray(t_ns) - self.t0_ns) * 1e-9, 0.0, self.profile.duration)
        return np.asarray(self.profile.at(tau)[0], dtype=float)


def check_strategy(name: str) -> Optional[str]:
    """Return why a strategy name is refused by the node suite, or None."""
    if name in OFFLINE_ONLY:
        return OFFLINE_ONLY[name]
    try:
        get_strategy(name)
    except ValueError as exc:
        return str(exc)
    return None


def _joint_gap(a, b) -> np.ndarray:
    """Return |a - b| (4,) of actuator positions, the thetas' difference wrapped to pi."""
    d = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
    d[:3] = np.abs(np.remainder(d[:3] + math.pi, 2.0 * math.pi) - math.pi)
    return d


def _vertex(state: str) -> Tuple[str, Optional[int]]:
    word, _, arg = state.partition(' ')
    return word, int(arg) if arg.strip().lstrip('-').isdigit() else None


def _went_back(before, chunk, now_ns: int) -> bool:
    """
    Whether ``chunk`` shows a motion time before the one ``before`` had in effect at now.

    What is in effect now has happened, the planner's commands take effect a lead ahead,
    and within a run the motion time never goes back (a hold only stops it): a chunk whose
    sample at now (its first, if it starts later) is before it is the next run's. (A late
    chunk's past head is not compared: it was in effect before now.)
    """
    if before is None or len(chunk.t_ns) == 0:
        return False
    i = int(np.searchsorted(before.t_ns, now_ns, side='right')) - 1
    j = max(int(np.searchsorted(chunk.t_ns, now_ns, side='right')) - 1, 0)
    return i >= 0 and float(chunk.tau[j]) < float(before.tau[i]) - VERTEX_EPS


class PlanExecutor:
    """State machine of the redundancy manager (idle, reconfiguring, settling, moving...)."""

    def __init__(self, mechanism, actuator, strategy: str = 'discrete',
                 options: Optional[StrategyOptions] = None, settle_tol: float = 1e-4,
                 settle_vel_tol: float = 5e-3, settle_count: int = 3,
                 settle_timeout: float = 5.0, state_timeout: float = 0.5,
                 planner_timeout: float = 0.5, lead_ns: int = 45_000_000,
                 dt_ns: int = 1_000_000, clock: Optional[Callable[[], int]] = None,
                 approach: Optional[ApproachLimits] = None,
                 kinematics_timeout: float = 0.25):
        reason = check_strategy(strategy)
        if reason:
            raise ValueError(reason)
        self.mech = mechanism
        self.actuator = actuator
        self.options = options or StrategyOptions()
        self.strategy = strategy
        self.pending: Optional[str] = None
        self.settle_tol = settle_tol
        self.settle_vel_tol = settle_vel_tol
        self.settle_count = settle_count
        self.settle_timeout = settle_timeout
        self.state_timeout = state_timeout
        self.planner_timeout = planner_timeout
        self.kinematics_timeout = kinematics_timeout
        self.watch_sent_from: Optional[int] = None   # forwarded samples judged from (ns)
        self.lead_ns = int(lead_ns)
        self.dt_ns = int(dt_ns)
        self.clock = clock                   # now (ns) after planning, or None
        self.trajectory = None
        self.problem = None
        self.plan = None
        self.segplans: Dict[int, object] = {}    # segment -> SegmentPlan in force
        self.plan_delta0: Optional[float] = None
        self.prediction: Optional[Prediction] = None
        self.phase = 'idle'
        self.vertex = 0              # vertex of the current reconfiguration / settling
        self.segment = 0
        self.passed = -1             # highest vertex granted (the planner may pass it)
        self.delta_cmd = float(self.options.initial_delta)   # delta at rest (m)
        self.target = self.delta_cmd
        self.move: Optional[Move] = None
        self.arrival_ns: Optional[int] = None    # when the planner arrives at the vertex
        self.settled_n = 0
        self.future = None                       # the planner's latest chunk
        self.chunk_ns: Optional[int] = None      # receipt of the latest chunk
        self.want_grant: Optional[int] = None    # vertex to grant, when set
        self.fault: Optional[str] = None
        self.log: List[str] = []
        self.switches_done = 0
        self.reconfiguration_time_done = 0.0
        self.measured: Optional[Tuple[float, float]] = None
        self.measured_ns: Optional[int] = None
        self.planner_state: Optional[str] = None
        self.linked = True                       # something takes /task_trajectory (set_linked)
        self.want_hold = False                   # ask the planner to hold
        self.want_resume = False                 # ask the planner to resume (after reset)
        self.recovering = False                  # the settling is a reset's, not a vertex's
        self.dropped_samples = 0                 # samples past before any was forwarded
        self.forwarded_until_ns = -1             # the last sample time forwarded (ns)
        self.sent = Timeline(1, keep_ns=2_000_000_000)   # the delta forwarded, in effect
        self.dirty = False                       # delta changed: republish (republish())
        self.start_checked = False               # the first chunk checked (mid-run?)
        self.start_in_fault = False              # a start shown while in fault, to clear it
        self.fault_ns: Optional[int] = None      # when a watchdog raised the fault (ns)
        self.plan_request: Optional[PlanRequest] = None   # filed, not answered yet
        self._request_id = 0
        # verified answers by (strategy, start segment, delta): a plan depends on nothing
        # else for one trajectory, and a bench repeats the same few (cleared with it)
        self.plan_cache: 'collections.OrderedDict[tuple, PlanResult]' = \
            collections.OrderedDict()
        self._then: Optional[Tuple] = None       # what the answer is for
        self.fresh_wait: Optional[Tuple] = None  # a move waiting for a fresh reading
        self.approach_limits = approach or ApproachLimits()
        self.measured_q: Optional[np.ndarray] = None   # (4,) measured theta_1..3, delta
        self.held_q: Optional[np.ndarray] = None       # (4,) the end of what kinematics sent
        self.held_ns: Optional[int] = None             # ... and its time (ns)
        self.end_known = False          # kinematics' commanded end (or "none sent") came
        self.kinematics_fault = ''      # why kinematics holds on implausible feedback
        self.away: Optional[str] = None                # why nothing is forwarded between runs
        self.approach: Optional[Approach] = None       # the latest approach move
        self.approach_then: Optional[Tuple] = None     # what follows it

    def _now(self, now_ns: int) -> int:
        return self.clock() if self.clock is not None else now_ns

    # ------------------------------------------------------------------ configuration

    def request_strategy(self, name: str) -> Tuple[bool, str]:
        """Select a strategy: now if idle/done, else at the next safe point (a vertex)."""
        reason = check_strategy(name)
        if reason:
            return False, reason
        if self.phase in ('idle', 'done', 'fault'):
            old, self.strategy, self.pending = self.strategy, name, None
            self.plan = None
            msg = f'strategy {old} -> {name}'
            if self.trajectory is not None and self.phase != 'fault' and \
                    self.measured is not None:
                self._request_plan(0, self.delta_cmd)
            self.log.append(msg)
            return True, msg
        if name == self.strategy:
            self.pending = None
            return True, f'strategy stays {name}'
        self.pending = name
        msg = f'strategy change {self.strategy} -> {name} pending until the next vertex'
        self.log.append(msg)
        return True, msg

    def set_trajectory(self, trajectory) -> Tuple[bool, str]:
        """Take the planned trajectory (rebuilt from /planned_vertices); refused during a run."""
        if self.phase not in ('idle', 'done', 'fault'):
            return False, f'trajectory ignored: the manager is {self.phase}'
        self.trajectory = trajectory
        self.plan = None
        self.segplans = {}
        self.plan_cache.clear()
        if self.phase == 'fault':
            if _vertex(self.planner_state or 'idle')[0] not in ('idle', 'done'):
                return True, f'trajectory {trajectory.name!r} kept; still in fault ' \
                             f'({self.fault}): reset to recover'
            self.phase, self.fault = 'idle', None
        if self.measured is not None:
            self._request_plan(0, self.delta_cmd)
        if self.planner_state is not None and self.phase == 'idle':
            self.on_planner_state(self.planner_state, self.measured_ns or 0)
        return True, f'trajectory {trajectory.name!r} with {len(trajectory.segments)} segments'

    # ------------------------------------------------------------------ planning

    def _request_plan(self, start_segment: int, delta: float, then: Optional[Tuple] = None):
        """
        File a plan request from ``start_segment`` at ``delta`` (see :mod:`.planning`).

        It replaces any request not answered yet; ``then`` says what to do with the answer:
        None (keep it), ``('vertex', k)`` (go on at vertex k), ``('held', k, tau)`` (the
        reset of a hold in segment k).
        """
        same = self.plan_request is not None and \
            self.plan_request.problem.trajectory is self.trajectory and \
            (self.plan_request.strategy, self.plan_request.start_segment,
             self.plan_request.delta) == (self.strategy, start_segment, float(delta))
        if not same:
            self._request_id += 1
            self.problem = Problem(self.mech, self.trajectory, self.actuator, self.options)
            self.plan_request = PlanRequest(self._request_id, self.strategy, self.problem,
                                            start_segment, float(delta))
        self._then = then

    def cached_answer(self, req: PlanRequest) -> Optional[PlanResult]:
        """
        Return the verified answer to an earlier request equal to ``req``, or None.

        Equal: the same strategy, start segment and delta on the same trajectory (its
        mechanism, actuator and options are the executor's). The node hands it back through
        :meth:`plan_done`, as an answer of the worker; refusals are not kept.
        """
        hit = self.plan_cache.get(_plan_key(req))
        if hit is None or req.problem.trajectory is not self.trajectory:
            return None
        self.plan_cache.move_to_end(_plan_key(req))
        return dataclasses.replace(hit, request_id=req.request_id)

    def plan_done(self, result: PlanResult, now_ns: int):
        """Take the answer to :attr:`plan_request` (an answer to an older one is dropped)."""
        req = self.plan_request
        if req is None or result.request_id != req.request_id:
            return
        if not result.error and req.problem.trajectory is self.trajectory:
            self.plan_cache[_plan_key(req)] = result
            while len(self.plan_cache) > PLAN_CACHE_SIZE:
                self.plan_cache.popitem(last=False)
        self.plan_request, then, self._then = None, self._then, None
        if result.error:
            self.plan = None
            self._fault(f'plan refused: {result.error}')
            return
        k = req.start_segment
        awaited = then is not None and self.phase == 'planning' and self.vertex == then[1]
        if not awaited and (k > 0 or self.phase == 'fault'):
            # a replan the run no longer waits for (held, fault), or a plan from the start
            # that comes in a fault (cached: the start after it takes it from there); in a
            # fault no plan is installed that the delta forwarded would follow
            return
        self.plan = result.plan
        if k == 0:
            self.segplans = {}
        self.segplans.update({sp.index: sp for sp in result.plan.segments})
        if k == 0:
            self.plan_delta0 = req.delta
            self.prediction = result.prediction
            self.switches_done = 0
            self.reconfiguration_time_done = 0.0
        self.log.append(f'planned {req.strategy} from segment {k}: '
                        f'{result.plan.switches} switch(es), '
                        f'{result.plan.reconfiguration_time:.3f} s reconfiguring')
        if not awaited:
            return                                  # no longer waited for (held, fault)
        if then[0] == 'vertex' and self.arrival_ns is None:
            # held while planning: the plan waits for the arrival (the chunks show it)
            self.phase, self.segment = 'moving', then[1] - 1
            self.log.append(f'vertex {then[1]}: planned; the planner no longer arrives '
                            f'(held), reconfiguration postponed')
        elif then[0] == 'vertex':
            self._reconfigure_at(then[1], self.arrival_ns, now_ns)
        else:
            self._reset_held(then[1], then[2], now_ns)

    def plan_now(self, now_ns: int = 0):
        """Compute the filed request here and take it (tests, tools): no worker process."""
        if self.plan_request is not None:
            self.plan_done(compute(self.plan_request), now_ns)

    def _fault(self, reason: str, now_ns: Optional[int] = None):
        self.phase = 'fault'
        self.start_in_fault = False      # (a start seen during the fault clears it)
        self.fault = reason
        self.fault_ns = now_ns           # (a start that began before it does not clear it)
        self.want_grant = None
        self.want_resume = self.recovering = False
        self._then = None                        # an answer still to come is only kept
        self.fresh_wait = None
        self.approach_then = None                # (an approach under way goes on to its end)
        word = (self.planner_state or '').split(' ')[0]
        self.want_hold = word in ('running', 'holding', 'waiting_at_vertex')
        self.log.append(f'fault: {reason}')

    def check_watchdogs(self, now_ns: int):
        """Fault when the measured delta or the planner's trajectory is silent in a run."""
        if self.phase in ('approaching', 'reconfiguring', 'settling'):
            self._advance(now_ns)
        if self.phase == 'settling' and self.arrival_ns is not None and \
                (now_ns - max(self.arrival_ns, self.move.end_ns if self.move else 0)) * 1e-9 \
                > self.settle_timeout:
            self._fault(f'delta did not settle at {self.target:.5f} m within '
                        f'{self.settle_timeout:g} s at vertex {self.vertex}', now_ns)
            return
        if self.phase not in ('approaching', 'planning', 'reconfiguring', 'settling', 'moving'):
            self.watch_sent_from = None
            return
        for name, last, timeout in (('/joint_states', self.measured_ns, self.state_timeout),
                                    ('planner trajectory', self.chunk_ns, self.planner_timeout)):
            age = math.inf if last is None else (now_ns - last) * 1e-9
            if age > timeout:
                self._fault(f'no {name} for {age:.3f} s (timeout {timeout:g} s)', now_ns)
                return
        why = self._kinematics_lapse(now_ns)
        if why:
            self._fault(why, now_ns)

    def _kinematics_lapse(self, now_ns: int) -> Optional[str]:
        """
        Return why kinematics no longer sends what was forwarded, else None (during a run).

        Kinematics' ``~/commanded_end`` says where what it sent to the controller ends
        (:meth:`on_commanded_end`); normally that is the preview ahead of now. A sample
        forwarded for a time after that end which is ``kinematics_timeout`` past has not
        reached the controller, and the robot stands at that end: kinematics stopped (a
        stalled or killed process), refuses the trajectories, or has no controller. The
        forwarded samples are judged from the first watchdog tick of the run on.
        """
        if self.watch_sent_from is None:
            self.watch_sent_from = int(now_ns)
        start = self.watch_sent_from
        if self.held_ns is not None:
            start = max(start, self.held_ns + 1)
        due = now_ns - int(self.kinematics_timeout * 1e9)
        if due < start:
            return None
        t, _ = self.sent.window(start, due + 1)
        if not len(t):
            return None
        end = 'nothing yet' if self.held_ns is None else \
            f'up to t = {self.held_ns * 1e-9:.3f} s'
        return (f'kinematics sent {end} of what was forwarded for t = {int(t[0]) * 1e-9:.3f} '
                f's on, {(now_ns - int(t[0])) * 1e-9:.3f} s ago (kinematics_timeout '
                f'{self.kinematics_timeout:g} s): it stopped, refuses the trajectories or has '
                f'no controller, and the robot stands where its trajectory ended')

    def on_input_fault(self, reason: str, now_ns: int):
        """
        Fault on an input refused unread (an /ee_trajectory too large, or a flood of them).

        What the planner sends can no longer be trusted to arrive whole: the fault holds it;
        the reset is the usual one.
        """
        if self.phase != 'fault':
            self._fault(reason, now_ns)

    def on_kinematics_fault(self, reason: str):
        """
        Take kinematics' fault of the feedback (its latched ``~/fault``; '' when clear).

        Kinematics has stopped the robot and refuses every trajectory: the manager faults,
        which holds the planner; its reset is refused until kinematics' own reset cleared
        the fault (the measurements track the command again).
        """
        self.kinematics_fault = str(reason)
        if self.kinematics_fault and not (self.phase == 'fault' and
                                          self.fault.startswith('kinematics holds')):
            self._fault(f'kinematics holds: {self.kinematics_fault}')

    def planner_held(self, state: str):
        """Record the planner's answer to a hold request."""
        self.want_hold = False
        self.log.append(f'planner held after the fault: {state}')

    def reset(self, now_ns: int) -> Tuple[bool, str]:
        """
        Leave a fault (the ``~/reset`` service): the explicit restart after a fault.

        Refused unless the measured delta and the planner's trajectory are fresh, kinematics
        takes the task trajectories (:meth:`set_linked`: a manager just started may not be
        matched with it yet, and a move planned now would be under way when its first
        samples reach it), kinematics holds on no fault of the feedback
        (:meth:`on_kinematics_fault`) and the planner is not moving. Planner idle or done:
        the manager is idle (the next start plans). Waiting at vertex k: (re)plan from k
        with the delta commanded now (the one forwarded; the settling then waits for the
        measured one) and reconfigure there.
        Held in segment k: plan from k, move delta (pose held) to the plan's value at the
        held motion time if that move is safe, settle, then resume the planner.
        """
        if self.phase != 'fault':
            return False, f'not in fault: the manager is {self.phase}'
        for name, last, timeout in (('/joint_states', self.measured_ns, self.state_timeout),
                                    ('planner trajectory', self.chunk_ns, self.planner_timeout)):
            age = math.inf if last is None else (now_ns - last) * 1e-9
            if age > timeout:
                return False, f'cannot reset: no {name} for {age:.3f} s'
        if not self.linked:
            return False, 'cannot reset: no kinematics takes /task_trajectory yet'
        if not self._end_known():
            return False, 'cannot reset: no /kinematics/commanded_end yet'
        if self.kinematics_fault:
            return False, (f'cannot reset: kinematics holds ({self.kinematics_fault}); '
                           f'call /kinematics/reset first')
        word, k = _vertex(self.planner_state or '')
        if word in ('running', 'holding'):
            return False, f'cannot reset: the planner is {self.planner_state} (hold it first)'
        if self.trajectory is not None and not self._state_agrees(word, k):
            # a manager just started may have the planner's trajectory but not (all of) its
            # latched state history yet: a reset from an older state (idle, or none) would
            # leave it idle while the planner waits mid-run
            return False, (f'cannot reset: no planner state agrees with its trajectory yet '
                           f'(state {self.planner_state!r}, motion time '
                           f'{float(self.future.tau[-1]):.3f} s)')
        old = self.fault
        # from the delta commanded now (what was forwarded), where the actuator goes: the
        # measured one can lag (an actuator that was stuck, or still moving), and a plan from
        # it would start with a jump of the command (refused by kinematics' gate)
        self.delta_cmd = self.target = self.commanded_delta(now_ns)
        self.fault, self.plan, self.want_hold, self.move = None, None, False, None
        if word in ('idle', 'done', '') or self.trajectory is None:
            self.phase = 'idle' if word != 'done' else 'done'
            self.segplans = {}
            self.log.append(f'reset: fault cleared ({old}); start the trajectory')
            return True, 'fault cleared; start the trajectory'
        if word == 'waiting_at_vertex' and k is not None:
            self.phase, self.recovering = 'idle', False
            self.segplans = {j: sp for j, sp in self.segplans.items() if j < k}
            why = self._approach(self.trajectory.segments[k].pose_at(0.0), now_ns,
                                 ('vertex', k, True))
            if why:
                self._fault(why)
                return False, f'cannot reset: {why}'
            if self.phase != 'approaching':
                self._at_vertex(k, now_ns, now_ns, replan=True)
            self.want_resume = True                   # the planner was held at the fault
            self.log.append(f'reset: fault cleared ({old}); vertex {k} again')
            first = f'approaching vertex {k}, then ' if self.phase == 'approaching' else ''
            return True, f'fault cleared; {first}planning and reconfiguring at vertex {k}'
        if word == 'held' and k is not None and self.future is not None:
            tau = float(self.future.tau[-1])
            why = self._approach(self.future.pose[-1], now_ns, ('held', k, tau))
            if why:
                self._fault(why)
                return False, f'cannot reset: {why}'
            self.log.append(f'reset: fault cleared ({old}); planning from the held pose of '
                            f'segment {k}')
            if self.phase == 'approaching':
                return True, 'fault cleared; approaching the held pose, planning, then delta ' \
                             'to the plan at the held pose, then the planner resumes'
            self._plan_held(k, tau, now_ns)
            return True, 'fault cleared; planning, then delta to the plan at the held pose, ' \
                         'then the planner resumes'
        self._fault(old)
        return False, f'cannot reset with the planner {self.planner_state!r}'

    def commanded_delta(self, now_ns: int) -> float:
        """
        Return the delta forwarded for ``now_ns`` (m).

        Before any (a restarted manager): the end of what kinematics sent, else the measured.
        """
        at = self.sent.at(now_ns)
        if at is not None:
            return float(at[1][0])
        return float(self.held_q[3] if self.held_q is not None else self.measured[0])

    def _plan_held(self, k: int, tau: float, now_ns: int):
        """Plan from segment ``k`` for the reset of a hold at motion time ``tau``."""
        self.phase, self.vertex, self.segment, self.arrival_ns = 'planning', k, k, now_ns
        self._request_plan(k, self.delta_cmd, ('held', k, tau))

    # ------------------------------------------------------------------ approach

    def on_commanded_end(self, q, stamp_ns: int):
        """
        Take the end of what kinematics sent (its ``~/commanded_end``, (4,) rad and m).

        The controller holds it from ``stamp_ns`` on, once its trajectory runs out: an
        approach starts there, so that its first sample continues what the controller has.
        ``q`` None: kinematics has sent nothing yet (its first message), so the controller
        holds where it measures. Until one or the other came, a manager that has forwarded
        nothing forwards nothing between runs and refuses a reset: the latched topic, the
        link to kinematics and the measurement come in any order, the topic even seconds
        after the link.
        """
        self.end_known = True
        if q is None:
            return
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape == (4,) and np.all(np.isfinite(q)):
            self.held_q, self.held_ns = q.copy(), int(stamp_ns)
            if self.sent.end_ns() is None and self.phase in ('idle', 'done', 'fault') and \
                    self.measured is not None:
                # a manager just started, nothing forwarded yet: delta is commanded where
                # the controller holds it, not where it is measured (within the actuator's
                # error), so that the first samples forwarded continue what it has
                self.delta_cmd = self.target = float(q[3])

    def _end_known(self) -> bool:
        """Whether the manager knows where the controller holds (or has forwarded)."""
        return self.end_known or self.sent.end_ns() is not None

    def _standing_delta(self) -> float:
        """Return delta (m) where the controller holds it, else the measured one."""
        return float(self.held_q[3]) if self.held_q is not None else float(self.measured[0])

    def _stands_away(self, t_ns: int, pose, delta: float) -> Optional[str]:
        """
        Return why a sample at ``t_ns`` would jump from where the robot stands, else None.

        Where it stands: the end of what the controller has, once that has run out by
        ``t_ns`` (before, kinematics' gate judges the join with what is in effect), or the
        measured positions when nothing was sent; within ``start_tolerance``.
        """
        if self.held_q is not None:
            if self.held_ns is None or self.held_ns >= t_ns:
                return None
            ref, what = self.held_q, 'where the controller holds'
        elif self.measured_q is not None:
            ref, what = self.measured_q, 'the measured positions'
        else:
            return None
        theta, reach = self.mech.inverse_kinematics(np.asarray(pose, dtype=float), delta)
        if not np.all(reach):
            return f'the pose {np.round(pose, 5).tolist()} is unreachable'
        gap = _joint_gap(ref, np.concatenate([theta, [delta]]))
        tol = np.asarray(self.approach_limits.start_tolerance)
        if np.all(gap <= tol):
            return None
        j = int(np.argmax(gap / tol))
        return f"the planner's pose is {gap[j]:.5f} ({JOINT_NAMES[j]}) from {what}"

    def _approach(self, pose, now_ns: int, then: Tuple) -> Optional[str]:
        """
        Start the approach move to ``pose`` (3,) at the commanded delta, if one is needed.

        From the end of what the controller has (then the measured positions must be within
        ``start_tolerance`` of it), or, with nothing sent yet, from the measured positions
        (then none is needed within ``start_tolerance`` of the target: the first command
        bridges it, as the controller does from its state). Returns why there is no safe
        approach, else None; ``phase`` is 'approaching' when one started, and ``then`` says
        what follows its end (:meth:`_approached`). Without any joint positions (tests of
        delta alone) there is none.
        """
        lim = self.approach_limits
        theta, reach = self.mech.inverse_kinematics(np.asarray(pose, dtype=float),
                                                    self.delta_cmd)
        if not np.all(reach):
            return f'no approach: the pose {np.round(pose, 5).tolist()} is unreachable at ' \
                   f'delta {self.delta_cmd:.5f} m'
        target = np.concatenate([theta, [self.delta_cmd]])
        tol = np.asarray(lim.start_tolerance, dtype=float)
        meas = self.measured_q
        if self.held_q is not None:
            start, source = self.held_q, 'the end of what the controller has'
            if _joint_gap(start, target).max() <= 1e-9:
                return None
            off = _joint_gap(meas, start) if meas is not None else np.zeros(4)
            if (off > tol).any():
                j = int(np.argmax(off > tol))
                return f'no approach: {JOINT_NAMES[j]} is measured at {meas[j]:.5f}, not where ' \
                       f'the controller holds it ({start[j]:.5f}; start tolerance {tol[j]:g})'
        elif meas is not None:
            start, source = meas, 'the measured positions'
            if (_joint_gap(meas, target) <= tol).all():
                return None
        else:
            return None
        problem = self.problem
        if problem is None or problem.trajectory is not self.trajectory:
            problem = Problem(self.mech, self.trajectory, self.actuator, self.options)
        t0 = grid_ceil(self._now(now_ns) + self.lead_ns, self.dt_ns)
        try:
            move = plan_approach(self.mech, start, pose, self.delta_cmd, t0, lim,
                                 problem.feasible_gamma, problem.sign,
                                 self.mech.prismatic[0].stroke, self.dt_ns)
        except ApproachError as exc:
            return f'no safe approach: {exc}'
        self.approach, self.approach_then = move, then
        self.phase, self.vertex, self.move, self.dirty = 'approaching', then[1], None, True
        gap = move.end - move.start
        self.log.append(f'approach from {source}: {math.hypot(gap[0], gap[1]) * 1e3:.1f} mm, '
                        f'{math.degrees(gap[2]):.2f} deg, delta {gap[3] * 1e3:.2f} mm in '
                        f'{move.duration:.3f} s (min |det A| {move.min_abs_det:.3g})')
        return None

    def _approached(self, now_ns: int):
        """After the approach: what it came before (a vertex, or the reset of a hold)."""
        then, self.approach_then = self.approach_then, None
        self.log.append(f'approach done (vertex {then[1]})' if then[0] == 'vertex' else
                        f'approach done (the held pose of segment {then[1]})')
        if then[0] == 'vertex':
            self.phase = 'idle'
            self._at_vertex(then[1], now_ns, now_ns, replan=then[2])
        else:
            self._plan_held(then[1], then[2], now_ns)

    def _reset_held(self, k: int, tau: float, now_ns: int):
        """After the reset's plan: move delta (pose held) to the plan at the held pose."""
        seg = self.trajectory.segments[k]
        t = min(max(tau - seg.t0, 0.0), seg.duration)
        target = float(self.segplans[k].delta_at(t)[0])
        pose = seg.pose_at(t)
        if not self.problem.move_is_safe(pose[:2], pose[2], pose[2], self.delta_cmd, target):
            self._fault(f'reset refused: moving delta {self.delta_cmd:.5f} -> {target:.5f} m '
                        f'at the held pose crosses |det A| < {self.options.det_hard}')
            return
        if self._wait_fresh(('held', k, tau), now_ns):
            return
        self.recovering = True
        self._start_move(target, tau, now_ns, now_ns)
        self.log.append(f'reset: delta {self.delta_cmd:.5f} -> {target:.5f} m at the held '
                        f'pose of segment {k}, then resume')

    # ------------------------------------------------------------------ events

    def on_planner_state(self, state: str, now_ns: int):
        """React to the planner's state string (a start, the end, the run it finds)."""
        self.planner_state = state
        word, k = _vertex(state)
        if self.phase == 'fault':
            self.start_in_fault = word == 'waiting_at_vertex' and k == 0
        if self.phase == 'fault' and word in ('holding', 'held'):
            self.want_hold = False
        if word == 'idle':
            if self.phase == 'done':
                self.phase = 'idle'
            return
        if word == 'done':
            if self.phase == 'moving' and self.trajectory is not None and \
                    len(self.trajectory.segments) - 1 in self.segplans:
                self._end_delta()               # (the end never showed in a chunk)
            if self.phase != 'fault':
                self.phase = 'done'
            self._apply_pending('end of the run')
            return
        if self.phase == 'fault' and self.start_in_fault and self.trajectory is not None:
            if not self._chunk_at_start():
                # a state of the topic's history, replayed to a late subscriber (the
                # planner is elsewhere), or a start whose first chunk is still to come:
                # judged again when the next chunk comes (on_chunk)
                return
            self.start_in_fault = False
            if self.fault_ns is not None and int(self.future.t_ns[0]) < self.fault_ns:
                # a start made before the fault, read only after it (a stalled manager's
                # queue): the fault is the news, and it holds until a reset or a new start
                self.log.append(f'a start from before the fault does not clear it: '
                                f'{self.fault}')
                return
            self.log.append(f'fault cleared by a new start: {self.fault}')
            self.phase, self.fault, self.plan, self.segplans = 'idle', None, None, {}
        if self.phase == 'fault' or self.trajectory is None or self.measured is None:
            return
        if word == 'waiting_at_vertex' and k == 0 and self.phase in ('idle', 'done'):
            if not self._chunk_at_start():
                # a state of the topic's history, replayed to a just started manager (the
                # planner may be anywhere: its first chunk shows where), or a start whose
                # chunk is still to come: judged again when the chunk comes (on_chunk);
                # nothing is planned or moved on a state alone
                return
            if not self.linked:               # what it sent would go nowhere: wait (set_linked)
                why = 'the start waits: nothing subscribes to /task_trajectory'
                if not self.log or self.log[-1] != why:
                    self.log.append(why)
                return
            self.passed = -1
            why = self._approach(self.trajectory.segments[0].pose_at(0.0), now_ns,
                                 ('vertex', 0, False))
            if why:
                self._fault(f'start refused: {why}')
            elif self.phase != 'approaching':
                self._at_vertex(0, now_ns, now_ns)

    def set_linked(self, linked: bool, now_ns: int):
        """
        Say whether anything subscribes to the task trajectories (kinematics).

        A run does not start while nothing does: its reconfiguration and its first chunks
        would go nowhere, and then the settling times out. A start that waited for the link
        goes on when it comes. The node asks the graph between runs and while the link is
        missing (after a restart, it may come during a fault); during a run kinematics' own
        watchdogs and the settle timeout cover a kinematics that disappears.
        """
        was, self.linked = self.linked, bool(linked)
        if self.linked and not was and self.planner_state is not None:
            self.on_planner_state(self.planner_state, now_ns)

    def _at_vertex(self, k: int, arrival_ns: int, now_ns: int, replan: bool = False):
        """Act on the arrival at vertex ``k`` at ``arrival_ns``: reconfigure or settle."""
        if k == 0:
            self._apply_pending('the start')
        elif k - 1 in self.segplans and not replan:   # where segment k - 1 leaves delta
            self.delta_cmd = float(self.segplans[k - 1].delta_at(
                self.trajectory.durations[k - 1])[0])    # (a reset keeps the commanded one)
        changed = self._apply_pending(f'vertex {k}')
        stale = k == 0 and (self.plan is None or self.plan_delta0 != self.delta_cmd)
        self.vertex = self.segment = k
        self.arrival_ns = arrival_ns
        if replan or stale or changed or k not in self.segplans:
            self.phase, self.move = 'planning', None   # delta waits at rest for the plan
            self._request_plan(k, self.delta_cmd, ('vertex', k))
            return
        self._reconfigure_at(k, arrival_ns, now_ns)

    def _reconfigure_at(self, k: int, arrival_ns: int, now_ns: int):
        """With the plan of vertex ``k``: schedule its reconfiguration, or settle."""
        sp = self.segplans[k]
        self.vertex = self.segment = k
        self.target = sp.delta_start
        tau = float(self.trajectory.vertex_times[k])
        if sp.reconfiguration is not None and abs(sp.delta_start - self.delta_cmd) > 0.0:
            if self._wait_fresh(('vertex', k), now_ns):
                return
            self._start_move(sp.delta_start, tau, arrival_ns, now_ns)
            self.log.append(f'vertex {k}: reconfiguring delta {self.delta_cmd:.5f} -> '
                            f'{sp.delta_start:.5f} m in {self.move.profile.duration:.3f} s')
            if not sp.reconfiguration.initial:
                self.switches_done += 1
                self.reconfiguration_time_done += self.move.profile.duration
        else:
            self.move = None
            self._settling(arrival_ns)

    def _wait_fresh(self, then: Tuple, now_ns: int) -> bool:
        """
        Whether a move of delta must wait for a fresh reading first (then ``then`` follows).

        The watchdog (:meth:`check_watchdogs`) runs on a timer, which a loaded machine
        delays: a move found in a chunk or a plan answered meanwhile must not start from a
        reading older than ``state_timeout``. It waits at rest (phase ``planning``) for the
        next reading (:meth:`on_measured`), which comes at once if only this process
        stalled with readings queued; if none comes, the watchdog faults.
        """
        age = math.inf if self.measured_ns is None else (now_ns - self.measured_ns) * 1e-9
        if age <= self.state_timeout:
            return False
        self.phase, self.move, self.fresh_wait = 'planning', None, then
        where = f'vertex {then[1]}' if then[0] == 'vertex' else \
            f'the held pose of segment {then[1]}'
        self.log.append(f'{where}: the last /joint_states is {age:.3f} s old (timeout '
                        f'{self.state_timeout:g} s); delta waits for a fresh one')
        return True

    def _fresh_reading(self, now_ns: int):
        """Go on with the move that waited for a fresh reading (:meth:`_wait_fresh`)."""
        then, self.fresh_wait = self.fresh_wait, None
        if self.phase != 'planning' or self.vertex != then[1] or self.plan_request is not None:
            return                             # overtaken (a fault, a hold, a new plan)
        if then[0] == 'held':
            self._reset_held(then[1], then[2], now_ns)
        elif self.arrival_ns is None:         # held while it waited: as a late plan answer
            self.phase, self.segment = 'moving', then[1] - 1
            self.log.append(f'vertex {then[1]}: the planner no longer arrives (held), '
                            f'reconfiguration postponed')
        else:
            self._reconfigure_at(then[1], self.arrival_ns, now_ns)

    def _start_move(self, end: float, tau: float, arrival_ns: int, now_ns: int):
        """
        Schedule the rest-to-rest move of delta from the commanded value to ``end`` (m).

        It starts when the planner arrives (``arrival_ns``), but never before ``lead_ns``
        after now (read after the planning): the trajectory that carries it must reach the
        actuators before it starts.
        """
        start = max(arrival_ns, grid_ceil(self._now(now_ns) + self.lead_ns, self.dt_ns))
        self.move = Move(self.actuator.move(self.delta_cmd, end), tau, start)
        self.dirty = True
        self.target = float(end)
        self.arrival_ns = arrival_ns
        self.phase = 'reconfiguring'

    def _settling(self, arrival_ns: int):
        self.phase = 'settling'
        self.settled_n = 0
        self.arrival_ns = arrival_ns

    def _advance(self, now_ns: int):
        """Go on after an approach, and from reconfiguring to settling, once it has ended."""
        if self.phase == 'approaching' and now_ns >= self.approach.end_ns:
            self._approached(now_ns)
        if self.phase == 'reconfiguring' and now_ns >= self.move.end_ns:
            self.delta_cmd = self.move.profile.end
            self._settling(self.arrival_ns)

    def _moving(self, k: int):
        self.phase = 'moving'
        self.segment = k
        self.want_grant = None
        self.move = None
        self._pregrant()

    def _pregrant(self):
        """
        Ask to grant the first vertex not granted yet, if delta passes it without a stop.

        Called while moving, after each grant: the vertices that need no reconfiguration
        are granted in a chain, as early as possible, so the planner's committed future
        (its preview) never shows a wait at a vertex that delta runs through: delta could
        not stop there within its acceleration limit.
        """
        nxt = self.passed + 1
        if self.phase != 'moving' or self.trajectory is None or \
                nxt >= len(self.trajectory.segments) or nxt <= self.segment:
            return
        sp, sn = self.segplans.get(nxt - 1), self.segplans.get(nxt)
        if sp is None or sn is None:
            return
        if sn.reconfiguration is not None and abs(sn.delta_start - sp.knot_delta[-1]) > 0.0:
            return                                   # the manager reconfigures there
        at_rest = abs(float(sp.knot_velocity[-1])) <= 1e-9
        if self.pending is not None and at_rest:
            return                                   # the change takes effect at vertex nxt
        self.want_grant = nxt

    def on_chunk(self, chunk, now_ns: int) -> Optional[TaskChunk]:
        """
        Take a piece of the planner's trajectory; return it with its delta, if any.

        The samples already past at ``now_ns`` are left out (counted in
        ``dropped_samples``); nothing is returned before the first measured delta.
        """
        back = _went_back(self.future, chunk, now_ns)
        self.future = chunk
        self.chunk_ns = now_ns
        if self.trajectory is None or self.measured is None or len(chunk.t_ns) == 0:
            return None
        first, self.start_checked = not self.start_checked, True
        if first and self.phase != 'fault' and self._mid_run(chunk):
            # the planner's state topic replays its history to a late subscriber; the first
            # chunk (never replayed) shows where the planner really is
            self._fault(f'the manager started during a run (planner at motion time '
                        f'{float(chunk.tau[0]):.3f} s, {self.planner_state}); reset to '
                        f'recover')
            # not this manager's run: no plan of its own applies; delta stays where the
            # controller holds it (else as measured)
            self.segplans, self.plan = {}, None
            self.delta_cmd = self.target = self._standing_delta()
        elif (self.phase == 'fault' and self.start_in_fault) or (
                self.phase in ('idle', 'done') and
                _vertex(self.planner_state or '') == ('waiting_at_vertex', 0)):
            self.on_planner_state(self.planner_state, now_ns)   # a start that waited for it
        self._follow(chunk, now_ns, back)
        return self.task(now_ns)

    def _chunk_at_start(self) -> bool:
        """
        Whether the planner's latest chunk begins at the start (motion time 0).

        The chunks, never replayed, show where the planner is: a fault is cleared by a new
        start only when the state and the chunk agree.
        """
        c = self.future
        return c is not None and len(c.tau) > 0 and float(c.tau[0]) <= VERTEX_EPS

    def _end_delta(self):
        """Command delta where the last segment's plan leaves it (the run's end)."""
        n = len(self.trajectory.segments)
        self.delta_cmd = self.target = float(self.segplans[n - 1].delta_at(
            self.trajectory.durations[n - 1])[0])

    def _state_agrees(self, word: str, k: Optional[int]) -> bool:
        """
        Whether the planner's state (``word``, vertex ``k``) is where its latest chunk ends.

        The chunks are never replayed and show where the planner is; its state, latched,
        may still be an older one of its history. (Only for the states a reset acts on.)
        """
        tau = float(self.future.tau[-1])
        tv = self.trajectory.vertex_times
        if word == 'idle':
            return tau <= VERTEX_EPS
        if word == 'done':
            return tau >= float(tv[-1]) - VERTEX_EPS
        if k is None or not 0 <= k < len(self.trajectory.segments):
            return False
        if word == 'waiting_at_vertex':
            return abs(tau - float(tv[k])) <= VERTEX_EPS
        if word == 'held':
            return float(tv[k]) - VERTEX_EPS <= tau <= float(tv[k + 1]) + VERTEX_EPS
        return False

    def _mid_run(self, chunk) -> bool:
        """Whether a chunk is in the middle of a run (neither at the start nor at the end)."""
        total = float(self.trajectory.vertex_times[-1])
        tau = chunk.tau
        return bool(np.any((tau > VERTEX_EPS) & (tau < total - VERTEX_EPS)))

    def _follow(self, chunk, now_ns: int, back: bool = False):
        """
        Follow the planner along ``chunk``: pre-grant vertices, find its next arrival.

        ``back``: the chunk starts at a motion time before the one in effect now.
        """
        self._advance(now_ns)
        if self.phase == 'fault':
            return
        tv = self.trajectory.vertex_times
        n = len(self.trajectory.segments)
        if self.phase == 'moving' and back:
            # the planner's motion time went back: the next run's start, come before this
            # run's 'done' state (the topics arrive in any order, after a stall too); the
            # run is over, delta stays where its plan leaves it
            if n - 1 in self.segplans:
                self._end_delta()
            self.phase = 'done'
            self.log.append('the next start came before the end of the run: done')
        if self.phase in ('idle', 'done') and np.any(chunk.tau <= VERTEX_EPS):
            self.passed = -1                  # a start ahead: vertex 0 is not passed yet
        if self.phase == 'moving' and n - 1 in self.segplans and \
                np.any(chunk.tau >= tv[n] - VERTEX_EPS):
            # the end ahead (whatever segment the splice shows now): delta stays where the
            # last segment leaves it
            self._end_delta()
        v = self.passed + 1
        if self.phase == 'moving':
            # the segment the planner runs at the splice of a request sent now
            splice = grid_ceil(now_ns + self.lead_ns, self.dt_ns)
            i = min(int(np.searchsorted(chunk.t_ns, splice)), len(chunk.t_ns) - 1)
            tau = float(chunk.tau[i])
            k = int(np.clip(np.searchsorted(tv, tau + VERTEX_EPS, side='right') - 1, 0, n - 1))
            if v < n and abs(tau - tv[v]) <= VERTEX_EPS:
                k = v - 1                                 # waiting there, not running
            if k > self.segment:
                self._moving(k)
        if v < 1 or v >= n:
            return
        at = np.nonzero(chunk.tau >= tv[v] - VERTEX_EPS)[0]
        arrival = int(chunk.t_ns[at[0]]) if at.size else None
        if self.phase == 'moving' and (self.segment != v - 1 or self.want_grant == v):
            return                        # not there yet, or the vertex will be passed
        if self.phase == 'moving' and arrival is not None:
            self._at_vertex(v, arrival, now_ns)
        elif self.phase in ('planning', 'reconfiguring', 'settling') and self.vertex == v and \
                not self.recovering:
            # a move already sent downstream goes on; one not sent yet may be moved
            not_started = self.move is None or \
                self.move.t0_ns >= grid_ceil(now_ns + self.lead_ns, self.dt_ns)
            if arrival is None and self.phase == 'planning':
                self.arrival_ns = None              # the answer waits for the arrival
            elif arrival is None and not_started:
                self.log.append(f'vertex {v}: the planner no longer arrives (held); '
                                f'reconfiguration postponed')
                if self.move is not None and not self.segplans[v].reconfiguration.initial:
                    self.switches_done -= 1
                    self.reconfiguration_time_done -= self.move.profile.duration
                self.phase, self.move, self.arrival_ns = 'moving', None, None
                self.segment = v - 1
                self.dirty = True
            elif arrival is not None and not_started and arrival != self.arrival_ns:
                self.arrival_ns = arrival
                if self.move is not None:
                    self.move.t0_ns = max(arrival, grid_ceil(now_ns + self.lead_ns,
                                                             self.dt_ns))
                    self.dirty = True

    def delta_of(self, t_ns: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """
        Return delta (n,) for samples at absolute times ``t_ns`` and motion times ``tau``.

        Running samples: the plan of their segment at their motion time. Samples at a vertex
        not passed yet: the plan's value before it, then the scheduled move. Between runs
        (idle, done): the commanded delta, where the last run left it.
        """
        tau = np.asarray(tau, dtype=float)
        delta = np.full(tau.shape, self.delta_cmd)
        if self.trajectory is None or self.phase in ('idle', 'done'):
            return delta                      # at rest between runs (a new plan is not used)
        tv = self.trajectory.vertex_times
        n = len(self.trajectory.segments)
        seg = np.clip(np.searchsorted(tv, tau + VERTEX_EPS, side='right') - 1, 0, n - 1)
        at_vertex = np.abs(tau - tv[seg]) <= VERTEX_EPS
        before = at_vertex & (seg > self.passed)          # waiting: the value before it
        seg = np.where(before, seg - 1, seg)
        local = tau - tv[np.maximum(seg, 0)]
        for k in np.unique(seg):
            sp = self.segplans.get(int(k))
            if sp is None:
                continue
            m = seg == k
            delta[m] = sp.delta_at(local[m])[0]
        delta[seg < 0] = self.delta_cmd
        if self.phase == 'fault' or (self.phase != 'moving' and self.vertex == 0):
            # the end (done) of the run before: where it left delta, whatever plan came since
            # (a strategy changed after it, answered while the next start is on its way);
            # at a later vertex the end ahead is this run's, the plan's
            delta[tau >= tv[n] - VERTEX_EPS] = self.delta_cmd
        if self.phase in ('planning', 'reconfiguring', 'settling') and not self.recovering:
            # at the vertex being worked on: the commanded delta (after a reset the one in
            # effect), then the move
            here = np.abs(tau - tv[self.vertex]) <= VERTEX_EPS
            delta[here] = self.delta_cmd
        if self.move is not None:
            m = np.abs(tau - self.move.tau) <= VERTEX_EPS
            delta[m] = self.move.at(np.asarray(t_ns)[m])
        return delta

    def task(self, now_ns: int, own: bool = False) -> Optional[TaskChunk]:
        """
        Return the samples of the planner's latest chunk after ``now_ns``, with their delta.

        None if nothing is left, and while kinematics is away (:meth:`set_linked`).
        Forwarded (``own`` false), the samples already past that no earlier chunk forwarded
        (once one was) are counted in ``dropped_samples``: the chunks overlap (each
        covers the preview horizon), so the past head of a late chunk was forwarded before;
        republished after a change of the manager's own (``own``), they are the ones sent
        before.
        """
        c = self.future
        if c is None or self.measured is None or not self.linked:
            return None                   # (nothing goes out while kinematics is away)
        self.dirty = False
        keep = c.t_ns > now_ns
        if not own and self.forwarded_until_ns >= 0:     # (before the first: nothing owed)
            lost = ~keep & (c.t_ns > self.forwarded_until_ns)
            n = int(np.count_nonzero(lost))
            if n:
                self.dropped_samples += n
                self.log.append(f'{n} samples past before they were forwarded: a chunk '
                                f'{(now_ns - int(c.t_ns[0])) * 1e-6:.1f} ms after its first '
                                f'sample, {(int(c.t_ns[0]) - self.forwarded_until_ns) * 1e-6:.1f}'
                                f' ms after the last one forwarded ({self.state})')
        if not keep.any():
            return None
        t, tau, pose = c.t_ns[keep], c.tau[keep], c.pose[keep]
        n = self._followable(tau)
        if n == 0:
            return None
        t, tau, pose = t[:n], tau[:n], pose[:n]
        self.forwarded_until_ns = max(self.forwarded_until_ns, int(t[-1]))
        delta = self.delta_of(t, tau)
        if self.phase in ('idle', 'done', 'fault'):
            # not running: nothing that would jump from where the robot stands (the first
            # bring-up away from the start, a stop short of the vertex the planner waits
            # at); the start, or the reset, approaches it. A manager just started waits
            # for where the controller holds (on_commanded_end): not the measured
            # positions, which are within the actuators' resolution of it
            if not self._end_known():
                return None
            away = self._stands_away(int(t[0]), pose[0], float(delta[0]))
            if away and away != self.away:
                self.log.append(f'nothing forwarded while {self.phase}: {away}; a start or '
                                f'a reset approaches it')
            self.away = away
            if away:
                return None
        a = self.approach
        if a is not None:
            # the approach's own poses (the planner waits, or is held, meanwhile); it goes
            # on to its end whatever comes (a fault): it is slow, checked, and stops at rest
            m = (t < a.end_ns) | (self.phase == 'approaching')
            if m.any():
                pose = pose.copy()
                pose[m], delta[m] = a.at(t[m])
        self.sent.add(t, delta)
        return TaskChunk(t, pose, delta)

    def _followable(self, tau: np.ndarray) -> int:
        """
        Return how many of these samples (motion times ``tau``) delta can follow.

        All, but a wait at a vertex not granted yet that delta runs through (its segment
        before ends in motion: the vertex is granted in advance, ``_pregrant``): delta
        cannot stop there, so the samples from the arrival on wait for the planner's next
        chunk, which passes the vertex. A chunk that the planner publishes at the grant of
        the vertex before shows that wait when its preview reaches past the next vertex.
        """
        v = max(self.passed + 1, 1)       # the planner cannot go past its first wait
        if self.trajectory is None or self.phase in ('idle', 'done', 'fault') or \
                v >= len(self.trajectory.segments):
            return len(tau)
        sp = self.segplans.get(v - 1)
        if sp is None or abs(float(sp.knot_velocity[-1])) <= 1e-9:
            return len(tau)                   # delta stops there: the wait is followable
        at = np.flatnonzero(np.abs(tau - self.trajectory.vertex_times[v]) <= VERTEX_EPS)
        return int(at[0]) if len(at) else len(tau)

    def republish(self, now_ns: int) -> Optional[TaskChunk]:
        """Return the replacement to publish after a change of delta's schedule, if any."""
        return self.task(now_ns, own=True) if self.dirty else None

    def on_measured(self, delta: float, velocity: float, now_ns: int, positions=None):
        """
        Take a measured delta (from /joint_states); may ask to grant the vertex.

        ``positions`` (4,): theta_1..3 (rad) and delta (m) of the same message, for the
        approach moves.
        """
        if positions is not None:
            self.measured_q = np.asarray(positions, dtype=float).reshape(4)
        if self.measured is None and self.phase in ('idle', 'done'):
            if self.held_q is not None:       # command what the controller holds
                self.delta_cmd = self.target = float(self.held_q[3])
                self.log.append(f'delta {self.delta_cmd:.5f} m where the controller holds it '
                                f'taken as the commanded one (measured {delta:.5f} m)')
            else:                             # (nothing sent yet) command what the robot has
                self.delta_cmd = self.target = float(delta)
                self.log.append(f'measured delta {delta:.5f} m taken as the commanded one')
            self.measured, self.measured_ns = (delta, velocity), now_ns
            if self.trajectory is not None and self.phase == 'idle':
                self._request_plan(0, self.delta_cmd)
            if self.planner_state is not None:        # a start that waited for it
                self.on_planner_state(self.planner_state, now_ns)
        self.measured = (delta, velocity)
        self.measured_ns = now_ns
        if self.fresh_wait is not None:
            self._fresh_reading(now_ns)
        self._advance(now_ns)
        if self.phase != 'settling' or self.arrival_ns is None or now_ns < self.arrival_ns:
            return
        if abs(delta - self.target) <= self.settle_tol and abs(velocity) <= self.settle_vel_tol:
            self.settled_n += 1
        else:
            self.settled_n = 0
        if self.settled_n < self.settle_count:
            return
        if self.recovering:
            if not self.want_resume:
                self.want_resume = True
                self.log.append(f'reset: delta settled at {self.target:.5f} m; resuming the '
                                f'planner in segment {self.vertex}')
        elif self.want_grant is None:
            self.want_grant = self.vertex

    def resumed(self):
        """Record that the planner resumed after a reset."""
        self.want_resume = False
        if self.recovering:
            self.recovering = False
            self.passed = max(self.passed, self.vertex)
            self._moving(self.vertex)
            self.log.append(f'reset: planner resumed; segment {self.vertex} goes on')

    def grant_kind(self) -> Optional[str]:
        """Return 'continue' (grant the vertex waited at) or 'pass' (in advance) for want_grant."""
        if self.want_grant is None:
            return None
        return 'continue' if self.phase == 'settling' and self.want_grant == self.vertex \
            else 'pass'

    def granted_ok(self, vertex: int):
        """Record that the planner granted ``vertex``."""
        self.passed = max(self.passed, vertex)
        if self.want_grant == vertex:
            self.want_grant = None
        if self.phase == 'settling' and vertex == self.vertex:
            self.log.append(f'vertex {vertex}: delta settled at {self.target:.5f} m; '
                            f'segment {vertex} starts')
            self._moving(vertex)
        elif self.want_grant is None:
            self._pregrant()                 # the chain of vertices passed without a stop

    def grant_unanswered(self, vertex: int, timeout: float):
        """Fault: the planner did not answer the grant of ``vertex`` in ``timeout`` s."""
        if self.phase != 'fault':
            self._fault(f'the planner did not answer the grant of vertex {vertex} within '
                        f'{timeout:g} s')

    def grant_failed(self, vertex: int, message: str):
        """
        Record a refused grant; never ask again at once (no retry loop).

        Already granted, or a continue refused because segment ``vertex`` already runs (an
        answer that came late): granted. A grant in advance refused (the planner already
        stops at the vertex, inside its lead): the vertex is handled on arrival, from the
        chunks, as one that needs a stop.
        """
        self.log.append(f'grant of vertex {vertex} refused: {message}')
        if 'already granted' in message or f'is running {vertex}' in message:
            self.granted_ok(vertex)
        elif self.want_grant == vertex:
            self.want_grant = None

    # ------------------------------------------------------------------ reporting

    def _apply_pending(self, where: str) -> bool:
        if self.pending is None:
            return False
        old, self.strategy, self.pending = self.strategy, self.pending, None
        self.log.append(f'strategy {old} -> {self.strategy} at {where}')
        self.plan = None
        return True

    @property
    def state(self) -> str:
        """Return the state string of /redundancy_manager/state."""
        if self.phase in ('approaching', 'planning', 'reconfiguring', 'settling'):
            head = f'{self.phase} {self.vertex}'
        elif self.phase == 'moving':
            head = f'moving {self.segment}'
        elif self.phase == 'fault':
            head = f'fault {self.fault}'
        elif self.trajectory is None:
            head = 'waiting_for_trajectory'
        elif not self.linked and self.phase in ('idle', 'done'):
            head = 'waiting_for_kinematics'
        else:
            head = self.phase
        tail = f' strategy={self.strategy}'
        if self.pending:
            tail += f' pending={self.pending}'
        return head + tail if self.phase != 'fault' else f'{head} |{tail}'
