"""
The measured runs of a bag, and their metrics beside the model's prediction.

:func:`analyze_bag` finds the runs in a bag (from a start, the planner's
``waiting_at_vertex 0`` after idle or done, to its ``done``, a fault or the bag's end) and,
for each, rebuilds what the monitor of ``rrr-mock-run`` records (a
:class:`~rrr_redundancy.runtime.summary.Recording`: the trajectories in effect, by the
joint_trajectory_controller's replacement rule, the measured poses and delta, the
states) and analyses it as ``rrr-mock-run`` does
(:func:`~rrr_redundancy.runtime.summary.analyze`): the switches and the reconfiguration time
as executed, the maximal translational and rotational error of the measured pose against
its setpoint, min |det A| as commanded. On top: the errors per segment, the tracking error of
each actuator (measured position against the command in effect at its stamp), and the
model's prediction for the same plan: the strategy's first-order simulation (the study's
metrics), taken from the manager's /diagnostics when the bag has them, else computed here.

The measured pose is /ee_pose_measured when the bag has it (the mock), else the forward
kinematics of /joint_states (the test bed), started from the setpoint. What cannot be
computed (a topic missing, a run cut off) is named in :attr:`BagAnalysis.problems` and
left out, never guessed.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, Optional, Tuple

import numpy as np

from .bag import Bag, BagError, read_bag
from ..actuator import DeltaActuator
from ..config import config_file
from ..mechanism import Mechanism
from ..recording.topics import root_name, TOPICS
from ..runtime.messages import (joint_state_of, parse_state, quaternion_to_yaw, to_ns,
                                trajectory_from_vertices, trajectory_samples)
from ..runtime.summary import analyze, pose_errors, Recording, Summary
from ..runtime.trajectory_gate import JOINT_NAMES

EE_NAMES = ('x', 'y', 'phi', 'motion_time')
TASK_NAMES = ('x', 'y', 'phi', 'delta')
#: the measurements of the final rest kept after ``done`` (as rrr-mock-run's monitor)
AFTER_DONE_NS = 500_000_000
#: samples kept before the start (the start's first chunk comes a lead ahead of its state)
BEFORE_START_NS = 50_000_000
#: trajectories received this long before a start can still be in effect during it
PREVIEW_NS = 2_000_000_000
#: the actuator trajectory topics, first found used: the suite's, then the bed's controller
ACTUATOR_TOPICS = ('/actuator_trajectory', '/joint_trajectory_controller/joint_trajectory')


@dataclasses.dataclass
class SegmentErrors:
    """The maximal errors of one segment of a run (measured, and as the model predicts)."""

    segment: int
    samples: int               #: measured poses in the segment's motion
    max_dxy: float             #: m
    max_dphi: float            #: rad
    predicted_dxy: float       #: m (nan without a prediction)
    predicted_dphi: float      #: rad


@dataclasses.dataclass
class Tracking:
    """An actuator's tracking error: measured position minus the command in effect."""

    joint: str
    samples: int
    max_abs: float             #: rad or m
    rms: float


@dataclasses.dataclass
class Prediction:
    """The model's prediction of a plan: first-order, from the strategy's simulation."""

    source: str                #: 'diagnostics' (the manager's) or 'model' (computed here)
    switches: float
    reconfiguration_time: float   #: s
    max_dxy: float             #: m
    max_dphi: float            #: rad
    min_abs_det_a: float
    segments: Dict[int, Tuple[float, float]] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Series:
    """Time series of a run for its figure (t in s from the start)."""

    t_delta: np.ndarray
    delta_cmd: np.ndarray      #: m
    t_meas: np.ndarray
    delta_meas: np.ndarray     #: m
    t_err: np.ndarray
    dxy: np.ndarray            #: m, measured pose against its setpoint
    dphi: np.ndarray           #: rad
    bound_xy: np.ndarray       #: m, first-order bound |J| dtheta of the setpoint
    bound_phi: np.ndarray      #: rad
    reconfigurations: List[Tuple[float, float]]   #: (from, to) s


@dataclasses.dataclass
class RunAnalysis:
    """One run of a bag."""

    index: int
    start_ns: int
    end_ns: int
    strategy: str
    completed: bool
    fault: str                 #: the manager's fault during the run ('' = none)
    summary: Summary
    segments: List[SegmentErrors]
    tracking: List[Tracking]
    prediction: Optional[Prediction]
    measured_from: str         #: '/ee_pose_measured' or 'forward kinematics of /joint_states'
    series: Series
    problems: List[str]


@dataclasses.dataclass
class BagAnalysis:
    """Everything :func:`analyze_bag` found in a bag."""

    path: str
    runs: List[RunAnalysis]
    problems: List[str]
    topics: Dict[str, int]     #: message count of every topic in the bag
    parameters: Dict[str, Dict[str, object]]


# ----------------------------------------------------------------------- reading

def _parameter_value(v):
    """Return the Python value of an rcl_interfaces/ParameterValue (decoded)."""
    fields = {1: 'bool_value', 2: 'integer_value', 3: 'double_value', 4: 'string_value',
              5: 'byte_array_value', 6: 'bool_array_value', 7: 'integer_array_value',
              8: 'double_array_value', 9: 'string_array_value'}
    name = fields.get(int(v.type))
    if name is None:
        return None
    value = getattr(v, name)
    return list(value) if isinstance(value, (list, tuple, bytes)) else value


def parameters_of(bag: Bag, until_ns: Optional[int] = None) -> Dict[str, Dict[str, object]]:
    """
    Return {node: {parameter: value}} from /parameter_events: snapshots and changes.

    ``until_ns``: only the events received up to then (the parameters a run started with).
    """
    out: Dict[str, Dict[str, object]] = {}
    for t, ev in bag.decoded('/parameter_events'):
        if until_ns is not None and t > until_ns:
            break
        node = root_name(ev.node, bag.namespace).lstrip('/')
        d = out.setdefault(node, {})
        for p in list(ev.new_parameters) + list(ev.changed_parameters):
            d[p.name] = _parameter_value(p.value)
    return out


def _states(bag: Bag, topic: str) -> List[Tuple[int, str]]:
    return [(t, m.data) for t, m in bag.decoded(topic)]


def _runs(states: List[Tuple[int, str]]) -> List[Tuple[int, Optional[int], int]]:
    """
    Return [(start index, done index or None, end index)] of the runs in the states.

    A start: ``waiting_at_vertex 0`` (``running 0`` without the vertex handshake) after
    idle or done, or as the first state; the run ends at its ``done``, else before the
    next start or at the last state.
    """
    runs = []
    prev = None
    for i, (_, s) in enumerate(states):
        word, k, _ = parse_state(s)
        if word in ('waiting_at_vertex', 'running') and k == 0 and \
                (prev is None or prev in ('idle', 'done')):
            runs.append([i, None, len(states) - 1])
        elif word == 'done' and runs and runs[-1][1] is None:
            runs[-1][1] = i
            runs[-1][2] = i
        prev = word
    for a, b in zip(runs, runs[1:]):
        if a[1] is None:
            a[2] = b[0] - 1
    return [tuple(r) for r in runs]


def _timeline(rec_tl, bag: Bag, topic: str, names, t0: int, t1: int, problems: List[str]):
    """Add the trajectories of ``topic`` received in [t0 - PREVIEW_NS, t1] to a Timeline."""
    refused = 0
    for t, raw in bag.messages.get(topic, ()):
        if t < t0 - PREVIEW_NS or t > t1:
            continue
        try:
            ts, v = trajectory_samples(raw, names, t)
        except ValueError:
            refused += 1
            continue
        rec_tl.add(ts, v)
    if refused:
        problems.append(f'{topic}: {refused} trajectory message(s) not readable as '
                        f'{list(names)}: left out')


def _clip(tl, t0: int, t1: int):
    t, v = tl.window(t0, t1 + 1)
    tl.t_ns, tl.values = t.copy(), v.copy()


def _measured_poses(bag: Bag, mech, task, joints, t0: int, t1: int):
    """
    Return (stamps (n,) int64 ns, poses (n, 3) x, y, phi, source) of the measured pose.

    ``joints``: (stamps, (n, 8) values) of :func:`_joint_rows`. Stamps stay integers: ns
    since the epoch do not fit a float's 53 bits exactly.
    """
    msgs = bag.decoded('/ee_pose_measured')
    if msgs:
        st, rows = [], []
        for _, m in msgs:
            ts = to_ns(m.header.stamp)
            if t0 <= ts <= t1:
                p = m.pose
                st.append(ts)
                rows.append((p.position.x, p.position.y, quaternion_to_yaw(p.orientation)))
        return np.array(st, dtype=np.int64), np.array(rows, float).reshape(-1, 3), \
            '/ee_pose_measured'
    source = 'forward kinematics of /joint_states'
    js_t, js = joints
    if len(js_t) == 0 or len(task.t_ns) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3)), source
    i = np.clip(np.searchsorted(task.t_ns, js_t, side='right') - 1, 0, len(task.t_ns) - 1)
    pose = mech.forward_kinematics(js[:, 0:3], js[:, 3], guess=task.values[i, :3])
    return js_t, np.asarray(pose, dtype=float).reshape(-1, 3), source


def _joint_rows(bag: Bag, t0: int, t1: int, problems: List[str], names=JOINT_NAMES):
    """
    Return (stamps (n,) int64 ns, (n, 8) theta_1..3, delta, then their velocities).

    ``names``: the bed's names of the four (the manager's ``joint_names``). Velocities NaN
    where the message has none; messages without the four actuators or with a non-finite
    position are left out and counted in ``problems``.
    """
    stamps, rows = [], []
    missing = 0
    for t, raw in bag.messages.get('/joint_states', ()):
        if not t0 - PREVIEW_NS <= t <= t1 + PREVIEW_NS:
            continue                      # (received far from the run: not decoded)
        try:
            js = joint_state_of(raw)
        except ValueError:
            missing += 1
            continue
        if not t0 <= js.stamp_ns <= t1:
            continue
        try:
            idx = [js.name.index(n) for n in names]
        except ValueError:
            missing += 1
            continue
        pos = [js.position[i] if i < len(js.position) else math.nan for i in idx]
        vel = [js.velocity[i] if i < len(js.velocity) else math.nan for i in idx]
        stamps.append(js.stamp_ns)
        rows.append(pos + vel)
    if missing:
        problems.append(f'/joint_states: {missing} message(s) without {list(names)}: '
                        f'left out')
    st = np.array(stamps, dtype=np.int64)
    a = np.array(rows, dtype=float).reshape(-1, 8)
    keep = np.all(np.isfinite(a[:, :4]), axis=1)
    if not keep.all():
        problems.append(f'/joint_states: {int((~keep).sum())} message(s) with non-finite '
                        f'positions: left out')
    return st[keep], a[keep]


# ----------------------------------------------------------------------- metrics

def _segment_of(tau: np.ndarray, tv: np.ndarray) -> np.ndarray:
    """
    Return the segment of each motion time strictly inside one, else -1.

    -1 at a vertex: a wait there (a reconfiguration, the final rest) belongs to no
    segment's motion, as in the model's prediction.
    """
    eps = 1e-9
    k = np.clip(np.searchsorted(tv, tau, side='right') - 1, 0, len(tv) - 2)
    inside = (tau > tv[k] + eps) & (tau < tv[k + 1] - eps)
    return np.where(inside, k, -1)


def _errors(poses, task, st: np.ndarray, meas: np.ndarray, mech):
    """
    Return (stamps, dxy, dphi, bound_xy, bound_phi, tau) of the measured poses at a setpoint.

    ``st`` (n,) int64 stamps and ``meas`` (n, 3) poses, compared as runtime.summary.analyze
    does (:func:`~rrr_redundancy.runtime.summary.pose_errors`); ``tau`` the motion time of
    the pose setpoint in effect at each stamp.
    """
    e = pose_errors(task.t_ns, task.values, st, meas, mech)
    j = np.clip(np.searchsorted(poses.t_ns, e.t_ns, side='right') - 1, 0,
                max(len(poses) - 1, 0))
    tau = poses.values[j, 3] if len(poses) else np.full(len(e.t_ns), np.nan)
    return e.t_ns, e.dxy, e.dphi, e.bound_xy, e.bound_phi, tau


def _tracking(commands, joints) -> List[Tracking]:
    """Measured actuator positions against the command in effect at their stamps."""
    st, js = joints
    if len(commands.t_ns) == 0 or len(st) == 0:
        return []
    i = np.searchsorted(commands.t_ns, st, side='right') - 1
    ok = i >= 0
    if not ok.any():
        return []
    err = js[ok, :4] - commands.values[i[ok]]
    return [Tracking(n, int(ok.sum()), float(np.max(np.abs(err[:, c]))),
                     float(np.sqrt(np.mean(err[:, c] ** 2))))
            for c, n in enumerate(JOINT_NAMES)]


def _diagnostics_prediction(bag: Bag, strategy: str, t0: int, t1: int) -> Optional[Prediction]:
    """Return the manager's prediction on /diagnostics for this run's strategy, if any."""
    best = None
    for t, arr in bag.decoded('/diagnostics'):
        if t < t0 or t > t1 + 2 * AFTER_DONE_NS:
            continue
        for st in arr.status:
            if st.name != 'redundancy_manager':
                continue
            v = {kv.key: kv.value for kv in st.values}
            if v.get('strategy') == strategy and v.get('planned_switches', '') != '':
                best = v
    if best is None:
        return None
    try:
        return Prediction('diagnostics', float(best['planned_switches']),
                          float(best['planned_reconfiguration_time_s']),
                          float(best['predicted_max_dxy_m']),
                          float(best['predicted_max_dphi_rad']),
                          float(best['predicted_min_abs_det_a']))
    except (KeyError, ValueError):
        return None


def _limits(mech, manager: Dict[str, object]):
    """Return the delta actuator and strategy options of the manager's parameters."""
    from ..strategies import StrategyOptions
    actuator = DeltaActuator.for_mechanism(mech, v_max=float(manager.get('v_max', 3.0)),
                                           a_max=float(manager.get('a_max', 15.0)))
    options = StrategyOptions(det_hard=float(manager.get('det_hard', 0.005)),
                              det_min=float(manager.get('det_min', 0.01)),
                              gamma_max=float(manager.get('gamma_max', 0.75e-3)))
    return actuator, options


def model_prediction(mech, traj, strategy: str, delta0: float, actuator=None,
                     options=None) -> Tuple[Optional[Prediction], str]:
    """
    Plan ``strategy`` on ``traj`` from ``delta0`` and simulate it: (prediction, or None and why).

    The same computation as the manager's (:func:`rrr_redundancy.runtime.planning.compute`),
    with the per-segment maxima of the first-order errors.
    """
    from ..strategies import get_strategy, Problem, simulate, StrategyError, StrategyOptions
    try:
        s = get_strategy(strategy)
        problem = Problem(mech, traj, actuator or DeltaActuator.for_mechanism(mech),
                          options or StrategyOptions())
        plan = s.plan(problem, 0, delta0)
        tl = simulate(problem, plan, redundant=s.redundant)
    except (StrategyError, ValueError, KeyError) as exc:
        return None, f'the model cannot plan {strategy} here: {exc}'
    with np.errstate(invalid='ignore'):
        det = np.abs(tl.det_a)
    segs = {}
    for k in np.unique(tl.segment):
        m = (tl.segment == k) & (tl.phase == 'moving')
        if m.any():
            segs[int(k)] = (float(np.max(tl.dxy[m])), float(np.max(tl.dphi[m])))
    return Prediction('model', plan.switches, plan.reconfiguration_time,
                      float(np.max(tl.dxy)), float(np.max(tl.dphi)),
                      float(np.nanmin(det)) if np.any(np.isfinite(det)) else math.nan,
                      segs), ''


# ----------------------------------------------------------------------- runs

def _mechanism(params, problems) -> Mechanism:
    path = params.get('redundancy_manager', {}).get('mechanism_file') or ''
    if path:
        try:
            return Mechanism.from_yaml(path)
        except (OSError, ValueError) as exc:
            problems.append(f'mechanism_file {path} of the run cannot be read here ({exc}); '
                            f'the installed default is used')
    return Mechanism.from_yaml(config_file('mechanism.yaml'))


def _strategy_at(manager_states, params, t: int) -> str:
    """Return the strategy the manager showed last at or before ``t`` (its state)."""
    strategy = params.get('redundancy_manager', {}).get('strategy') or ''
    for ts, s in manager_states:
        if ts > t:
            break
        found = parse_state(s)[2].get('strategy')
        if found:
            strategy = found
    return strategy


def _fault_of(manager_states, t0: int) -> str:
    """
    Return the manager's first fault of the run from ``t0`` ('' for none).

    A fault of the run before is republished (10 Hz) until the start clears it: a fault
    counts once the manager has shown another state since ``t0``, unless it never did.
    """
    after = [s for t, s in manager_states if t >= t0]
    j = next((i for i, s in enumerate(after) if not s.startswith('fault')), None)
    faults = [s for s in (after if j is None else after[j:]) if s.startswith('fault')]
    return faults[0].split(' |')[0][len('fault '):] if faults else ''


def _analyze_run(bag, index, t0, t1, done, planner_states, manager_states, params,
                 traj) -> RunAnalysis:
    problems: List[str] = []
    mech = _mechanism(params, problems)
    if 'redundancy_manager' not in params:
        problems.append('no parameters of the redundancy_manager before the run (no '
                        'snapshot, as with ros2 bag record): the installed mechanism and the '
                        'default limits are assumed, the strategy is the one of its state')
    rec = Recording()
    _timeline(rec.poses, bag, '/ee_trajectory', EE_NAMES, t0, t1, problems)
    _timeline(rec.task, bag, '/task_trajectory', TASK_NAMES, t0, t1, problems)
    actuator_topic = next((a for a in ACTUATOR_TOPICS if bag.count(a)), None)
    if actuator_topic is not None:
        _timeline(rec.commands, bag, actuator_topic, JOINT_NAMES, t0, t1, problems)
    lo = t0 - BEFORE_START_NS
    for tl in (rec.poses, rec.task, rec.commands):
        _clip(tl, lo, t1)
    names = params.get('redundancy_manager', {}).get('joint_names') or JOINT_NAMES
    joints = _joint_rows(bag, lo, t1, problems, tuple(names))
    js_t, js = joints
    m_t, m_pose, source = _measured_poses(bag, mech, rec.task, joints, lo, t1)
    rec.measured = [(t, *p) for t, p in zip(m_t.tolist(), m_pose.tolist())]
    rec.joints = [(t, r[3], r[7] if math.isfinite(r[7]) else 0.0)
                  for t, r in zip(js_t.tolist(), js.tolist())]
    rec.positions = [(t, *r[:4]) for t, r in zip(js_t.tolist(), js.tolist())]
    rec.planner_states = [(t, s) for t, s in planner_states if t0 <= t <= t1]
    rec.manager_states = [(t, s) for t, s in manager_states if lo <= t <= t1]
    fault = _fault_of(manager_states, t0)
    actuator, options = _limits(mech, params.get('redundancy_manager', {}))
    summary = analyze(rec, mech, actuator, traj.vertex_times)
    strategy = _strategy_at(manager_states, params, t0)
    prediction = _diagnostics_prediction(bag, strategy, t0, t1)
    # the model plans from the delta commanded at the start, as the manager does
    if len(rec.task.t_ns):
        delta0 = float(rec.task.values[0, 3])
    elif len(js):
        delta0 = float(js[0, 3])
        problems.append('no task trajectory: the model plans from the measured delta')
    else:
        delta0 = 0.0
        problems.append('no task trajectory nor /joint_states: the model plans from delta 0')
    model, why = model_prediction(mech, traj, strategy, delta0, actuator, options) \
        if strategy else (None, 'the strategy of the run is not in the bag')
    if prediction is None:
        prediction = model
        if model is None:
            problems.append(f'no prediction: {why}')
    elif model is not None:
        prediction.segments = model.segments
    st, dxy, dphi, bxy, bphi, tau = _errors(rec.poses, rec.task, m_t, m_pose, mech)
    tv = np.asarray(traj.vertex_times, dtype=float)
    seg = _segment_of(tau, tv)
    segments = []
    for k in range(len(tv) - 1):
        m = seg == k
        p = prediction.segments.get(k, (math.nan, math.nan)) if prediction else \
            (math.nan, math.nan)
        segments.append(SegmentErrors(k, int(m.sum()), float(dxy[m].max()) if m.any()
                                      else math.nan, float(dphi[m].max()) if m.any()
                                      else math.nan, *p))
    if actuator_topic is None:
        problems.append('no actuator trajectory (/actuator_trajectory): no tracking errors')
    if not len(m_t):
        problems.append('no measured pose: no pose errors')
    elif summary.matched == 0:
        problems.append(f'none of the {len(m_t)} measured poses is at a task setpoint: no '
                        f'pose errors')
    lost = int(np.count_nonzero(~np.all(np.isfinite(m_pose), axis=1)))
    if lost:
        problems.append(f'{lost} measured pose(s) where the forward kinematics of '
                        f'/joint_states did not converge: left out')
    if done is None:
        why = f' (fault: {fault})' if fault else ' before the bag ends'
        problems.append('the run did not reach done' + why)
    reconf = [((w.first_ns - t0) * 1e-9, ((w.end_ns or w.last_ns) - t0) * 1e-9)
              for w in summary.windows if w.delta_moved]
    series = Series((rec.task.t_ns - t0) * 1e-9, rec.task.values[:, 3].copy(),
                    (js_t - t0) * 1e-9, js[:, 3].copy(), (st - t0) * 1e-9, dxy,
                    dphi, bxy, bphi, reconf)
    return RunAnalysis(index, t0, t1, strategy, summary.completed, fault, summary, segments,
                       _tracking(rec.commands, joints), prediction, source, series, problems)


def analyze_bag(path: str, bag: Optional[Bag] = None) -> BagAnalysis:
    """Read and analyse a bag (see the module docstring); BagError if it is not one."""
    bag = bag if bag is not None else read_bag(path)
    problems = []
    topics = {t: bag.count(t) for t in sorted(bag.messages)}
    for t in TOPICS:
        if t.needed and not bag.count(t.name):
            problems.append(f'topic {t.name} is missing ({t.what})')
    planner_states = _states(bag, '/trajectory_planner/state')
    manager_states = _states(bag, '/redundancy_manager/state')
    vertices = bag.decoded('/planned_vertices')
    runs = []
    spans = _runs(planner_states)
    end_of_bag = max((m[-1][0] for m in bag.messages.values() if m), default=0)
    for i, (a, d, b) in enumerate(spans):
        t0 = planner_states[a][0]
        t1 = planner_states[b][0] + AFTER_DONE_NS if d is not None else \
            (planner_states[b + 1][0] if b + 1 < len(planner_states) else end_of_bag)
        if i + 1 < len(spans):                   # (its final rest ends at the next start)
            t1 = min(t1, planner_states[spans[i + 1][0]][0] - 1)
        before = [m for t, m in vertices if t <= t0]
        if not before:
            before = [m for t, m in vertices if t <= t1][:1]
            if before:
                problems.append(f'run {i + 1}: /planned_vertices came only after its start')
        if not before:
            problems.append(f'run {i + 1}: no /planned_vertices before it: not analysed')
            continue
        try:
            traj = trajectory_from_vertices(before[-1])
        except ValueError as exc:
            problems.append(f'run {i + 1}: {exc}: not analysed')
            continue
        params = parameters_of(bag, until_ns=t0)
        runs.append(_analyze_run(bag, len(runs) + 1, t0, t1, d, planner_states,
                                 manager_states, params, traj))
    if not runs and planner_states:
        problems.append('no run: the planner never started (no waiting_at_vertex 0 after '
                        'idle or done)')
    # the reading's problems, and the decoding's since (each topic is decoded once)
    return BagAnalysis(path, runs, bag.problems + problems, topics, parameters_of(bag))


__all__ = ['analyze_bag', 'BagAnalysis', 'BagError', 'model_prediction', 'Prediction',
           'RunAnalysis', 'SegmentErrors', 'Series', 'Tracking']
