"""
The redundancy manager's plan executor: runs a strategy's plan against the planner's stream.

Inputs are events (the planner's state, a tick of its motion clock, a measured delta); the
outputs are delta commands, requests to grant a vertex (``/trajectory_planner/continue``),
the manager's state string and log lines. Nothing here spins or touches ROS.

Protocol (see docs/nodes.md): the planner waits at every vertex k that is not granted.

* At a wait the executor (re)plans from segment k if there is no plan, the run starts
  (k = 0) or a strategy change is pending (the change takes effect there), with the
  commanded delta as the current one. A reconfiguration of the plan at k is commanded as the
  time-optimal rest-to-rest move, sampled at the stamps of the planner's clock ticks (the pose
  is held exactly meanwhile) from the first tick stamped after the plan was ready (``clock``,
  the receipt times' now, is taken to the stamps' time base by the smallest recent
  difference between a tick's receipt and its stamp: the ticks queued while the manager was
  busy, planning or stalled, hold delta at rest); then the
  executor waits until the measured delta has settled within ``settle_tol`` (and
  ``settle_vel_tol``) on ``settle_count`` consecutive measurements, and only then asks to
  grant vertex k.
* While segment k runs, the delta of a continuous plan is commanded at every clock tick from
  the plan's profile at the tick's motion time (times the clock's rate for the velocity). If
  segment k + 1 starts without a reconfiguration, vertex k + 1 is granted in advance, so the
  planner passes it without a pause (a continuous delta keeps moving through it); a pending
  strategy change withholds that grant when delta is at rest at the vertex, so that the
  change takes effect there.

Faults (``phase == 'fault'``, with the reason): a plan refused, delta not settled within
``settle_timeout``, no measured delta for ``state_timeout`` or no clock tick for
``clock_timeout`` during a run, or the manager started while the planner was in the middle
of a run. A fault asks to hold the planner (``want_hold``) and commands nothing new; it is
left by a new start (the planner waiting at vertex 0) or by :meth:`PlanExecutor.reset`
(``~/reset``): with the planner held in segment k, delta is moved (pose held) to the plan's
value at the held motion time, settles, and then the planner is resumed (``want_resume``).
No delta is commanded before the first measured delta, which becomes the commanded one.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, List, Optional, Tuple

import numpy as np

from ..actuator import RestToRestMove
from ..strategies import (get_strategy, Problem, simulate, StrategyError, StrategyOptions,
                          verify_plan)

#: strategies the node suite refuses, with the reason
OFFLINE_ONLY = {
    'discrete_orientation': 'discrete_orientation changes the end-effector orientation at the '
                            'vertices, which the planner does not stream; it is offline-only '
                            '(rrr_redundancy.strategies.run)',
}

KEEPALIVE_S = 0.1


@dataclasses.dataclass
class DeltaCommand:
    """A delta setpoint to publish."""

    delta: float
    velocity: float
    stamp_ns: int


@dataclasses.dataclass
class Prediction:
    """Offline prediction of a plan (strategies.simulate)."""

    switches: int
    reconfiguration_time: float
    max_dxy: float
    max_dphi: float
    min_abs_det_a: float


def check_strategy(name: str) -> Optional[str]:
    """Return why a strategy name is refused by the node suite, or None."""
    if name in OFFLINE_ONLY:
        return OFFLINE_ONLY[name]
    try:
        get_strategy(name)
    except ValueError as exc:
        return str(exc)
    return None


#: how fast the estimate of the clock ticks' offset may rise (s per s of stamps)
OFFSET_RISE = 1e-3


class PlanExecutor:
    """State machine of the redundancy manager (idle, reconfiguring, settling, moving...)."""

    def __init__(self, mechanism, actuator, strategy: str = 'discrete',
                 options: Optional[StrategyOptions] = None, settle_tol: float = 1e-4,
                 settle_vel_tol: float = 5e-3, settle_count: int = 3,
                 settle_timeout: float = 5.0, state_timeout: float = 0.5,
                 clock_timeout: float = 0.5, clock: Optional[Callable[[], int]] = None):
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
        self.clock_timeout = clock_timeout
        self.trajectory = None
        self.problem = None
        self.plan = None
        self.plan_delta0: Optional[float] = None
        self.prediction: Optional[Prediction] = None
        self.phase = 'idle'
        self.vertex = 0              # vertex of the current reconfiguration / settling
        self.segment = 0
        self.delta_cmd = float(self.options.initial_delta)
        self.vel_cmd = 0.0
        self.target = self.delta_cmd
        self.move: Optional[RestToRestMove] = None
        self.move_t0: Optional[int] = None
        self.move_not_before: Optional[int] = None  # the move starts at a tick stamped later
        self.clock = clock                        # now (ns) of the receipt times, or None
        self.settled_n = 0
        self.settle_t0: Optional[int] = None
        self.last_stamp: Optional[int] = None
        self.last_publish: Optional[int] = None
        self.want_grant: Optional[int] = None   # vertex to grant, when set
        self.granted = -1
        self.fault: Optional[str] = None
        self.log: List[str] = []
        self.switches_done = 0
        self.reconfiguration_time_done = 0.0
        self.measured: Optional[Tuple[float, float]] = None
        self.measured_ns: Optional[int] = None
        self.clock_ns: Optional[int] = None       # receipt time of the last clock tick
        # receipt minus stamp of the clock ticks, at least (the clock offset and the latency):
        # the running minimum, rising by OFFSET_RISE to follow a changed offset
        self.offset_ns: Optional[int] = None
        self.t_motion = 0.0                       # motion time of the last clock tick
        self.planner_state: Optional[str] = None
        self.want_hold = False                    # ask the planner to hold
        self.want_resume = False                  # ask the planner to resume (after reset)
        self.recovering = False                   # the settling is a reset's, not a vertex's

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
            if self.trajectory is not None and self.phase != 'fault':
                self._plan(0, self.delta_cmd)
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
        if self.phase == 'fault':
            if (self.planner_state or 'idle').split(' ')[0] not in ('idle', 'done'):
                return True, f'trajectory {trajectory.name!r} kept; still in fault ' \
                             f'({self.fault}): reset to recover'
            self.phase, self.fault = 'idle', None
        self._plan(0, self.delta_cmd)
        if self.planner_state is not None and self.phase == 'idle':
            self.on_planner_state(self.planner_state, self.last_stamp or 0)   # already waiting
        return True, f'trajectory {trajectory.name!r} with {len(trajectory.segments)} segments'

    # ------------------------------------------------------------------ planning

    def _plan(self, start_segment: int, current: float) -> bool:
        self.problem = Problem(self.mech, self.trajectory, self.actuator, self.options)
        try:
            self.plan = get_strategy(self.strategy).plan(self.problem, start_segment, current)
            verify_plan(self.problem, self.plan, current)   # from delta, feasible, limits
        except (StrategyError, ValueError) as exc:
            self.plan = None
            self._fault(f'plan refused: {exc}')
            return False
        if start_segment == 0:
            self.plan_delta0 = current
            self.prediction = self._predict()
            self.switches_done = 0
            self.reconfiguration_time_done = 0.0
        self.log.append(f'planned {self.strategy} from segment {start_segment}: '
                        f'{self.plan.switches} switch(es), '
                        f'{self.plan.reconfiguration_time:.3f} s reconfiguring')
        return True

    def _predict(self) -> Prediction:
        tl = simulate(self.problem, self.plan, redundant=get_strategy(self.strategy).redundant)
        with np.errstate(invalid='ignore'):
            det = np.abs(tl.det_a)
        return Prediction(self.plan.switches, self.plan.reconfiguration_time,
                          float(np.max(tl.dxy)), float(np.max(tl.dphi)),
                          float(np.nanmin(det)) if np.any(np.isfinite(det)) else math.nan)

    def _segment_plan(self, k: int):
        if self.plan is None:
            return None
        for sp in self.plan.segments:
            if sp.index == k:
                return sp
        return None

    def _fault(self, reason: str):
        self.phase = 'fault'
        self.fault = reason
        self.want_grant = None
        self.want_resume = self.recovering = False
        word = (self.planner_state or '').split(' ')[0]
        self.want_hold = word in ('running', 'holding', 'waiting_at_vertex')
        self.log.append(f'fault: {reason}')

    def check_watchdogs(self, now_ns: int):
        """Fault when the measured delta or the planner's clock is silent during a run."""
        if self.phase not in ('reconfiguring', 'settling', 'moving'):
            return
        for name, last, timeout in (('/joint_states', self.measured_ns, self.state_timeout),
                                    ('the planner clock', self.clock_ns, self.clock_timeout)):
            age = math.inf if last is None else (now_ns - last) * 1e-9
            if age > timeout:
                self._fault(f'no {name} for {age:.3f} s (timeout {timeout:g} s)')
                return

    def planner_held(self, state: str):
        """Record the planner's answer to a hold request."""
        self.want_hold = False
        self.log.append(f'planner held after the fault: {state}')

    def reset(self, now_ns: int) -> Tuple[bool, str]:
        """
        Leave a fault (the ``~/reset`` service): the explicit restart after a fault.

        Refused unless the measured delta and the planner's clock are fresh and the planner
        is not moving. Planner idle or done: the manager is idle (the next start plans).
        Waiting at vertex k: (re)plan from k with the measured delta and reconfigure there.
        Held in segment k: plan from k, move delta (pose held) to the plan's value at the
        held motion time if that move is safe, settle, then resume the planner.
        """
        if self.phase != 'fault':
            return False, f'not in fault: the manager is {self.phase}'
        for name, last, timeout in (('/joint_states', self.measured_ns, self.state_timeout),
                                    ('the planner clock', self.clock_ns, self.clock_timeout)):
            age = math.inf if last is None else (now_ns - last) * 1e-9
            if age > timeout:
                return False, f'cannot reset: no {name} for {age:.3f} s'
        word, _, arg = (self.planner_state or '').partition(' ')
        k = int(arg) if arg.strip().isdigit() else None
        if word in ('running', 'holding'):
            return False, f'cannot reset: the planner is {self.planner_state} (hold it first)'
        old = self.fault
        self.delta_cmd = self.target = float(self.measured[0])
        self.vel_cmd = 0.0
        self.fault, self.plan, self.want_hold = None, None, False
        if word in ('idle', 'done', '') or self.trajectory is None:
            self.phase = 'idle' if word != 'done' else 'done'
            self.log.append(f'reset: fault cleared ({old}); start the trajectory')
            return True, 'fault cleared; start the trajectory'
        if word == 'waiting_at_vertex' and k is not None:
            self.phase = 'idle'
            self.recovering = False
            self._at_vertex(k, now_ns, replan=True)
            if self.phase == 'fault':
                return False, f'reset refused: {self.fault}'
            self.want_resume = True                   # the planner was held at the fault
            self.log.append(f'reset: fault cleared ({old}); vertex {k} again')
            return True, f'fault cleared; reconfiguring at vertex {k}'
        if word == 'held' and k is not None:
            if not self._plan(k, self.delta_cmd):
                return False, f'reset refused: {self.fault}'
            sp = self._segment_plan(k)
            seg = self.trajectory.segments[k]
            t = min(max(self.t_motion - seg.t0, 0.0), seg.duration)
            target = float(sp.delta_at(t)[0])
            pose = seg.pose_at(t)
            if not self.problem.move_is_safe(pose[:2], pose[2], pose[2], self.delta_cmd,
                                             target):
                self._fault(f'reset refused: moving delta {self.delta_cmd:.5f} -> '
                            f'{target:.5f} m at the held pose crosses |det A| < '
                            f'{self.options.det_hard}')
                return False, self.fault
            self.vertex = self.segment = k
            self.target = target
            self.recovering = True
            if abs(target - self.delta_cmd) > 0.0:
                self._start_move(target)
            else:
                self._settling(now_ns)
            self.log.append(f'reset: fault cleared ({old}); delta {self.delta_cmd:.5f} -> '
                            f'{target:.5f} m at the held pose of segment {k}, then resume')
            return True, f'fault cleared; delta to {target:.5f} m, then the planner resumes'
        self._fault(old)
        return False, f'cannot reset with the planner {self.planner_state!r}'

    # ------------------------------------------------------------------ events

    def on_planner_state(self, state: str, now_ns: int):
        """React to the planner's state string."""
        first = self.planner_state is None
        self.planner_state = state
        word, _, arg = state.partition(' ')
        k = int(arg) if arg.strip().lstrip('-').isdigit() else None
        if first and (word in ('running', 'holding', 'held') or
                      (word == 'waiting_at_vertex' and k != 0)):
            self._fault(f'the manager started during a run (planner {state}); reset to '
                        f'recover')
            return
        if self.phase == 'fault' and word in ('holding', 'held'):
            self.want_hold = False
        if word == 'idle':
            if self.phase in ('done',):
                self.phase = 'idle'
            return
        if word == 'done':
            if self.phase != 'fault':
                self.phase = 'done'
            self._apply_pending('end of the run')
            return
        if self.phase == 'fault' and word == 'waiting_at_vertex' and k == 0 and \
                self.trajectory is not None:
            self.log.append(f'fault cleared by a new start: {self.fault}')
            self.phase, self.fault, self.plan = 'idle', None, None
        if self.phase == 'fault' or self.trajectory is None:
            return
        if self.measured is None:
            return                  # no run before the actual delta is known (on_measured)
        if word == 'waiting_at_vertex' and k is not None:
            self._at_vertex(k, now_ns)
        elif word in ('running', 'holding', 'held') and k is not None:
            if self.phase == 'settling' and k == self.vertex and self.want_grant == k:
                self.granted_ok(k)                   # granted (its answer may be lost)
            elif self.phase in ('moving', 'idle', 'done') or k != self.segment:
                self._moving(k)

    def _apply_pending(self, where: str) -> bool:
        if self.pending is None:
            return False
        old, self.strategy, self.pending = self.strategy, self.pending, None
        self.log.append(f'strategy {old} -> {self.strategy} at {where}')
        self.plan = None
        return True

    def _at_vertex(self, k: int, now_ns: int, replan: bool = False):
        if self.phase in ('reconfiguring', 'settling') and self.vertex == k:
            return                                   # repeated state message
        if self.phase == 'moving' and self.segment == k and self.granted >= k:
            return                                   # a late message of a granted wait
        if k == 0:
            self._apply_pending('the start')
            self.granted = -1
        changed = self._apply_pending(f'vertex {k}')
        stale = k == 0 and (self.plan is None or self.plan_delta0 != self.delta_cmd)
        if replan or stale or changed or self.plan is None or self._segment_plan(k) is None:
            if not self._plan(k, self.delta_cmd):
                return
        sp = self._segment_plan(k)
        self.vertex = self.segment = k
        self.vel_cmd = 0.0
        rec = sp.reconfiguration
        self.target = sp.delta_start
        if rec is not None and abs(sp.delta_start - self.delta_cmd) > 0.0:
            self._start_move(sp.delta_start)
            self.log.append(f'vertex {k}: reconfiguring delta {self.delta_cmd:.5f} -> '
                            f'{sp.delta_start:.5f} m in {self.move.duration:.3f} s')
            if not rec.initial:
                self.switches_done += 1
                self.reconfiguration_time_done += self.move.duration
        else:
            self._settling(now_ns)

    def _start_move(self, end: float):
        """
        Command the rest-to-rest move of delta from the commanded value to ``end`` (m).

        The move starts at the first clock tick stamped at or after now (``clock``, read after
        the planning, minus the ticks' offset: in the stamps' time base whatever the offset
        between the two clocks, and whatever the queue of ticks not yet taken): the ticks
        queued meanwhile are answered with delta at rest, so delta never starts moving with
        setpoints that are already late (the kinematics node would see them arrive in a
        burst, faster than the move, and the settling would be timed in their stamps).
        """
        self.move = self.actuator.move(self.delta_cmd, end)
        self.move_t0 = None
        self.move_not_before = None
        if self.clock is not None and self.offset_ns is not None:
            self.move_not_before = self.clock() - self.offset_ns
        self.phase = 'reconfiguring'

    def _settling(self, now_ns: Optional[int]):
        self.phase = 'settling'
        self.move = None
        self.settled_n = 0
        self.settle_t0 = now_ns

    def _moving(self, k: int):
        self.phase = 'moving'
        self.segment = k
        self.want_grant = None
        nxt = k + 1
        if self.trajectory is None or nxt >= len(self.trajectory.segments) or self.granted >= nxt:
            return
        sp, sn = self._segment_plan(k), self._segment_plan(nxt)
        if sp is None or sn is None:
            return
        if sn.reconfiguration is not None and abs(sn.delta_start - sp.knot_delta[-1]) > 0.0:
            return                                   # the manager reconfigures there
        at_rest = abs(float(sp.knot_velocity[-1])) <= 1e-9
        if self.pending is not None and at_rest:
            return                                   # the change takes effect at vertex k + 1
        self.want_grant = nxt

    def on_clock(self, stamp_ns: int, t_motion: float, segment: int, rate: float,
                 state: Optional[str] = None,
                 receipt_ns: Optional[int] = None) -> Optional[DeltaCommand]:
        """
        Return the delta to command at a tick of the planner's motion clock, if any.

        ``state`` is the planner's state at the tick: a change is taken as a state event first
        (the tick may arrive before the state message).
        """
        if receipt_ns is not None:
            off = receipt_ns - stamp_ns
            rise = 0 if self.last_stamp is None else \
                int(max(stamp_ns - self.last_stamp, 0) * OFFSET_RISE)
            self.offset_ns = off if self.offset_ns is None else min(self.offset_ns + rise, off)
        self.last_stamp = stamp_ns
        self.clock_ns = stamp_ns if receipt_ns is None else receipt_ns
        self.t_motion = t_motion
        if state is not None and state != self.planner_state:
            self.on_planner_state(state, stamp_ns)
        if self.measured is None:
            return None                       # the actual delta is not known yet
        cmd = None
        if self.phase == 'reconfiguring':
            if self.move_t0 is None and (self.move_not_before is None or
                                         stamp_ns >= self.move_not_before):
                self.move_t0 = stamp_ns
            tau = -1.0 if self.move_t0 is None else (stamp_ns - self.move_t0) * 1e-9
            if tau >= self.move.duration:
                self.delta_cmd, self.vel_cmd = self.move.end, 0.0
                self._settling(stamp_ns)
            elif tau >= 0.0:
                d, v, _ = self.move.at(tau)
                self.delta_cmd, self.vel_cmd = float(d), float(v)
            cmd = DeltaCommand(self.delta_cmd, self.vel_cmd, stamp_ns)
        elif self.phase == 'moving' and segment == self.segment:
            sp = self._segment_plan(segment)
            if sp is not None and not sp.constant:
                seg = self.trajectory.segments[segment]
                d, v = sp.delta_at(t_motion - seg.t0)
                self.delta_cmd, self.vel_cmd = float(d), float(v) * rate
                cmd = DeltaCommand(self.delta_cmd, self.vel_cmd, stamp_ns)
        if self.phase == 'settling':
            cmd = DeltaCommand(self.delta_cmd, 0.0, stamp_ns)    # held at every tick
        if self.phase == 'settling' and self.settle_t0 is not None and \
                (stamp_ns - self.settle_t0) * 1e-9 > self.settle_timeout:
            self._fault(f'delta did not settle at {self.target:.5f} m within '
                        f'{self.settle_timeout:g} s at vertex {self.vertex}')
        if cmd is None and (self.last_publish is None or
                            (stamp_ns - self.last_publish) * 1e-9 >= KEEPALIVE_S):
            cmd = DeltaCommand(self.delta_cmd, self.vel_cmd, stamp_ns)
        if cmd is not None:
            self.last_publish = stamp_ns
        return cmd

    def keepalive(self, now_ns: int) -> Optional[DeltaCommand]:
        """
        Return the held delta when the planner's clock is silent (no tick for 0.5 s).

        While ticks arrive, :meth:`on_clock` keeps the setpoint alive with the ticks' stamps;
        this one (stamped with ``now_ns``) only covers a missing planner.
        """
        if self.measured is None:
            return None                       # the actual delta is not known yet
        if self.last_stamp is not None and (now_ns - self.last_stamp) * 1e-9 < 0.5:
            return None
        if self.last_publish is None or (now_ns - self.last_publish) * 1e-9 >= KEEPALIVE_S:
            self.last_publish = now_ns
            return DeltaCommand(self.delta_cmd, 0.0, now_ns)
        return None

    def on_measured(self, delta: float, velocity: float, now_ns: Optional[int] = None):
        """Take a measured delta (from /joint_states); may ask to grant the vertex."""
        if self.measured is None and self.phase in ('idle', 'done'):
            self.delta_cmd = self.target = float(delta)   # command what the robot has
            self.log.append(f'measured delta {delta:.5f} m taken as the commanded one')
            self.measured, self.measured_ns = (delta, velocity), now_ns
            if self.trajectory is not None and self.phase == 'idle':
                self._plan(0, self.delta_cmd)
            if self.planner_state is not None:        # a start that waited for it
                self.on_planner_state(self.planner_state, now_ns or 0)
        self.measured = (delta, velocity)
        self.measured_ns = now_ns
        if self.phase != 'settling':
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
        self.granted = max(self.granted, vertex)
        if self.want_grant == vertex:
            self.want_grant = None
        if self.phase == 'settling' and vertex == self.vertex:
            self.log.append(f'vertex {vertex}: delta settled at {self.target:.5f} m; '
                            f'segment {vertex} starts')
            self._moving(vertex)

    def grant_failed(self, vertex: int, message: str):
        """Record a refused grant (it is retried on the next event if still wanted)."""
        self.log.append(f'grant of vertex {vertex} refused: {message}')
        if 'already granted' in message:
            self.granted_ok(vertex)
        elif self.phase == 'moving':
            self.want_grant = None              # the planner waits at the vertex then

    # ------------------------------------------------------------------ reporting

    @property
    def state(self) -> str:
        """Return the state string of /redundancy_manager/state."""
        if self.phase in ('reconfiguring', 'settling'):
            head = f'{self.phase} {self.vertex}'
        elif self.phase == 'moving':
            head = f'moving {self.segment}'
        elif self.phase == 'fault':
            head = f'fault {self.fault}'
        elif self.trajectory is None:
            head = 'waiting_for_trajectory'
        else:
            head = self.phase
        tail = f' strategy={self.strategy}'
        if self.pending:
            tail += f' pending={self.pending}'
        return head + tail if self.phase != 'fault' else f'{head} |{tail}'
