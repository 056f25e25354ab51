"""
A run recorded into bags and analysed: every message is there, the metrics are the monitor's.

The suite runs one process per node; the package's bag_recorder (rosbags) and a plain rclpy
recorder (test/plain_recorder.py, the mcap library, no parameter snapshot: like
``ros2 bag record -s mcap``, into one bare .mcap file) record the same run, each as its own
process. The bag_recorder's bag is read back and decoded with mcap_ros2, the other library
than the one that wrote it; both are analysed with rrr_redundancy.analysis (mcap); copies are
cut off, stripped of a topic, or stamped off the setpoints' grid, and analysed again.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from conftest import close_session, make_session, start_suite
import pytest
from rrr_redundancy.recording import DATA_PLANE


DURATION = 1.5
HERE = Path(__file__).resolve().parent


def _wait_for_lines(path, words, timeout):
    deadline = time.monotonic() + timeout
    while True:
        text = path.read_text(encoding='utf-8') if path.exists() else ''
        if all(w in text for w in words):
            return
        assert time.monotonic() < deadline, f'{path.name} after {timeout} s:\n{text}'
        time.sleep(0.1)


@pytest.fixture(scope='module')
def recorded(ros_context, process_group, tmp_path_factory):
    """Record one discrete run with both recorders; return the bags and the monitor's view."""
    from rrr_redundancy.actuator import DeltaActuator
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    from rrr_redundancy.runtime.summary import analyze
    from rrr_redundancy.testing.run_mock import wait_recording
    out = tmp_path_factory.mktemp('bags')
    bag, plain, plain_log = out / 'run', out / 'plain.mcap', out / 'plain_recorder.log'
    process_group.start('bag_recorder', {'output': str(bag)})
    proc = None
    try:
        traj = start_suite(process_group, DURATION)
        session = make_session(ros_context, process_group, name='recording_monitor')
        try:
            session.wait_ready(timeout=30.0)
            # the plain recorder joins a running suite, as ros2 bag record usually does: it
            # never sees the nodes declare their parameters (had it started first, it would
            # have their declarations on /parameter_events, depending on which process
            # matched first)
            with open(plain_log, 'w', encoding='utf-8') as log:
                proc = subprocess.Popen(
                    [sys.executable, str(HERE / 'plain_recorder.py'), str(plain)],
                    stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                    env=dict(process_group.env, PYTHONPATH=str(HERE.parent)),
                    start_new_session=True)       # (the package of this tree)
            wait_recording(session, 30.0)
            _wait_for_lines(plain_log, [f'receiving {t}\n' for t in DATA_PLANE], 30.0)
            session.spin_until(lambda: session.diagnostics('redundancy_manager').get(
                'planned_switches', '') != '', 10.0, "the manager's plan")
            rec = session.run(timeout=60.0)
            session.spin_for(1.1)                      # the manager's diagnostics after it
            prediction = dict(session.diagnostics('redundancy_manager'))
            recorder = dict(session.diagnostics('bag_recorder'))
        finally:
            close_session(session)
        assert process_group.kill('bag_recorder', signal.SIGINT, timeout=10.0) == 0
        os.kill(proc.pid, signal.SIGINT)
        assert proc.wait(10.0) == 0, plain_log.read_text(encoding='utf-8')
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait(5.0)
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    summary = analyze(rec, mech, DeltaActuator.for_mechanism(mech), traj.vertex_times)
    assert summary.completed
    return {'bag': bag, 'plain': plain, 'summary': summary, 'prediction': prediction,
            'recorder': recorder, 'out': out}


def test_every_message_of_the_bag_is_read_back_by_the_other_library(recorded):
    # written with rosbags (its metadata.yaml counts), read and decoded with mcap_ros2
    from mcap_ros2.reader import read_ros2_messages
    import yaml
    bag = recorded['bag']
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['storage_identifier'] == 'mcap' and meta['version'] == 9
    listed = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    counts = {}
    for m in read_ros2_messages(str(bag / meta['relative_file_paths'][0])):
        counts[m.channel.topic] = counts.get(m.channel.topic, 0) + 1
        assert m.ros_msg is not None
    assert counts == {t: n for t, n in listed.items() if n}
    assert sum(counts.values()) == meta['message_count']
    for topic in DATA_PLANE + ('/parameter_events', '/diagnostics', '/ee_pose_measured'):
        assert counts.get(topic, 0) > 0, topic
    # every node's parameters, snapshotted at the start
    from rrr_redundancy.analysis import read_bag
    from rrr_redundancy.analysis.run import parameters_of
    params = parameters_of(read_bag(str(bag)))
    assert params['redundancy_manager']['strategy'] == 'discrete'
    assert params['trajectory_planner']['duration'] == DURATION
    assert {'kinematics', 'mock_driver'} <= set(params)


def _every_measurement_of_the_motion(m, s):
    """Assert that both summaries pair every 100 Hz measurement of the same motion."""
    assert m.duration == pytest.approx(s.duration, abs=1e-9)
    for n in (m.matched, s.matched):
        assert n >= 100 * s.duration - 2, (m.matched, s.matched, s.duration)


def _same_as_the_monitor(analysis, recorded):
    s, p = recorded['summary'], recorded['prediction']
    assert len(analysis.runs) == 1, analysis.problems
    run = analysis.runs[0]
    assert run.completed and run.strategy == 'discrete' and run.fault == ''
    m = run.summary
    assert m.switches == s.switches
    # the run's bounds differ: the bag's are the start and done states as the recorder
    # received them (late when the recorder's process waited for a core), the monitor's its
    # own start call and 0.5 s after done; so do the measurements at rest outside the
    # motion. Both hold every measurement of the motion itself
    _every_measurement_of_the_motion(m, s)
    assert m.reconfiguration_time == pytest.approx(s.reconfiguration_time, abs=1e-9)
    assert (m.max_dxy, m.max_dphi) == (s.max_dxy, s.max_dphi)
    assert m.min_abs_det_a == s.min_abs_det_a
    assert [w.vertex for w in m.windows if w.delta_moved] == \
        [w.vertex for w in s.windows if w.delta_moved]
    assert run.prediction.source == 'diagnostics'
    assert run.prediction.switches == float(p['planned_switches'])
    assert run.prediction.max_dxy == float(p['predicted_max_dxy_m'])
    assert run.measured_from == '/ee_pose_measured'
    assert [t.joint for t in run.tracking] == ['theta_1', 'theta_2', 'theta_3', 'delta']
    assert all(t.samples > 100 for t in run.tracking)
    return run


def test_the_metrics_of_the_bag_are_those_of_the_monitor(recorded):
    from rrr_redundancy.analysis import analyze_bag
    a = analyze_bag(str(recorded['bag']))
    assert a.problems == []
    run = _same_as_the_monitor(a, recorded)
    # the model's first-order prediction per segment, beside the measured maxima
    assert [g.segment for g in run.segments] == [0, 1, 2]
    assert all(g.samples > 10 and g.max_dxy <= g.predicted_dxy for g in run.segments)


def test_a_bag_of_a_plain_recorder_is_analysed_alike(recorded):
    from rrr_redundancy.analysis import analyze_bag
    a = analyze_bag(str(recorded['plain']))
    # like ros2 bag record: no parameter snapshot, and no parameter changed during the run
    assert [p for p in a.problems if '/parameter_events' not in p] == []
    assert any('no parameters of the redundancy_manager' in p for p in a.runs[0].problems)
    _same_as_the_monitor(a, recorded)


def test_a_bag_cut_off_mid_run_is_reported_with_what_it_holds(recorded, tmp_path):
    from rrr_redundancy.analysis.cli import main
    src = recorded['bag'] / 'run.mcap'
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = src.read_bytes()
    (cut / 'cut.mcap').write_bytes(data[:len(data) // 2])
    out = tmp_path / 'report'
    status = main([str(cut), '--out', str(out)], out=open(os.devnull, 'w'))
    assert status in (0, 1)
    text = (out / 'cut.md').read_text(encoding='utf-8')
    assert 'cut off after' in text and 'no metadata.yaml' in text
    from rrr_redundancy.analysis import analyze_bag
    a = analyze_bag(str(cut))
    full = analyze_bag(str(recorded['bag']))
    n = sum(a.topics.values())
    assert 0 < n < sum(full.topics.values())
    # the messages before the cut are those of the whole bag, up to the cut
    assert all(a.topics.get(t, 0) <= full.topics[t] for t in a.topics)
    if a.runs:                          # a run cut before its end says so
        assert a.runs[0].completed or any('did not reach done' in p
                                          for p in a.runs[0].problems)


def test_rrr_analyze_writes_reports_figures_and_the_comparison(recorded):
    from rrr_redundancy.analysis.cli import main
    out = recorded['out'] / 'reports'
    assert main([str(recorded['bag']), str(recorded['plain']), '--out', str(out)],
                out=open(os.devnull, 'w')) == 0
    for name in ('run.md', 'run_run1.png', 'plain.md', 'plain_run1.png', 'comparison.md'):
        assert (out / name).stat().st_size > 0, name
    table = (out / 'comparison.md').read_text(encoding='utf-8')
    assert table.count('| discrete | yes |') == 2
    assert '![run 1](run_run1.png)' in (out / 'run.md').read_text(encoding='utf-8')


DROPPED = DATA_PLANE + ('/diagnostics', '/parameter_events', '/ee_pose_measured')


@pytest.mark.parametrize('dropped', DROPPED)
def test_a_bag_without_a_topic_is_reported_with_what_can_be_computed(recorded, tmp_path, dropped):
    from rrr_redundancy.analysis import analyze_bag, read_bag
    from rrr_redundancy.analysis.report import markdown
    from rrr_redundancy.recording import BagWriter
    full = read_bag(str(recorded['bag']))
    with BagWriter(str(tmp_path / 'part')) as w:
        for topic, msgs in full.messages.items():
            if topic != dropped:
                for t, data in msgs:
                    w.write(topic, t, data, full.types[topic])
    a = analyze_bag(str(tmp_path / 'part'))
    text = markdown(a)
    assert any(dropped in p for p in a.problems) or dropped == '/ee_pose_measured', a.problems
    if dropped == '/ee_pose_measured':          # the test bed's case: forward kinematics
        run = a.runs[0]
        assert run.measured_from == 'forward kinematics of /joint_states'
        s = recorded['summary']
        assert run.summary.max_dxy == pytest.approx(s.max_dxy, rel=1e-6, abs=1e-9)
        assert run.summary.max_dphi == pytest.approx(s.max_dphi, rel=1e-6, abs=1e-9)
    assert text.startswith('# Run analysis')


def test_joint_states_stamped_off_the_grid_are_paired_with_the_setpoint_in_effect(recorded,
                                                                                  tmp_path):
    # the test bed's broadcaster stamps with the controller's clock: the same run with its
    # /joint_states 0.3 ms off the 1 ms grid, and no /ee_pose_measured (forward kinematics)
    from rrr_redundancy.analysis import analyze_bag, read_bag
    from rrr_redundancy.recording import BagWriter
    from rrr_redundancy.runtime.cdr import decode_joint_state, encode_joint_state
    full = read_bag(str(recorded['bag']))
    with BagWriter(str(tmp_path / 'off')) as w:
        for topic, msgs in full.messages.items():
            if topic == '/ee_pose_measured':
                continue
            for t, data in msgs:
                if topic == '/joint_states':
                    js = decode_joint_state(data)
                    data = encode_joint_state(js.stamp_ns + 300_000, js.frame_id, js.name,
                                              js.position, js.velocity, js.effort)
                w.write(topic, t, data, full.types[topic])
    run = analyze_bag(str(tmp_path / 'off')).runs[0]
    s = recorded['summary']
    assert run.measured_from == 'forward kinematics of /joint_states'
    _every_measurement_of_the_motion(run.summary, s)
    assert run.summary.max_dxy == pytest.approx(s.max_dxy, rel=1e-6, abs=1e-9)
    assert run.summary.max_dphi == pytest.approx(s.max_dphi, rel=1e-6, abs=1e-9)
