"""The rest-to-rest time laws of the trajectories, compared at equal motion time."""

import numpy as np
import pytest
from rrr_redundancy.trajectories import cubic, polygon, quintic, TIME_LAWS, trapezoidal

TRIANGLE = [(0.39, 0.67), (0.45, 0.30), (0.18, 0.51)]


@pytest.mark.parametrize('name', sorted(TIME_LAWS))
def test_every_law_is_rest_to_rest_and_its_derivatives_match(name):
    tau = np.linspace(0.0, 1.0, 20001)
    s, ds, dds = TIME_LAWS[name](tau)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0, abs=1e-15)
    assert ds[0] == 0.0 and ds[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(s) >= 0.0)
    np.testing.assert_allclose(np.gradient(s, tau)[1:-1], ds[1:-1], atol=2e-4)
    # the acceleration where it is continuous (the trapezoid steps at tau = 1/3 and 2/3)
    smooth = np.abs(tau - 1 / 3) > 1e-3
    smooth &= np.abs(tau - 2 / 3) > 1e-3
    np.testing.assert_allclose(np.gradient(ds, tau)[1:-1][smooth[1:-1]],
                               dds[1:-1][smooth[1:-1]], atol=2e-3)


def test_the_laws_are_the_textbook_ones():
    assert quintic(0.5)[1] == pytest.approx(1.875)
    assert cubic(0.5)[1] == pytest.approx(1.5) and cubic(0.0)[2] == pytest.approx(6.0)
    s, ds, dds = trapezoidal(np.array([1 / 6, 0.5, 5 / 6]))
    np.testing.assert_allclose(ds, [0.75, 1.5, 0.75])
    np.testing.assert_allclose(dds, [4.5, 0.0, -4.5])
    assert s[1] == pytest.approx(0.5)


def test_a_trajectory_keeps_its_path_and_timing_under_another_law():
    quin = polygon(TRIANGLE, 0.3, 1.5)
    assert quin.time_law == 'quintic'
    for law in ('cubic', 'trapezoidal'):
        other = quin.with_time_law(law)
        assert other.time_law == law and other.with_phi(0.0).time_law == law
        np.testing.assert_array_equal(other.durations, quin.durations)
        np.testing.assert_allclose(other.at(other.vertex_times).pose, quin.at(
            quin.vertex_times).pose, atol=1e-12)
        mid = quin.vertex_times[:-1] + 0.25 * quin.durations
        assert not np.allclose(other.at(mid).pose, quin.at(mid).pose)
        seg = other.segments[1]
        np.testing.assert_allclose(seg.pose_at(0.1), other.at(seg.t0 + 0.1).pose[0])
        np.testing.assert_allclose(seg.poses(5), other.at(seg.t0 + np.linspace(
            0.0, seg.duration, 5)).pose, atol=1e-12)
        assert other.max_speed() == pytest.approx(0.8 * quin.max_speed())


def test_an_unknown_law_is_refused_by_name():
    with pytest.raises(ValueError, match="time_law must be one of .* got 'sine'"):
        polygon(TRIANGLE, 0.0, 1.5).with_time_law('sine')


def test_the_time_law_round_trips_through_the_yaml_format(tmp_path):
    import yaml
    from rrr_redundancy.trajectories import load_trajectories
    traj = polygon(TRIANGLE, 0.3, 1.5, name='tri').with_time_law('trapezoidal')
    path = tmp_path / 'trajectories.yaml'
    path.write_text(yaml.safe_dump({'trajectories': {'tri': traj.to_dict()}}))
    back = load_trajectories(path)['tri']
    assert back.time_law == 'trapezoidal'
    np.testing.assert_allclose(back.at([0.2, 0.9]).pose, traj.at([0.2, 0.9]).pose, atol=1e-12)
    path.write_text(yaml.safe_dump({'trajectories': {'tri': {**traj.to_dict(),
                                                             'time_law': 'sine'}}}))
    with pytest.raises(ValueError, match="time_law must be one of .* got 'sine'"):
        load_trajectories(path)
