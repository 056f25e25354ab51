"""The run summary of rrr-mock-run and of rrr-analyze (runtime.summary.analyze)."""

import numpy as np
from rrr_redundancy.actuator import DeltaActuator
from rrr_redundancy.config import config_file
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.runtime.summary import analyze, Recording

MS = 1_000_000


def test_every_measured_pose_at_a_setpoint_is_paired_at_epoch_stamps():
    # stamps are ns since the epoch (about 1.8e18): a float64 holds them only to 256 ns, so
    # pairing by a float stamp missed every other 10 ms measurement
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    rec = Recording()
    t0 = 1_798_108_770_310_000_000
    t = t0 + np.arange(1000) * MS
    pose = np.tile([0.39345, 0.66923, 0.0], (len(t), 1))
    rec.task.add(t, np.column_stack([pose, np.zeros(len(t))]))
    err = np.linspace(1e-6, 2e-6, 100)            # x off by a known amount, one per 10 ms
    rec.measured = [(int(t0 + 10 * k * MS), 0.39345 + err[k], 0.66923, 0.0)
                    for k in range(100)]
    s = analyze(rec, mech, DeltaActuator.for_mechanism(mech), [0.0, 1.0])
    assert (s.matched, s.unmatched) == (100, 0)
    assert abs(s.max_dxy - err.max()) <= 1e-12


def test_a_measured_pose_between_two_setpoints_is_paired_with_the_one_in_effect():
    # the test bed's joint_state_broadcaster stamps with the controller's clock, off the
    # setpoints' grid: each measurement is compared with the setpoint in effect at its stamp
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    rec = Recording()
    t0 = 1_798_108_770_310_000_000
    t = t0 + np.arange(1000) * MS
    x = 0.39345 + 1e-5 * np.arange(1000)          # the setpoint moves 10 um per ms
    rec.task.add(t, np.column_stack([x, np.full(1000, 0.66923), np.zeros(1000),
                                     np.zeros(1000)]))
    k = np.arange(0, 990, 7)
    rec.measured = [(int(t0 + j * MS + 300_000), x[j], 0.66923, 0.0) for j in k]
    rec.measured.append((int(t0 + 1200 * MS), x[-1], 0.66923, 0.0))   # past the end
    s = analyze(rec, mech, DeltaActuator.for_mechanism(mech), [0.0, 1.0])
    assert (s.matched, s.unmatched) == (len(k), 1)
    assert s.max_dxy <= 1e-12
