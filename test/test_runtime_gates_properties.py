"""
Property-based invariants of the kinematics gate (hypothesis): whatever the input sequence.

Every setpoint the gate lets through is finite, inside the joint limits and the delta stroke,
reachable, at least ``det_hard`` from a type-2 singularity (on the side where it started), and
consecutive accepted setpoints never step more than the velocity limits allow for their stamps.
"""

import math

from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.runtime.gates import IkGate, StepGate

MECH = Mechanism.paper(working_mode=('right',) * 3)
V_MAX = np.array([20.0, 20.0, 20.0, 3.0])
SLACK = 5e-3
LIMITS = ((-2.5, 2.5), (-math.pi, 4.0), (-4.0, math.pi))
CENTRE = (0.6, 0.35, 0.0)

finite = st.floats(-1e3, 1e3, allow_nan=False)
weird = st.sampled_from([math.nan, math.inf, -math.inf, 1e300])


@st.composite
def inputs(draw):
    """Draw one input of the kinematics node: (pose, delta, stamp increment in ns)."""
    kind = draw(st.sampled_from(['walk'] * 6 + ['jump', 'far', 'weird', 'delta', 'old']))
    dx, dy, dphi = (draw(st.floats(-3e-3, 3e-3)) for _ in range(3))
    step = draw(st.one_of(st.just(0), st.integers(0, 3_000_000)))
    d = draw(st.floats(-0.02, 0.02))
    if kind == 'jump':
        dx, dy, dphi = (draw(st.floats(-0.3, 0.3)) for _ in range(3))
    if kind == 'far':
        return ('abs', (draw(finite), draw(finite), draw(finite)), d, step)
    if kind == 'weird':
        return ('abs', (draw(weird), 0.35, 0.0), draw(st.one_of(weird, st.just(0.0))), step)
    if kind == 'delta':
        d = draw(st.floats(-1.0, 1.0))
    if kind == 'old':
        step = -draw(st.integers(1, 5_000_000))
    return ('rel', (dx, dy, dphi), d, step)


def run_sequence(gate, seq):
    pose = np.array(CENTRE)
    delta = 0.0
    stamp = 10_000_000_000
    accepted = []
    for mode, p, d, step in seq:
        stamp += step
        if mode == 'abs':
            cand_pose, cand_delta = np.array(p, dtype=float), float(d)
        else:
            cand_pose, cand_delta = pose + p, delta + d
        res = gate.solve(cand_pose, cand_delta, stamp)
        if res.ok:
            accepted.append((stamp, cand_pose.copy(), cand_delta, res.theta.copy()))
            pose, delta = cand_pose, cand_delta
    return accepted


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(inputs(), min_size=1, max_size=60))
def test_every_accepted_setpoint_is_safe(seq):
    gate = IkGate(MECH, det_hard=2e-3, theta_limits=LIMITS, v_max=V_MAX, slack=SLACK)
    accepted = run_sequence(gate, seq)
    sign = None
    prev = None
    for stamp, pose, delta, theta in accepted:
        q = np.append(theta, delta)
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(pose))
        lo, hi = MECH.prismatic[0].stroke
        assert lo <= delta <= hi
        assert all(a <= t <= b for t, (a, b) in zip(theta, LIMITS))
        ev = MECH.evaluate(pose, delta)
        assert ev.reachable
        # theta is the IK solution (up to whole turns)
        wrapped = np.remainder(theta - ev.theta + math.pi, 2 * math.pi) - math.pi
        np.testing.assert_allclose(wrapped, 0.0, atol=1e-9)
        sign = sign if sign is not None else math.copysign(1.0, ev.det_a)
        assert sign * ev.det_a >= 2e-3
        if prev is not None:
            dt = (stamp - prev[0]) * 1e-9
            assert dt >= 0.0
            assert np.all(np.abs(q - prev[1]) <= V_MAX * (dt + SLACK) * (1 + 1e-12) + 1e-12)
        prev = (stamp, q)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.one_of(st.just(0), st.integers(-2_000_000, 4_000_000)),
                          st.lists(st.floats(-0.01, 0.01), min_size=2, max_size=2)),
                min_size=1, max_size=50))
def test_step_gate_never_lets_a_step_through(seq):
    v = np.array([1.0, 2.0])
    gate = StepGate(v, slack=1e-3)
    stamp, q = 0, np.zeros(2)
    accepted = []
    for step, dq in seq:
        stamp += step
        cand = q + np.array(dq)
        if gate.check(stamp, cand) is None:
            gate.accept(stamp, cand)
            accepted.append((stamp, cand))
            q = cand
    for (s0, q0), (s1, q1) in zip(accepted, accepted[1:]):
        assert s1 >= s0
        assert np.all(np.abs(q1 - q0) <= v * ((s1 - s0) * 1e-9 + 1e-3) + 1e-12)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(inputs(), st.booleans(), st.integers(-2, 2), st.booleans()),
                min_size=1, max_size=60))
def test_the_kinematics_path_publishes_only_what_the_audit_passes(seq):
    """Pairing + gate as the kinematics node runs them: the published stream passes the audit."""
    from rrr_redundancy.runtime.audit import audit_commands
    from rrr_redundancy.runtime.pairing import SetpointPairing
    gate = IkGate(MECH, 2e-3, LIMITS, V_MAX, SLACK, max_dt=0.1)
    pairing = SetpointPairing(max_wait_ns=3_000_000, max_rate=V_MAX[3], max_dt=0.1)
    pose, delta, stamp = np.array(CENTRE), 0.0, 10_000_000_000
    published, poses = [], {}

    def judge(pr):
        res = gate.solve(pr.pose, pr.delta, pr.stamp_ns)
        if res.ok:
            published.append((pr.stamp_ns, *res.theta, pr.delta))
            poses[pr.stamp_ns] = tuple(pr.pose)
        return res.ok

    pairing.on_delta(0.0, 0.0, stamp)
    for (mode, p, d, step), send_delta, offset, moving in seq:
        stamp += step
        cand = np.array(p, dtype=float) if mode == 'abs' else pose + p
        if not pairing.is_stale(stamp):
            pairing.on_pose(tuple(float(v) for v in cand), stamp, judge)
            pose = cand if np.all(np.isfinite(cand)) else pose
        if send_delta:
            dd = float(d) if mode == 'abs' else delta + d
            pairing.on_delta(dd, 1.0 if moving else 0.0, stamp + offset * 1_000_000, judge)
            delta = dd if math.isfinite(dd) else delta
    assert [c[0] for c in published] == sorted({c[0] for c in published})
    assert audit_commands(published, MECH, 2e-3, LIMITS, V_MAX, SLACK, 0.1, poses=poses) == []
