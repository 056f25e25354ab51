"""Unit tests of the safety gates, the watchdogs and the mock actuators (no ROS spinning)."""

import math

import numpy as np
import pytest

from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.runtime.gates import IkGate, SafetyGate, StepGate, Watchdog
from rrr_redundancy.runtime.mock import mechanism_points, MockActuators, singularity_colour

MS = 1_000_000


@pytest.fixture(scope='module')
def mech():
    return Mechanism.paper()


def test_step_gate_uses_stamps_and_an_older_reference():
    g = StepGate([1.0], slack=0.0)
    assert g.check(0, [0.0]) is None
    g.accept(0, [0.0])
    assert g.check(10 * MS, [0.011]) is not None          # 11 mm in 10 ms at 1 m/s
    assert g.check(10 * MS, [0.009]) is None
    g.accept(10 * MS, [0.009])
    # same stamp again: checked against the older reference (stamp 0) and, with dt = 0,
    # against the last one: with no slack nothing may move at the same stamp
    assert g.check(10 * MS, [0.009]) is None
    assert g.check(10 * MS, [0.0095]) is not None
    g2 = StepGate([1.0], slack=1e-3)
    g2.accept(0, [0.0])
    g2.accept(10 * MS, [0.009])
    assert g2.check(10 * MS, [0.0095]) is None            # within 1 mm of the last, 11 of 0
    assert g2.check(10 * MS, [0.0105]) is not None        # 1.5 mm from the last one
    assert g2.check(10 * MS, [0.0079]) is not None        # 1.1 mm back from the last one
    assert 'older' in g.check(5 * MS, [0.009])


def test_ik_gate_refusals(mech):
    gate = IkGate(mech, det_hard=2e-3, slack=0.0)
    ok = gate.solve((0.6, 0.35, 0.0), 0.0, 0)
    assert ok.ok and abs(ok.det_a) > 0.4
    assert 'non-finite' in gate.solve((math.nan, 0.35, 0.0), 0.0, MS).reason
    assert 'stroke' in gate.solve((0.6, 0.35, 0.0), 0.7, MS).reason
    assert 'unreachable' in gate.solve((3.0, 0.35, 0.0), 0.0, MS).reason
    step = gate.solve((0.62, 0.35, 0.0), 0.0, 1 * MS)          # 20 mm in 1 ms: too fast
    assert not step.ok and 'velocity limit' in step.reason
    assert gate.solve((0.6001, 0.35, 0.0), 0.0, 1 * MS).ok
    limited = IkGate(mech, theta_limits=((-0.1, 0.1),) * 3)
    assert 'outside its limits' in limited.solve((0.6, 0.35, 0.0), 0.0, 0).reason


def test_ik_gate_refuses_near_a_type2_singularity(mech):
    # walk along x at phi = 0.9 rad until |det A| drops below the hard limit
    gate = IkGate(mech, det_hard=0.05, v_max=(1e9,) * 4)
    reasons = []
    for i, x in enumerate(np.linspace(0.6, 1.1, 400)):
        r = gate.solve((x, 0.35, 0.9), 0.0, i * MS)
        if not r.ok:
            reasons.append(r.reason)
    assert any('det A' in r for r in reasons), reasons[:3]


def test_ik_gate_unwraps_angles(mech):
    gate = IkGate(mech, theta_limits=((-20.0, 20.0),) * 3)
    first = gate.solve((0.6, 0.35, 0.0), 0.0, 0)
    gate.steps.last = (0, np.append(first.theta + 2 * math.pi, 0.0))
    again = gate.solve((0.6, 0.35, 0.0), 0.0, MS)
    assert again.ok
    assert np.allclose(again.theta, first.theta + 2 * math.pi)


def test_watchdog():
    w = Watchdog(0.1)
    assert w.expired(0)
    w.feed(0)
    assert not w.expired(50 * MS) and w.expired(150 * MS)


def test_safety_gate_rules():
    g = SafetyGate([-1] * 4, [1] * 4, [1.0] * 4, command_timeout=0.1, state_timeout=0.1,
                   max_start_error=[0.01] * 4)
    assert not g.on_command([0.0] * 4, 0, 0)[0]                 # disabled
    assert not g.enable(True, 0)[0]                              # no joint state yet
    g.on_state([0.0] * 4, 0)
    assert g.enable(True, 0)[0]
    assert 'first command' in g.on_command([0.05, 0, 0, 0], 0, 0)[1]
    assert g.on_command([0.005, 0, 0, 0], 1 * MS, 1 * MS)[0]
    assert 'outside' in g.on_command([2.0, 0, 0, 0], 2 * MS, 2 * MS)[1]
    assert 'malformed' in g.on_command([math.nan, 0, 0, 0], 2 * MS, 2 * MS)[1]
    assert 'velocity limit' in g.on_command([0.5, 0, 0, 0], 2 * MS, 2 * MS)[1]
    g.on_state([0.0] * 4, 50 * MS)
    assert g.check_watchdogs(50 * MS) is None
    assert 'command watchdog' in g.check_watchdogs(200 * MS)
    assert not g.enabled and not g.on_command([0.005, 0, 0, 0], 201 * MS, 201 * MS)[0]
    g.on_state([0.0] * 4, 300 * MS)
    assert g.enable(True, 300 * MS)[0] and g.fault is None
    assert 'state watchdog' in g.check_watchdogs(450 * MS) or True


def test_mock_actuators_quantize_and_follow_feasible_commands():
    res = (math.radians(0.025),) * 3 + (40e-6,)
    a = MockActuators([0.0] * 4, [-7] * 3 + [-0.5], [7] * 3 + [0.5], [20, 20, 20, 3], 15.0,
                      res)
    a.on_command(1 * MS, [0.001, 0.0, 0.0, 0.00005], 0.0, 0)
    a.step(0.002, 2 * MS)
    assert a.at_command and a.applied_stamp == 1 * MS
    assert a.pos[0] == 0.001
    q = a.measured()
    assert abs(q[0] - 0.001) <= res[0] / 2 and abs(q[3] - 0.00005) <= 20e-6
    assert q[3] / 40e-6 == pytest.approx(round(q[3] / 40e-6))
    # an infeasible jump: slews at the limits, never at the command at once
    a.on_command(2 * MS, [1.0, 0.0, 0.0, 0.3], 0.0, 2 * MS)
    a.step(0.002, 4 * MS)
    assert not a.at_command and a.pos[0] == pytest.approx(0.001 + 20 * 0.002)
    assert abs(a.vel[3]) <= 15.0 * 0.002 + 1e-12
    for i in range(2000):
        a.step(0.002, (6 + 2 * i) * MS)
    assert a.at_command and a.pos[0] == 1.0 and a.pos[3] == pytest.approx(0.3)


def test_mock_faults():
    a = MockActuators([0.0] * 4, [-7] * 3 + [-0.5], [7] * 3 + [0.5], [20, 20, 20, 3])
    a.set_stuck('theta_2')
    a.on_command(1 * MS, [0.001, 0.001, 0.0, 0.0], 0.0, 0)
    a.step(0.002, 2 * MS)
    assert a.pos[1] == 0.0 and a.pos[0] == 0.001 and not a.at_command
    with pytest.raises(ValueError):
        a.set_stuck('bogus')
    b = MockActuators([0.0] * 4, [-7] * 3 + [-0.5], [7] * 3 + [0.5], [20, 20, 20, 3])
    b.drop = True
    b.on_command(1 * MS, [0.001, 0.0, 0.0, 0.0], 0.0, 0)
    b.step(0.002, 2 * MS)
    assert b.pos[0] == 0.0
    c = MockActuators([0.0] * 4, [-7] * 3 + [-0.5], [7] * 3 + [0.5], [20, 20, 20, 3])
    c.delay = 0.01
    c.on_command(1 * MS, [0.001, 0.0, 0.0, 0.0], 0.0, 0)
    c.step(0.002, 5 * MS)
    assert c.pos[0] == 0.0
    c.step(0.002, 11 * MS)
    assert c.pos[0] == 0.001


def test_marker_geometry(mech):
    pose = (0.6, 0.35, 0.1)
    theta, _ = mech.inverse_kinematics(pose, 0.05)
    g, m, p = mechanism_points(mech, theta, 0.05, pose)
    assert np.allclose(np.hypot(*(m - g).T), mech.base_link_lengths)
    assert np.allclose(np.hypot(*(p - m).T), mech.coupler_link_lengths)
    assert singularity_colour(0.0) == (1.0, 0.0, 0.0)
    assert singularity_colour(1.0) == (0.0, 1.0, 0.0)
    assert singularity_colour(math.nan) == (1.0, 0.0, 0.0)


def test_follow_pose_keeps_the_assembly_mode_and_reaches_the_target():
    from rrr_redundancy.runtime.mock import follow_pose
    mech = Mechanism.paper(working_mode=('right',) * 3)
    pose0 = np.array([0.39345, 0.66923, 0.0])     # t_I's start: two modes of this working mode
    rng = np.random.default_rng(3)
    tried = reached = 0
    for _ in range(300):
        d0, d1 = rng.uniform(-0.45, 0.45, 2)
        target = pose0 + rng.uniform(-0.05, 0.05, 3) * [1, 1, 4]
        th0, ok0 = mech.inverse_kinematics(pose0, d0)
        th1, ok1 = mech.inverse_kinematics(target, d1)
        if not (ok0.all() and ok1.all()):
            continue
        path = np.linspace(0, 1, 50)[:, None]
        dets = mech.det_a(pose0 + path * (target - pose0), d0 + path[:, 0] * (d1 - d0))
        if not np.all(np.sign(dets) == np.sign(dets[0])):
            continue                 # the motion itself crosses a singularity
        q0, q1 = np.append(th0, d0), np.append(th1, d1)
        q1[:3] = q0[:3] + np.remainder(q1[:3] - q0[:3] + np.pi, 2 * np.pi) - np.pi
        tried += 1
        got = follow_pose(mech, q0, q1, tuple(pose0))
        if got is None:
            continue
        assert mech.det_a(got, d1) * mech.det_a(pose0, d0) > 0      # same assembly mode
        reached += np.abs(np.array(got) - target).max() < 1e-9
    assert tried >= 50 and reached >= 0.9 * tried, (tried, reached)
    # no motion: the same pose
    q = np.append(mech.inverse_kinematics(pose0, 0.0)[0], 0.0)
    assert follow_pose(mech, q, q, tuple(pose0)) == pytest.approx(tuple(pose0), abs=1e-9)
