"""
Analysis of a recorded run (the main job's summary and the node tests' checks).

A :class:`Recording` holds what a monitor received: the trajectories the nodes exchanged,
rebuilt into the samples in effect (:class:`~.timeline.Timeline`: the planner's poses and
motion times, the manager's poses with delta, kinematics' actuator positions), the measured
poses and delta (stamped with the driver's update tick, on the same 1 ms grid) and the
states. :func:`analyze` turns it into a :class:`Summary`: the reconfigurations (windows of
samples at rest at a vertex), whether the pose stayed constant and delta within its limits
in each, whether delta had settled before each segment started, the measured pose errors
against the first-order bound ``|J| dtheta`` of the commanded pose and delta, and
min |det A| as commanded.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from .timeline import Timeline


def _timeline4():
    return Timeline(4)


@dataclasses.dataclass
class Recording:
    """What a monitor received during one run."""

    #: /ee_trajectory in effect: x, y, phi, motion time
    poses: Timeline = dataclasses.field(default_factory=_timeline4)
    #: /task_trajectory in effect: x, y, phi, delta
    task: Timeline = dataclasses.field(default_factory=_timeline4)
    #: /actuator_trajectory in effect: theta_1..3, delta (when recorded)
    commands: Timeline = dataclasses.field(default_factory=_timeline4)
    measured: List[Tuple[int, float, float, float]] = dataclasses.field(default_factory=list)
    joints: List[Tuple[int, float, float]] = dataclasses.field(default_factory=list)
    #: /joint_states positions (stamp ns, theta_1, theta_2, theta_3, delta), when recorded
    positions: List[Tuple[int, float, float, float, float]] = dataclasses.field(
        default_factory=list)
    manager_states: List[Tuple[int, str]] = dataclasses.field(default_factory=list)
    planner_states: List[Tuple[int, str]] = dataclasses.field(default_factory=list)
    #: (receipt ns, first sample ns) of every trajectory received, per topic
    arrivals: Dict[str, List[Tuple[int, int]]] = dataclasses.field(default_factory=dict)
    #: every /task_trajectory received, (times (N,) ns, x y phi delta (N, 4)), when the
    #: commands are recorded: a change that reached kinematics too late to be sent whole
    #: leaves the samples before it on the chunk it replaced (see runtime.audit)
    task_chunks: List[Tuple[np.ndarray, np.ndarray]] = dataclasses.field(default_factory=list)

    def clear(self):
        """Drop everything recorded so far."""
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, Timeline):
                setattr(self, f.name, Timeline(v.values.shape[1]))
            else:
                v.clear()


@dataclasses.dataclass
class Window:
    """Samples during which the planner rested at one vertex (a wait)."""

    vertex: int
    first_ns: int
    last_ns: int
    end_ns: Optional[int]          #: time of the first sample of the segment after it
    pose_spread: float             #: largest deviation of the pose from its first value
    delta_from: float
    delta_to: float
    delta_moved: bool
    within_limits: bool
    settled_at_start: Optional[bool]

    @property
    def duration(self) -> float:
        """Return the wait (s): from its first sample to the first sample of the segment."""
        end = self.end_ns if self.end_ns is not None else self.last_ns
        return (end - self.first_ns) * 1e-9


@dataclasses.dataclass
class Summary:
    """Results of a run."""

    windows: List[Window]
    switches: int
    reconfiguration_time: float
    max_dxy: float
    max_dphi: float
    max_ratio_xy: float        #: largest measured error / first-order bound (translation)
    max_ratio_phi: float
    bound_dxy: float           #: largest first-order bound along the run (translation)
    bound_dphi: float
    matched: int               #: measured poses paired with their setpoint
    unmatched: int
    min_abs_det_a: float
    completed: bool
    duration: float            #: from the first to the last moving sample (s)
    setpoints: int             #: samples in effect of the pose trajectory
    max_setpoint_step: float   #: largest change of the pose between samples (m)


def _runs(mask):
    """Return [(start, stop)] index ranges of the True runs of ``mask``."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.diff(m.astype(np.int8))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]))


def setpoint_index(t_ns: np.ndarray, stamps: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return (index, paired) of the sample in effect at each stamp, in sample times ``t_ns``.

    A measurement stamped on the sample grid (the mock's update ticks) is paired with the
    sample of its stamp; one stamped between two samples (a controller's own clock) with the
    one before it. ``paired`` is false before the first sample, and more than one sample
    spacing after the sample in effect (past the end, or in a gap).
    """
    stamps = np.asarray(stamps, dtype=np.int64)
    if len(t_ns) == 0:
        return np.zeros(len(stamps), dtype=np.int64), np.zeros(len(stamps), dtype=bool)
    i = np.searchsorted(t_ns, stamps, side='right') - 1
    spacing = int(np.median(np.diff(t_ns))) if len(t_ns) > 1 else 1
    j = np.maximum(i, 0)
    return j, (i >= 0) & (stamps - t_ns[j] < spacing)


class PoseErrors(NamedTuple):
    """Measured poses compared with the task setpoint in effect at their stamps."""

    t_ns: np.ndarray           #: (k,) stamps of the measurements paired (int64 ns)
    index: np.ndarray          #: (k,) their setpoints' indices in the task samples
    dxy: np.ndarray            #: (k,) translational error (m)
    dphi: np.ndarray           #: (k,) rotational error (rad)
    bound_xy: np.ndarray       #: (k,) first-order bound of the setpoint (m)
    bound_phi: np.ndarray      #: (k,) (rad)


def pose_errors(task_t, task, stamps, meas, mech) -> PoseErrors:
    """
    Compare measured poses ``meas`` (n, 3) at ``stamps`` (n,) with the task samples.

    ``task_t`` (N,) ns and ``task`` (N, 4) x, y, phi, delta. Each measurement is paired with
    the sample in effect at its stamp (:func:`setpoint_index`); non-finite measurements (a
    forward kinematics that did not converge) are left out.
    """
    stamps = np.asarray(stamps, dtype=np.int64)
    meas = np.asarray(meas, dtype=float).reshape(len(stamps), 3)
    i, ok = setpoint_index(task_t, stamps)
    ok &= np.all(np.isfinite(meas), axis=1)
    ref = task[i[ok]]
    dxy = np.hypot(meas[ok, 0] - ref[:, 0], meas[ok, 1] - ref[:, 1])
    dphi = np.abs(np.angle(np.exp(1j * (meas[ok, 2] - ref[:, 2]))))
    bxy, bphi = mech.max_pose_error(ref[:, :3], ref[:, 3]) if len(ref) else (dxy, dphi)
    return PoseErrors(stamps[ok], i[ok], dxy, dphi, np.asarray(bxy), np.asarray(bphi))


def analyze(rec: Recording, mech, actuator, vertex_times, settle_tol: float = 1e-4,
            limit_tol: float = 1e-3) -> Summary:
    """Analyze a recording; ``vertex_times`` (n + 1,) are the trajectory's (s)."""
    t, pv = rec.poses.t_ns, rec.poses.values
    task_t, task = rec.task.t_ns, rec.task.values
    tv = np.asarray(vertex_times, dtype=float)
    windows = []
    if len(t):
        k_of = np.full(len(t), -1)
        for k, tk in enumerate(tv[:-1]):
            k_of[np.abs(pv[:, 3] - tk) <= 1e-9] = k
        js = np.array(rec.joints) if rec.joints else np.zeros((0, 3))
        js_ns = np.array([r[0] for r in rec.joints], dtype=np.int64)
        for k in range(len(tv) - 1):
            for a, b in _runs(k_of == k):
                if b - a < 2:
                    continue                     # passed through, not a wait
                first, last = int(t[a]), int(t[b - 1])
                end = int(t[b]) if b < len(t) else None
                spread = float(np.max(np.abs(pv[a:b, :3] - pv[a, :3])))
                ia, ib = np.searchsorted(task_t, [first, last + 1])
                d = task[ia:ib, 3]
                if len(d) == 0:
                    continue
                ok = len(d) < 2 or actuator.within_limits((task_t[ia:ib] - first) * 1e-9, d,
                                                          tol=limit_tol)
                settled = None
                if end is not None and len(js):
                    before = js[js_ns <= end]
                    if len(before):
                        settled = bool(abs(before[-1, 1] - d[-1]) <= settle_tol)
                windows.append(Window(k, first, last, end, spread, float(d[0]), float(d[-1]),
                                      bool(abs(d[-1] - d[0]) > 0.0), bool(ok), settled))
    windows.sort(key=lambda w: w.first_ns)
    switches = sum(1 for w in windows if w.vertex > 0 and w.delta_moved)
    rtime = sum(w.duration for w in windows if w.vertex > 0 and w.delta_moved)

    # measured against the setpoint in effect at its tick
    max_dxy = max_dphi = ratio_xy = ratio_phi = bxy = bphi = 0.0
    matched = unmatched = 0
    if rec.measured and len(task_t):
        # the stamps as integers: ns since the epoch do not fit a float's 53 bits exactly
        stamps = np.array([r[0] for r in rec.measured], dtype=np.int64)
        e = pose_errors(task_t, task, stamps, np.array(rec.measured)[:, 1:], mech)
        matched, unmatched = len(e.t_ns), len(stamps) - len(e.t_ns)
        if matched:
            max_dxy, max_dphi = float(e.dxy.max()), float(e.dphi.max())
            ratio_xy = float(np.max(e.dxy / e.bound_xy))
            ratio_phi = float(np.max(e.dphi / e.bound_phi))
            bxy, bphi = float(np.max(e.bound_xy)), float(np.max(e.bound_phi))
    min_det = math.nan
    step = 0.0
    if len(task_t):
        det = mech.det_a(task[:, :3], task[:, 3])
        if np.any(np.isfinite(det)):
            min_det = float(np.nanmin(np.abs(det)))
    if len(t) > 1:
        step = float(np.max(np.hypot(*np.diff(pv[:, :2], axis=0).T)))
    completed = any(s[1].split()[:1] == ['done'] for s in rec.planner_states)
    moving = np.nonzero(np.any(np.diff(pv[:, :3], axis=0) != 0, axis=1))[0] if len(t) > 1 \
        else []
    duration = (t[moving[-1] + 1] - t[moving[0]]) * 1e-9 if len(moving) else 0.0
    return Summary(windows, switches, rtime, max_dxy, max_dphi, ratio_xy, ratio_phi, bxy, bphi,
                   matched, unmatched, min_det, completed, float(duration), len(t), step)


def table(summary: Summary, strategy: str, prediction: Dict[str, str]) -> str:
    """Return the main job's Markdown summary."""
    def mm(v):
        return f'{float(v) * 1e3:.4f}' if v not in (None, '') else '-'

    def deg(v):
        return f'{math.degrees(float(v)):.5f}' if v not in (None, '') else '-'

    p = prediction
    rows = [
        ('strategy', strategy, ''),
        ('completed', 'yes' if summary.completed else 'NO', ''),
        ('switches (planned / executed)', f'{p.get("planned_switches", "-")} / '
         f'{summary.switches}', ''),
        ('reconfiguration time [s] (planned / executed)',
         f'{float(p.get("planned_reconfiguration_time_s", "nan")):.3f} / '
         f'{summary.reconfiguration_time:.3f}', 'executed: waits at the vertices, settling incl.'),
        ('max translational error [mm] (predicted / measured)',
         f'{mm(p.get("predicted_max_dxy_m"))} / {summary.max_dxy * 1e3:.4f}',
         'predicted: first-order |J| dtheta of the plan; measured: /ee_pose_measured'),
        ('max rotational error [deg] (predicted / measured)',
         f'{deg(p.get("predicted_max_dphi_rad"))} / {math.degrees(summary.max_dphi):.5f}', ''),
        ('measured / first-order bound, worst sample (xy, phi)',
         f'{summary.max_ratio_xy:.3f}, {summary.max_ratio_phi:.3f}',
         'quantization: at most 0.5 to first order'),
        ('min abs det A (predicted / commanded)',
         f'{float(p.get("predicted_min_abs_det_a", "nan")):.4f} / {summary.min_abs_det_a:.4f}',
         ''),
        ('pose held during reconfigurations (max deviation) [m]',
         f'{max([w.pose_spread for w in summary.windows] or [0.0]):.1e}', ''),
        ('delta within v/a limits in every reconfiguration',
         'yes' if all(w.within_limits for w in summary.windows) else 'NO', ''),
        ('measured poses paired with their setpoint', f'{summary.matched} '
         f'({summary.unmatched} not at a setpoint)', ''),
        ('run time [s] (motion + reconfigurations)', f'{summary.duration:.3f}', ''),
    ]
    out = ['| quantity | value | note |', '|---|---|---|']
    out += [f'| {a} | {b} | {c} |' for a, b, c in rows]
    return '\n'.join(out)
