"""
Analysis of a recorded run (the main job's summary and the node tests' checks).

A :class:`Recording` holds what a monitor received: the pose setpoints, the planner's clock
ticks (stamp, state), the delta setpoints, the measured poses (stamped with the stamp of the
setpoint they realize) and the measured delta. :func:`analyze` turns it into a
:class:`Summary`: the reconfigurations seen (windows of ticks during which the planner waited
at a vertex), whether the pose stayed constant and delta within its limits in each, whether
delta had settled before each segment started, the measured pose errors against the
first-order bound ``|J| dtheta`` of the commanded pose and delta, and min |det A|.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from typing import Dict, List, Optional, Tuple

import numpy as np


@dataclasses.dataclass
class Recording:
    """Samples received by a monitor during one run."""

    setpoints: List[Tuple[int, float, float, float]] = dataclasses.field(default_factory=list)
    ticks: List[Tuple[int, float, int, str]] = dataclasses.field(default_factory=list)
    deltas: List[Tuple[int, float, float]] = dataclasses.field(default_factory=list)
    measured: List[Tuple[int, float, float, float]] = dataclasses.field(default_factory=list)
    joints: List[Tuple[int, float, float]] = dataclasses.field(default_factory=list)
    #: /actuator_setpoints: (stamp ns, theta_1, theta_2, theta_3, delta), when recorded
    commands: List[Tuple[int, float, float, float, float]] = dataclasses.field(
        default_factory=list)
    #: /joint_states positions (stamp ns, theta_1, theta_2, theta_3, delta), when recorded
    positions: List[Tuple[int, float, float, float, float]] = dataclasses.field(
        default_factory=list)
    manager_states: List[Tuple[int, str]] = dataclasses.field(default_factory=list)
    planner_states: List[Tuple[int, str]] = dataclasses.field(default_factory=list)

    def clear(self):
        """Drop everything recorded so far."""
        for f in dataclasses.fields(self):
            getattr(self, f.name).clear()


@dataclasses.dataclass
class Window:
    """Ticks during which the planner waited at one vertex."""

    vertex: int
    first_ns: int
    last_ns: int
    end_ns: Optional[int]          #: stamp of the first tick of the segment after it
    pose_spread: float             #: largest deviation of the pose setpoint from its first value
    delta_from: float
    delta_to: float
    delta_moved: bool
    within_limits: bool
    settled_at_start: Optional[bool]

    @property
    def duration(self) -> float:
        """Return the wait (s): from its first tick to the first tick of the segment."""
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
    duration: float            #: from the first to the last tick (s)
    setpoints: int
    max_setpoint_step: float   #: largest change of the pose setpoint between ticks (m)


def _delta_at(deltas, stamps, t):
    i = bisect.bisect_right(stamps, t) - 1
    return deltas[i] if i >= 0 else math.nan


def analyze(rec: Recording, mech, actuator, settle_tol: float = 1e-4,
            limit_tol: float = 1e-3) -> Summary:
    """Analyze a recording (see the module docstring)."""
    sp = {s[0]: s[1:] for s in rec.setpoints}
    d_stamps = [d[0] for d in rec.deltas]
    d_values = [d[1] for d in rec.deltas]
    ticks = sorted(rec.ticks)
    windows = []
    i = 0
    while i < len(ticks):
        word, _, arg = ticks[i][3].partition(' ')
        if word != 'waiting_at_vertex':
            i += 1
            continue
        k = int(arg.split()[0])
        j = i
        while j + 1 < len(ticks) and ticks[j + 1][3].split()[:2] == ['waiting_at_vertex', str(k)]:
            j += 1
        first, last = ticks[i][0], ticks[j][0]
        end = ticks[j + 1][0] if j + 1 < len(ticks) else None
        poses = np.array([sp[t[0]] for t in ticks[i:j + 1] if t[0] in sp])
        spread = float(np.max(np.abs(poses - poses[0]))) if len(poses) else math.nan
        win = [(s, d) for s, d in zip(d_stamps, d_values) if first <= s <= last]
        d0 = _delta_at(d_values, d_stamps, first)
        d1 = _delta_at(d_values, d_stamps, last)
        if math.isnan(d1) and d_values:          # no delta command yet: the next one
            d0 = d1 = d_values[bisect.bisect_right(d_stamps, last) if
                               bisect.bisect_right(d_stamps, last) < len(d_values) else -1]
        ok = True
        if len(win) >= 2:
            t = np.array([w[0] for w in win], dtype=np.int64)
            t = (t - t[0]) * 1e-9
            ok = actuator.within_limits(t, [w[1] for w in win], tol=limit_tol)
        settled = None
        if end is not None:
            js = [jv for jv in rec.joints if jv[0] <= end]
            if js:
                settled = abs(js[-1][1] - d1) <= settle_tol
        windows.append(Window(k, first, last, end, spread, d0, d1,
                              bool(abs(d1 - d0) > 0.0), ok, settled))
        i = j + 1
    switches = sum(1 for w in windows if w.vertex > 0 and w.delta_moved)
    rtime = sum(w.duration for w in windows if w.vertex > 0 and w.delta_moved)

    # measured against the setpoint it realizes
    pairs = [(m, sp[m[0]]) for m in rec.measured if m[0] in sp]
    unmatched = len(rec.measured) - len(pairs)
    max_dxy = max_dphi = ratio_xy = ratio_phi = bxy = bphi = 0.0
    if pairs:
        meas = np.array([p[0][1:] for p in pairs])
        ref = np.array([p[1] for p in pairs])
        dl = np.array([_delta_at(d_values, d_stamps, p[0][0]) for p in pairs])
        okd = np.isfinite(dl)
        meas, ref, dl = meas[okd], ref[okd], dl[okd]
        if len(ref):
            exy = np.hypot(meas[:, 0] - ref[:, 0], meas[:, 1] - ref[:, 1])
            ephi = np.abs(np.angle(np.exp(1j * (meas[:, 2] - ref[:, 2]))))
            bound_xy, bound_phi = mech.max_pose_error(ref, dl)
            max_dxy, max_dphi = float(exy.max()), float(ephi.max())
            ratio_xy = float(np.max(exy / bound_xy))
            ratio_phi = float(np.max(ephi / bound_phi))
            bxy, bphi = float(np.max(bound_xy)), float(np.max(bound_phi))
    st = sorted(rec.setpoints)
    min_det = math.nan
    step = 0.0
    if st:
        poses = np.array([s[1:] for s in st])
        dl = np.array([_delta_at(d_values, d_stamps, s[0]) for s in st])
        ok = np.isfinite(dl)
        if ok.any():
            det = mech.det_a(poses[ok], dl[ok])
            min_det = float(np.nanmin(np.abs(det)))
        if len(poses) > 1:
            step = float(np.max(np.hypot(*np.diff(poses[:, :2], axis=0).T)))
    completed = any(s[1].split()[:1] == ['done'] for s in rec.planner_states) or \
        any(t[3].split()[:1] == ['done'] for t in ticks)
    duration = (ticks[-1][0] - ticks[0][0]) * 1e-9 if ticks else 0.0
    return Summary(windows, switches, rtime, max_dxy, max_dphi, ratio_xy, ratio_phi, bxy, bphi,
                   len(pairs), unmatched, min_det, completed, duration, len(rec.setpoints),
                   step)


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
