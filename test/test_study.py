"""The study (Table II, figures) and the reconstruction of the paper's triangles."""

import json
import math

import numpy as np
import pytest
from rrr_redundancy import study
from rrr_redundancy.config import config_file
from rrr_redundancy.mechanism import Mechanism
from rrr_redundancy.study import reconstruct
from rrr_redundancy.trajectories import load_trajectories

TRAJ = load_trajectories(config_file('trajectories.yaml'))


@pytest.mark.parametrize('name', ['t_I', 't_II', 't_III'])
def test_configured_triangles_reproduce_the_3rrr_column(name):
    """Every finite 3RRR cell within 2 % of Table II; t_II singular at -40 deg only."""
    res = reconstruct.describe(name, 'right', TRAJ[name].vertices[:-1])
    assert reconstruct.max_residual(res) <= 2.0
    for phi in reconstruct.PHIS_DEG:
        assert res.cells[phi][2] == (name == 't_II' and phi == -40.0)
    # clockwise, as the paper travels them
    v = TRAJ[name].vertices
    area2 = np.sum(v[:-1, 0] * v[1:, 1] - v[1:, 0] * v[:-1, 1])
    assert area2 < 0


def test_the_all_left_working_mode_does_not_fit():
    # the mirror image of the all-right fit: the table's signs decide the working mode
    res = reconstruct.describe('t_I', 'left', TRAJ['t_I'].vertices[:-1])
    assert reconstruct.max_residual(res) > 10.0


def test_refit_from_a_fixed_seed_reaches_the_same_residual():
    res = reconstruct.fit_triangle('t_II', 'right', seed=0, maxiter=300)
    assert res.cells[-40.0][2]                       # singular, as in the paper
    assert reconstruct.max_residual(res) < 0.05
    configured = reconstruct.describe('t_II', 'right', TRAJ['t_II'].vertices[:-1])
    for phi in (0.0, 40.0):
        np.testing.assert_allclose(res.residual_pct[phi], configured.residual_pct[phi],
                                   atol=0.05)
    np.testing.assert_allclose(res.vertices, TRAJ['t_II'].vertices[:-1], atol=1e-3)


def test_the_t_i_worst_error_is_late_near_the_left_corner():
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    t, pose, near = reconstruct.worst_point(mech, TRAJ['t_I'])
    assert 1.0 <= t <= 1.3
    v = TRAJ['t_I'].vertices[:-1]
    assert near == int(np.argmin(v[:, 0]))           # the left-most corner


def test_study_records_follow_the_json_contract(tmp_path, capsys):
    assert study.main(['--out', str(tmp_path), '--trajectory', 't_II', '--no-figures']) == 0
    out = capsys.readouterr().out
    assert '| t_II | -40 | dxy_m | inf |' in out
    records = json.loads((tmp_path / 'table.json').read_text())
    assert {r['strategy'] for r in records} == set(study.STUDY_STRATEGIES) | {
        'discrete_orientation'}
    for r in records:
        assert set(study.JSON_KEYS) <= set(r)
    rec = {(r['phi_deg'], r['strategy']): r for r in records}
    base = rec[(-40.0, 'none')]
    assert base['singular'] is True and base['max_dxy_mm'] == 'Infinity'
    disc = rec[(-40.0, 'discrete')]
    assert disc['singular'] is False and disc['eta_dxy_pct'] is None
    assert len(disc['deltas']) == 3 and isinstance(disc['switches'], int)
    assert rec[(0.0, 'continuous_optimal')]['deltas'] is None
    # eta recomputed from the absolute values
    d0, b0 = rec[(0.0, 'discrete')], rec[(0.0, 'none')]
    assert d0['eta_dxy_pct'] == pytest.approx(100 * (d0['max_dxy_mm'] / b0['max_dxy_mm'] - 1))
    csv_lines = (tmp_path / 'table.csv').read_text().splitlines()
    assert len(csv_lines) == 1 + len(records)
    assert 'Beside the paper' in (tmp_path / 'table.md').read_text()


def test_study_figures_are_written(tmp_path):
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    records, results = study.run_study(mech, config_file('trajectories.yaml'), names=['t_I'])
    from rrr_redundancy.study import figures
    figures.make_all(mech, config_file('trajectories.yaml'), results, tmp_path, names=['t_I'])
    for name in ('fig3_workspace.png', 'fig4_t_I_phi0.png', 'fig5_orientation.png'):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 20_000


def test_progress_bar_on_a_terminal_and_plain_lines_otherwise():
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True
    tty, plain = Tty(), io.StringIO()
    for stream in (tty, plain):
        bar = study.Progress(8, 'x', stream)
        for _ in range(8):
            bar.step('work')
    assert '\r' in tty.getvalue() and '8/8' in tty.getvalue()
    assert '\r' not in plain.getvalue() and '100%' in plain.getvalue()
    assert len(plain.getvalue().splitlines()) <= 5


def test_paper_table_is_complete():
    assert len(study.PAPER_TABLE) == 9
    for (name, phi), (base, etas) in study.PAPER_TABLE.items():
        assert len(etas) == 5
        assert math.isinf(base[0]) == (name == 't_II' and phi == -40.0)


@pytest.mark.parametrize('name', ['t_I', 't_II', 't_III'])
def test_all_left_with_mirrored_triangles_fits_with_the_40_deg_rows_swapped(name):
    """The working mode is a reading of the phi labels, not a result of the fit."""
    verts = TRAJ[name].vertices[:-1]
    mirrored = np.column_stack([1.2 - verts[:, 0], verts[:, 1]])[::-1]   # clockwise again
    right = Mechanism.paper(working_mode=('right',) * 3)
    left = Mechanism.paper(working_mode=('left',) * 3)
    a = reconstruct.triangle_errors(right, verts, (-40.0, 0.0, 40.0), n=200)
    b = reconstruct.triangle_errors(left, mirrored, (40.0, 0.0, -40.0), n=200)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-12)
    # and the all-left mode with the triangles as printed does not fit
    res = reconstruct.describe(name, 'left', verts)
    assert reconstruct.max_residual(res) > 10.0
