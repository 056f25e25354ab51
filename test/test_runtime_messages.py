"""Unit tests of the message conversions (messages built, never sent)."""

import math

import pytest

from rrr_redundancy.runtime.messages import (from_ns, joint_state, joint_values, parse_state,
                                             planar, pose_msg, quaternion_to_yaw, to_ns,
                                             trajectory_from_vertices, vertices_msg)
from rrr_redundancy.trajectories import polygon


def test_stamps_round_trip_exactly():
    for ns in (0, 1, 999_999_999, 1_797_143_841_597_770_560):
        assert to_ns(from_ns(ns)) == ns


@pytest.mark.parametrize('yaw', [0.0, 0.3, -1.2, math.pi - 1e-9])
def test_planar_pose_round_trip(yaw):
    p = planar(pose_msg((0.1, -0.2, yaw)))
    assert p[:2] == (0.1, -0.2) and p[2] == pytest.approx(yaw, abs=1e-12)
    assert quaternion_to_yaw(pose_msg((0, 0, yaw)).orientation) == pytest.approx(yaw, abs=1e-12)


def test_vertices_rebuild_the_exact_trajectory():
    traj = polygon([[0.45, 0.45], [0.75, 0.45], [0.55, 0.25]], [0.0, 0.1, -0.2], 1.5)
    back = trajectory_from_vertices(vertices_msg(traj, 123))
    assert (back.vertices == traj.vertices).all()
    assert back.durations == pytest.approx(traj.durations, abs=1e-12)   # to the ns
    assert back.phi == pytest.approx(traj.phi, abs=1e-12)
    with pytest.raises(ValueError):
        trajectory_from_vertices(vertices_msg(traj, 0).__class__())


def test_joint_state_helpers_and_state_strings():
    msg = joint_state(['a', 'delta'], [1.0, 2.0], [0.5, 0.25], 7)
    assert joint_values(msg, ['delta']) == {'delta': (2.0, 0.25)}
    assert joint_values(msg, ['missing']) is None
    assert parse_state('waiting_at_vertex 2 segment=2 rate=0.0') == \
        ('waiting_at_vertex', 2, {'segment': '2', 'rate': '0.0'})
    assert parse_state('idle strategy=none')[:2] == ('idle', None)
