"""
An event simulation of the node suite's data plane, in simulated time and without ROS.

The real pieces, :class:`~rrr_redundancy.runtime.planner.PlannerCore` (the planner),
:class:`~rrr_redundancy.runtime.executor.PlanExecutor` (the manager) and
:class:`~rrr_redundancy.runtime.trajectory_gate.TrajectoryGate` (kinematics' checks), are
wired as the nodes wire them, and every message between them is delivered after a random
delay, in order per topic as DDS delivers one writer's samples, while the topics overtake
each other. The mock follows what kinematics accepted exactly, and reads it back quantized
at the mock driver's resolution. A run can kill the manager
and start a new one, which gets the latched topics again (the trajectory, the planner's
state history, kinematics' commanded end) in a random order, each input matched with its
publisher at its own time, as discovery does.

It searches the orders of events that the multi-process tests meet only now and then (the
restarted-manager test failed in 1 of 10 fresh-clone CI runs from one of them): a seed is
an order, and a run reports every join kinematics refused. The delays of a message path
stay below the command lead (``lead_ns``), so a refusal is a defect of the logic: a path
slower than the lead is a late trajectory, which the gate refuses by design
(``benchmarks/bench_nodes.py`` counts those).

Simplified: the planner's watch on the manager holds after ``manager_timeout`` of silence
only; kinematics stops smoothly on a refusal and when what it has ends in motion, and
sends nothing further (what the controller would receive is the gate's timeline); planning
takes a random time but is computed at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import heapq
import itertools
import random
from typing import Callable, List, Optional, Tuple

import numpy as np

from ..runtime.executor import compute, PlanExecutor
from ..runtime.mock import RESOLUTION
from ..runtime.planner import PlannerCore
from ..runtime.timeline import Timeline
from ..runtime.trajectory_gate import smooth_stop, TrajectoryGate

MS = 1_000_000
#: the latched topics a new manager receives again, in a random order
#: (what a restarted manager's subscription gets from before discovery matched it with the
#: publisher: the history of these, nothing of MANAGER_VOLATILE)
LATCHED = ('trajectory', 'planner_state', 'commanded_end')
MANAGER_VOLATILE = ('ee_trajectory', 'joint_states')


@dataclass
class Delays:
    """
    Message delays (ns): uniform in [0, ``base``), else a stall in ``stall``.

    The defaults keep a path of two messages (the planner's chunk to the manager, and on
    to kinematics) within the 45 ms lead; beyond it a trajectory is late.
    """

    base: int = 5 * MS
    stall_p: float = 0.1                   #: the chance of a stall of a message
    stall: Tuple[int, int] = (5 * MS, 20 * MS)
    plan: Tuple[int, int] = (3 * MS, 40 * MS)    #: the planning worker's answer
    #: a restarted manager matched with kinematics, and each of its inputs with its
    #: publisher: at once, else in ``discovery``
    discovery_p: float = 0.5
    discovery: Tuple[int, int] = (0, 800 * MS)

    def match(self, rng: random.Random) -> int:
        """Return when discovery matches a new process with another (ns from its start)."""
        if rng.random() >= self.discovery_p:
            return rng.randint(0, self.base - 1)
        return rng.randint(*self.discovery)

    def draw(self, rng: random.Random) -> int:
        """Return one message delay (ns)."""
        if rng.random() < self.stall_p:
            return rng.randint(*self.stall)
        return rng.randint(0, self.base - 1)


@dataclass
class Outcome:
    """What a simulated run did."""

    refusals: List[Tuple[int, str]] = field(default_factory=list)  #: (time ns, reason)
    #: the largest change (rad, m) of the commands in effect from the new manager's fault to
    #: its reset (nothing may move)
    moved_in_fault: float = 0.0
    manager_log: List[str] = field(default_factory=list)          #: the last manager's
    planner_state: str = ''
    manager_phase: str = ''
    reset_ns: Optional[int] = None
    end_ns: int = 0


class SuiteSim:
    """
    The planner, a manager, kinematics' gate and a perfect mock, in simulated time.

    ``mechanism``, ``actuator``, ``trajectory``: as the nodes load them; ``seed`` draws the
    delays; ``strategy`` the manager's. Times are ns from 0.
    """

    def __init__(self, mechanism, actuator, trajectory, seed: int, strategy='discrete',
                 delays: Delays = None, lead_ns=45 * MS, horizon_ns=600 * MS,
                 publish_period_ns=200 * MS, settle_timeout=1.0, manager_timeout_ns=500 * MS):
        self.mech, self.act, self.traj = mechanism, actuator, trajectory
        self.rng = random.Random(seed)
        self.delays = delays or Delays()
        self.strategy = strategy
        self.lead_ns, self.period_ns = int(lead_ns), int(publish_period_ns)
        self.settle_timeout = settle_timeout
        self.manager_timeout_ns = int(manager_timeout_ns)
        self.core = PlannerCore(trajectory, lead_ns=lead_ns, horizon_ns=horizon_ns)
        self.gate = TrajectoryGate(mechanism)
        pose0 = np.asarray(trajectory.segments[0].pose_at(0.0), dtype=float)
        theta, _ = mechanism.inverse_kinematics(pose0, 0.0)
        q0 = np.concatenate([theta, [0.0]])
        self.gate.published.add(np.array([0, MS], dtype=np.int64), np.vstack([q0, q0]))
        self._mock_q = q0
        self.commands = Timeline(4)            # every sample kinematics accepted, in effect
        self.commands.add(np.array([0], dtype=np.int64), q0[None])
        self.now = 0
        self.out = Outcome()
        self._queue: list = []
        self._seq = itertools.count()
        self._last: dict = {}                  # topic -> latest delivery time
        self._matched: dict = {}               # topic -> when the manager's reader matched
        self._states: List[str] = []           # the planner's latched state history
        self._state: Optional[str] = None
        self._next_publish = 0
        self._stopped = False                  # kinematics stopped (once per episode)
        self._hold_at: Optional[int] = None
        self.ex: Optional[PlanExecutor] = None
        self._gen = 0                          # the manager alive (0: none)
        self._managers = 0                     # the managers started

    # ------------------------------------------------------------------ plumbing

    def at(self, t_ns: int, fn: Callable, *args):
        """Call ``fn(*args)`` at ``t_ns``."""
        heapq.heappush(self._queue, (int(t_ns), next(self._seq), fn, args))

    def _send(self, topic: str, fn: Callable, *args):
        t = max(self.now + self.delays.draw(self.rng), self._last.get(topic, -1) + 1)
        matched = self._matched.get(topic)
        if matched is not None and t < matched:
            if topic in MANAGER_VOLATILE:
                return                         # a volatile sample before the match: lost
            t = matched + self.delays.draw(self.rng)
        self._last[topic] = t
        self.at(t, fn, *args)

    def run_until(self, t_ns: int, stop: Callable[[], bool] = lambda: False):
        """Process the events up to ``t_ns``, or until ``stop()`` or a refusal."""
        while self._queue and self._queue[0][0] <= t_ns:
            t, _, fn, args = heapq.heappop(self._queue)
            self.now = t
            fn(*args)
            if self.out.refusals or stop():
                return
        self.now = t_ns

    # ------------------------------------------------------------------ the planner

    def start(self):
        """Start the periodic pieces (the planner, kinematics, the mock) and a manager."""
        self.new_manager()
        for fn in (self._planner_tick, self._kinematics_tick, self._mock_tick):
            self.at(self.now, fn)

    def command(self, result):
        """Publish the planner's replacement and state after an accepted command."""
        if result[0]:
            self._planner_publish()
            self._planner_state()
        return result

    def _planner_publish(self):
        c = self.core.chunk(self.now)
        if len(c.t_ns):
            self._next_publish = self.now + self.period_ns
            self._send('ee_trajectory', self._manager_chunk, c, self._gen)

    def _planner_state(self):
        state = self.core.state_at(self.now)
        if state != self._state:
            self._state = state
            self._states = (self._states + [state])[-10:]
            self._send('planner_state', self._manager_state, state, self._gen)

    def _planner_tick(self):
        if self.now >= self._next_publish:
            self._planner_publish()
        self._planner_state()
        if self._hold_at is not None and self.now >= self._hold_at:
            self._hold_at = None
            if self.core.phase_ahead(self.now) not in ('idle', 'done'):
                self.command(self.core.hold(True, self.now))
        self.at(self.now + 10 * MS, self._planner_tick)

    def _planner_hold(self, flag: bool, gen: int):
        res = self.command(self.core.hold(flag, self.now))
        self._send('hold_answer', self._manager_hold_answer, flag, res, gen)

    def _planner_grant(self, kind: str, vertex: int, gen: int):
        res = self.command(self.core.continue_(self.now) if kind == 'continue'
                           else self.core.pass_next(self.now))
        self._send('grant_answer', self._manager_grant_answer, vertex, res, gen)

    # ------------------------------------------------------------------ kinematics, mock

    def _kinematics_task(self, task):
        keep = task.t_ns > self.now
        if not keep.any():
            return
        res = self.gate.check(task.t_ns[keep], task.pose[keep], task.delta[keep])
        if not res.ok:
            self.out.refusals.append((self.now, res.reason))
            self._stop()
            return
        self._stopped = False
        self.commands.add(res.t_ns, res.q)
        self._send_end()

    def _stop(self):
        if self._stopped:
            return
        self._stopped = True
        st = smooth_stop(self.gate.published, self.now + self.lead_ns, 0.2,
                         a_max=self.gate.a_max)
        if st is not None:
            self.gate.published.add(*st)
            self.commands.add(*st)
            self._send_end()

    def _send_end(self):
        pub = self.gate.published
        self._send('commanded_end', self._manager_end, pub.values[-1].copy(),
                   int(pub.t_ns[-1]))

    def _kinematics_tick(self):
        pub = self.gate.published
        end = pub.end_ns()
        if not self._stopped and end - self.now < 80 * MS:
            _, q = pub.window(end - 2 * MS, end + 1)
            if len(q) >= 2 and (q[-1] != q[-2]).any():
                self._stop()                     # it would end in motion
        self.at(self.now + 10 * MS, self._kinematics_tick)

    def _mock_tick(self):
        cur = self.gate.published.at(self.now)
        if cur is not None:           # (else it stands where it was)
            self._mock_q = cur[1].copy()
        r = np.asarray(RESOLUTION)
        self._send('joint_states', self._manager_joints, np.round(self._mock_q / r) * r,
                   self._gen)
        self.at(self.now + 10 * MS, self._mock_tick)

    # ------------------------------------------------------------------ the manager

    def new_manager(self):
        """
        Start a manager process: it gets the latched topics again, in a random order.

        A restarted one is matched with each publisher at its own time (discovery pairs
        the endpoints one by one): a latched topic's history comes then, and a volatile
        topic's samples from before are lost.
        """
        self._gen += 1
        self._managers += 1
        gen = self._gen
        if self._managers > 1:
            self._matched = {topic: self.now + self.delays.match(self.rng)
                             for topic in LATCHED + MANAGER_VOLATILE}
        self.ex = PlanExecutor(self.mech, self.act, self.strategy,
                               settle_timeout=self.settle_timeout, lead_ns=self.lead_ns,
                               clock=lambda: self.now)
        self._asked = None
        self._hold_flight = self._grant_flight = False
        self.ex.set_linked(False, self.now)     # until discovery matches it with kinematics
        self.at(self.now + self.delays.match(self.rng), self._manager_linked, gen)
        order = list(LATCHED)
        self.rng.shuffle(order)
        for what in order:
            if what == 'trajectory':
                self._send('trajectory', self._manager_trajectory, gen)
            elif what == 'planner_state':
                for state in self._states:
                    self._send('planner_state', self._manager_state, state, gen)
            else:
                self._send_end()
        self.at(self.now + 50 * MS, self._manager_timer, gen)

    def kill_manager(self):
        """Kill the manager: nothing reaches it or comes from it; the planner holds later."""
        self._gen = 0
        self._hold_at = self.now + self.manager_timeout_ns

    def reset(self) -> Tuple[bool, str]:
        """Call the manager's ``~/reset``."""
        ok, msg = self.ex.reset(self.now)
        self.out.reset_ns = self.now
        self._after()
        return ok, msg

    def _alive(self, gen: int) -> bool:
        return gen == self._gen and gen != 0

    def _manager_linked(self, gen):
        if self._alive(gen):
            self.ex.set_linked(True, self.now)
            self._after()

    def _manager_trajectory(self, gen):
        if self._alive(gen):
            self.ex.set_trajectory(self.traj)
            self._after()

    def _manager_chunk(self, chunk, gen):
        if self._alive(gen):
            self._forward(self.ex.on_chunk(chunk, self.now))
            self._after()

    def _manager_state(self, state, gen):
        if self._alive(gen):
            self.ex.on_planner_state(state, self.now)
            self._after()

    def _manager_joints(self, q, gen):
        if self._alive(gen):
            self.ex.on_measured(float(q[3]), 0.0, self.now, positions=q)
            if self.ex.want_grant is not None or self.ex.want_resume or self.ex.dirty:
                self._after()

    def _manager_end(self, q, stamp_ns):
        if self._gen:
            self.ex.on_commanded_end(q, stamp_ns)

    def _manager_timer(self, gen):
        if self._alive(gen):
            self.ex.check_watchdogs(self.now)
            self._after()
            self.at(self.now + 50 * MS, self._manager_timer, gen)

    def _manager_plan(self, result, gen):
        if self._alive(gen):
            self.ex.plan_done(result, self.now)
            self._after()

    def _manager_hold_answer(self, flag, res, gen):
        if not self._alive(gen):
            return
        self._hold_flight = False
        ok, msg = res
        if flag and (ok or 'already held' in msg or 'cannot hold' in msg):
            self.ex.planner_held(msg)
        elif not flag and (ok or 'not held' in msg):
            self.ex.resumed()
        self._after()

    def _manager_grant_answer(self, vertex, res, gen):
        if not self._alive(gen):
            return
        self._grant_flight = False
        ok, msg = res
        if ok:
            self.ex.granted_ok(vertex)
        else:
            self.ex.grant_failed(vertex, msg)
        self._after()

    def _forward(self, task):
        if task is not None and len(task.t_ns):
            self._send('task_trajectory', self._kinematics_task, task)

    def _after(self):
        """Do what the node does after an event: plans, republish, hold and grant requests."""
        ex, gen = self.ex, self._gen
        req = ex.plan_request
        if req is not None and req.request_id != self._asked:
            self._asked = req.request_id
            answer = ex.cached_answer(req) or compute(req)
            self.at(self.now + self.rng.randint(*self.delays.plan), self._manager_plan,
                    answer, gen)
        self._forward(ex.republish(self.now))
        if (ex.want_hold or ex.want_resume) and not self._hold_flight:
            self._hold_flight = True
            self._send('hold', self._planner_hold, bool(ex.want_hold), gen)
        if ex.want_grant is not None and not self._grant_flight:
            self._grant_flight = True
            self._send('grant', self._planner_grant, ex.grant_kind(), ex.want_grant, gen)

    # ------------------------------------------------------------------ the outcome

    def outcome(self) -> Outcome:
        """Return what the run did (the refusals, the states and the manager's log)."""
        self.out.planner_state = self.core.state_at(self.now)
        self.out.manager_phase = self.ex.phase
        self.out.manager_log = list(self.ex.log)
        self.out.end_ns = self.now
        return self.out


def restarted_mid_run(mechanism, actuator, trajectory, seed: int, **kw) -> Outcome:
    """
    Simulate ``test_manager_restarted_mid_run`` for one order of events; return the outcome.

    Start; kill the manager 0 to 600 ms into segment 1 (the planner goes on, waits at
    vertex 2 or holds in segment 1); start a new one 1.5 to 3 s later; once it is in a
    fault, reset 0.5 s later (again every 0.2 s while it cannot); run until done.
    """
    rng = random.Random(seed)
    sim = SuiteSim(mechanism, actuator, trajectory, seed, **kw)
    sim.start()
    sim.run_until(300 * MS)
    sim.command(sim.core.start(sim.now))
    sim.run_until(20_000 * MS, lambda: sim.core.state_at(sim.now) == 'running 1')
    sim.run_until(sim.now + rng.randint(0, 600) * MS)
    sim.kill_manager()
    sim.run_until(sim.now + rng.randint(1500, 3000) * MS)
    sim.new_manager()
    sim.run_until(sim.now + 20_000 * MS, lambda: sim.ex.phase == 'fault')
    fault_ns = sim.now
    sim.run_until(sim.now + 500 * MS)
    for _ in range(50):
        ok, msg = sim.reset()
        if ok or not msg.startswith('cannot reset: no '):
            break
        sim.run_until(sim.now + 200 * MS)
    c = sim.commands
    q = c.values[(c.t_ns >= fault_ns) & (c.t_ns <= sim.now)]
    at = c.at(fault_ns)
    if at is not None and len(q):
        sim.out.moved_in_fault = float(np.abs(q - at[1]).max())
    sim.run_until(sim.now + 20_000 * MS,
                  lambda: sim.ex.phase == 'done' and sim.core.state_at(sim.now) == 'done')
    return sim.outcome()
