"""Unit tests of the --params-file check that every node runs before rclpy.init."""

import pytest

from rrr_redundancy.config import config_file
from rrr_redundancy.nodes.params_file import (check_params_file, check_params_files,
                                              node_renames, params_files, ros_arguments)


def test_the_ros_arguments_and_their_params_files_are_found():
    argv = ['node', '--hardware', '--ros-args', '-p', 'a:=1', '--params-file', 'x.yaml',
            '--', 'plain', '--ros-args', '--params-file', 'y.yaml', '-r', '__node:=kin2',
            '-r', 'kinematics:__node:=kin3', '-r', '/a:=/b']
    assert ros_arguments(argv)[:2] == ['-p', 'a:=1'] and 'plain' not in ros_arguments(argv)
    assert params_files(argv) == ['x.yaml', 'y.yaml']
    assert node_renames(argv) == ['kin2', 'kin3']
    assert params_files(['node', '--params-file', 'outside.yaml']) == []   # not a ROS arg


@pytest.mark.parametrize('name', ['mock.yaml', 'testbed.yaml'])
def test_the_installed_params_files_pass(name):
    check_params_file(str(config_file(name)))


@pytest.mark.parametrize('text, words', [
    (None, 'No such file'),
    ('kinematics:\n  ros__parameters:\n    det_hard: [1, 2\n', 'not valid YAML'),
    ('kinematics:\n  ros__parameters:\n  - 1\n  bad\n', 'at line'),
    ('', 'must map node names'),
    ('- kinematics\n', 'must map node names'),
    ('kinematics:\n  det_hard: 0.003\n', "'kinematics' has no ros__parameters"),
    ('kinematic:\n  ros__parameters:\n    det_hard: 0.003\n', "unknown node name 'kinematic'"),
    ('/robot/kinematic:\n  ros__parameters: {}\n', "unknown node name '/robot/kinematic'"),
])
def test_a_bad_params_file_is_refused_in_one_line_naming_it(tmp_path, text, words):
    path = tmp_path / 'p.yaml'
    if text is not None:
        path.write_text(text, encoding='utf-8')
    with pytest.raises(ValueError) as exc:
        check_params_file(str(path))
    msg = str(exc.value)
    assert words in msg and str(path) in msg and '\n' not in msg, msg


def test_namespaces_wildcards_and_renamed_nodes_pass(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters: {use_sim_time: false}\n'
                    '/robot_a/kinematics:\n  ros__parameters: {det_hard: 0.003}\n'
                    'robot_b/*:\n  ros__parameters: {}\n'
                    'kin2:\n  ros__parameters: {}\n', encoding='utf-8')
    with pytest.raises(ValueError, match="unknown node name 'kin2'"):
        check_params_files(['n', '--ros-args', '--params-file', str(path)])
    check_params_files(['n', '--ros-args', '--params-file', str(path), '-r', '__node:=kin2'])


def test_a_typo_after_a_namespace_wildcard_is_refused(tmp_path):
    # the shipped files name their nodes /**/<node>: a typo there is caught too
    path = tmp_path / 'p.yaml'
    path.write_text('/**/kinematic:\n  ros__parameters: {det_hard: 0.003}\n',
                    encoding='utf-8')
    with pytest.raises(ValueError, match=r"unknown node name '/\*\*/kinematic'"):
        check_params_file(str(path))
