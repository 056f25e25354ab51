"""
Bags written with rosbags and read with mcap: complete, cut off, out of order, not a bag.

No ROS process runs here: the messages are serialized by rosbags' ROS 2 Jazzy type store,
the bag is read back by rrr_redundancy.analysis (the mcap library), and cross-read by
rosbags' own reader.
"""

import os
import shutil

import pytest
from rrr_redundancy.analysis import BagError, read_bag
from rrr_redundancy.analysis.cli import main as analyze_main
from rrr_redundancy.recording import BagWriter


STRING = 'std_msgs/msg/String'
JOINTS = 'sensor_msgs/msg/JointState'


def _write(path, times=(10, 20, 30, 40, 50)):
    """Write a small bag: the planner's state and joint states; return what was written."""
    with BagWriter(str(path)) as w:
        ts = w.typestore
        String, JointState = ts.types[STRING], ts.types[JOINTS]
        Header, Time = ts.types['std_msgs/msg/Header'], ts.types['builtin_interfaces/msg/Time']
        import numpy as np
        written = []
        for k, t in enumerate(times):
            w.write('/trajectory_planner/state', t, w.serialize(String(data=f's{k}'), STRING))
            js = JointState(header=Header(stamp=Time(sec=0, nanosec=t), frame_id=''),
                            name=['theta_1', 'delta'], position=np.array([0.1 * k, 0.01]),
                            velocity=np.array([0.0, 0.0]), effort=np.array([], dtype=float))
            w.write('/joint_states', t + 1, w.serialize(js, JOINTS))
            written.append(t)
    return written


def test_a_bag_is_read_back_by_both_libraries(tmp_path):
    bag_dir = tmp_path / 'run'
    _write(bag_dir)
    assert sorted(os.listdir(bag_dir)) == ['metadata.yaml', 'run.mcap']
    bag = read_bag(str(bag_dir))
    assert bag.problems == []
    assert bag.types == {'/trajectory_planner/state': STRING, '/joint_states': JOINTS}
    states = bag.decoded('/trajectory_planner/state')
    assert [(t, m.data) for t, m in states] == [(10 * (k + 1), f's{k}') for k in range(5)]
    js = bag.decoded('/joint_states')
    assert [list(m.position) for _, m in js][2] == pytest.approx([0.2, 0.01])
    assert bag.metadata['message_count'] == 10
    from rosbags.rosbag2 import Reader
    with Reader(bag_dir) as reader:
        raw = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
    mine = sorted((topic, t, d) for topic, msgs in bag.messages.items() for t, d in msgs)
    assert sorted(raw) == mine


def test_a_bag_cut_off_gives_the_messages_before_the_cut(tmp_path):
    bag_dir = tmp_path / 'run'
    _write(bag_dir, times=range(1, 20001))        # more than one MCAP chunk (1 MiB)
    mcap = bag_dir / 'run.mcap'
    size = mcap.stat().st_size
    cut = tmp_path / 'cut'
    cut.mkdir()
    with open(mcap, 'rb') as f:
        (cut / 'run.mcap').write_bytes(f.read(size * 2 // 3))
    bag = read_bag(str(cut))
    n = bag.count('/trajectory_planner/state')
    assert 0 < n < 20000
    assert any('cut off after' in p for p in bag.problems), bag.problems
    assert any('no metadata.yaml' in p for p in bag.problems), bag.problems
    times = [t for t, _ in bag.messages['/trajectory_planner/state']]
    assert times == list(range(1, n + 1))        # every message before the cut, in order


def test_messages_out_of_order_are_sorted_and_counted(tmp_path):
    bag_dir = tmp_path / 'run'
    _write(bag_dir, times=(10, 30, 20, 40, 50))
    bag = read_bag(str(bag_dir))
    assert [t for t, _ in bag.messages['/trajectory_planner/state']] == [10, 20, 30, 40, 50]
    assert any('out of order' in p for p in bag.problems), bag.problems


@pytest.mark.parametrize('make, words', [
    (lambda p: None, 'no such file'),
    (lambda p: p.mkdir(), 'not a bag with MCAP storage (no .mcap file)'),
    (lambda p: (p.mkdir(), (p / 'x.db3').write_bytes(b'SQLite')), 'sqlite3 storage'),
    (lambda p: p.write_text('hello'), 'not an MCAP file'),
])
def test_what_is_not_a_bag_is_one_line(tmp_path, capsys, make, words):
    path = tmp_path / 'thing'
    make(path)
    with pytest.raises(BagError) as info:
        read_bag(str(path))
    assert words in str(info.value) and '\n' not in str(info.value)
    assert analyze_main([str(path), '--out', str(tmp_path / 'out')]) == 2
    err = capsys.readouterr().err
    assert err.startswith('rrr-analyze: ') and err.count('\n') == 1 and words in err


def test_a_bag_is_never_written_over(tmp_path):
    bag_dir = tmp_path / 'run'
    bag_dir.mkdir()
    with pytest.raises(BagError, match='exists'):
        BagWriter(str(bag_dir))
    shutil.rmtree(bag_dir)


def test_damaged_messages_are_counted_and_named_in_the_analysis(tmp_path):
    from rrr_redundancy.analysis import analyze_bag
    bag_dir = tmp_path / 'run'
    with BagWriter(str(bag_dir)) as w:
        String = w.typestore.types[STRING]
        w.write('/trajectory_planner/state', 10, w.serialize(String(data='idle'), STRING))
        w.write('/trajectory_planner/state', 20, b'\x00\x01\x00\x00', STRING)  # cut
    a = analyze_bag(str(bag_dir))
    assert any('/trajectory_planner/state: 1 message(s) could not be decoded' in p
               for p in a.problems), a.problems
    assert a.runs == [] and any('missing' in p for p in a.problems)


@pytest.mark.parametrize('noted', [True, False])
def test_a_bag_of_a_suite_in_a_namespace_is_read_as_in_the_root(tmp_path, noted):
    # the recorder notes its namespace in the bag; a bag of `ros2 bag record` is known by
    # the namespace of its one manager state topic. Other names stay as they are.
    with BagWriter(str(tmp_path / 'run')) as w:
        if noted:
            w.set_custom_data('namespace', '/bed_a')
        String = w.typestore.types[STRING]
        for k, topic in enumerate(('/bed_a/redundancy_manager/state',
                                   '/bed_a/trajectory_planner/state', '/bed_b/note')):
            w.write(topic, 10 + k, w.serialize(String(data=f'm{k}'), STRING), STRING)
    bag = read_bag(str(tmp_path / 'run'))
    assert bag.namespace == '/bed_a'
    assert set(bag.types) == {'/redundancy_manager/state', '/trajectory_planner/state',
                              '/bed_b/note'}
    assert [m.data for _, m in bag.decoded('/trajectory_planner/state')] == ['m1']
