"""
Accuracy report of the paper's 3(P)RRR: workspace, |det A| and gamma at a few poses.

Run ``rrr-accuracy-report`` (or ``python -m rrr_redundancy.study.report``). SI inside; the report
prints mm and degrees as the paper does. det A is in the squared-distance convention of
:mod:`rrr_redundancy.mechanism`.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from ..config import config_file
from ..mechanism import Mechanism
from ..optimize import optimal_delta

#: (x m, y m, phi deg) sample poses: the base centroid and poses towards the singularity loci
SAMPLE_POSES = (
    (0.6, 0.34641016151377546, 0.0),
    (0.4, 0.25, 0.0),
    (0.8, 0.25, 0.0),
    (0.6, 0.55, 0.0),
    (0.45, 0.35, -40.0),
    (0.75, 0.35, 40.0),
    (0.6, 0.2, 40.0),
)
DET_MIN = 0.01        # lambda_1,min of the paper, on |det A|
GAMMA_MAX = 0.75e-3   # lambda_2,max of the paper (0.75 mm)


def _table(header, rows):
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(header)]
    line = '| ' + ' | '.join(str(h).rjust(w) for h, w in zip(header, widths)) + ' |'
    sep = '|' + '|'.join('-' * (w + 1) + ':' for w in widths) + '|'
    body = ['| ' + ' | '.join(str(c).rjust(w) for c, w in zip(r, widths)) + ' |' for r in rows]
    return '\n'.join([line, sep] + body)


def workspace_rows(mech, phis_deg, deltas, step):
    """Areas (m^2) of the reachable, |det A| >= 0.01 and gamma <= 0.75 mm regions."""
    x = np.arange(-0.3, 1.5 + step / 2, step)
    y = np.arange(-0.4, 1.4 + step / 2, step)
    cell = step * step
    rows = []
    for phi in phis_deg:
        for d in deltas:
            wm = mech.workspace_map(x, y, math.radians(phi), d)
            reach = wm.reachable
            with np.errstate(invalid='ignore'):
                good_det = reach & (np.abs(wm.det_a) >= DET_MIN)
                good_gamma = reach & (wm.gamma <= GAMMA_MAX)
            rows.append((f'{phi:+.0f}', f'{d:+.2f}', f'{reach.sum() * cell:.4f}',
                         f'{good_det.sum() * cell:.4f}', f'{good_gamma.sum() * cell:.4f}'))
    return rows


def pose_rows(mech):
    rows = []
    rigid = mech.non_redundant()
    for x, y, phi_deg in SAMPLE_POSES:
        pose = (x, y, math.radians(phi_deg))
        g3 = rigid.gain(pose, None)
        det0 = mech.det_a(pose, 0.0)
        g0 = mech.gain(pose, 0.0)
        opt = optimal_delta(mech, pose)
        if math.isfinite(opt.gamma):
            det1 = mech.det_a(pose, opt.delta)
            gain = 100.0 * (opt.gamma - g3) / g3 if math.isfinite(g3) else -100.0
            opt_cols = (f'{opt.delta:+.4f}', f'{abs(det1):.4f}', f'{opt.gamma * 1e3:.4f}',
                        f'{gain:+.1f}')
        else:
            opt_cols = ('-', '-', 'unreachable', '-')
        rows.append((f'({x:.3f}, {y:.3f}, {phi_deg:+.0f})', _fmt(abs(det0), 4),
                     _fmt(g3 * 1e3, 4), _fmt(g0 * 1e3, 4)) + opt_cols)
    return rows


def _fmt(v, digits):
    return 'n/a' if math.isnan(v) else ('inf' if math.isinf(v) else f'{v:.{digits}f}')


def main(argv=None):
    """Print the report; returns the process exit code."""
    parser = argparse.ArgumentParser(prog='rrr-accuracy-report',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--mechanism', help='mechanism YAML (default: config/mechanism.yaml)')
    parser.add_argument('--grid', type=float, default=0.01,
                        help='workspace grid step in m (default 0.01)')
    args = parser.parse_args(argv)
    if not args.grid > 0.0:
        parser.error(f'--grid must be positive, got {args.grid}')
    t0 = time.perf_counter()
    mech = Mechanism.from_yaml(args.mechanism or config_file('mechanism.yaml'))
    out = sys.stdout
    print('# Accuracy report: 3(P)RRR of Kotlarski et al. (ICRA 2010)\n', file=out)
    print(f'{mech!r}', file=out)
    err = mech.joint_errors
    print(f'joint errors: revolute {np.degrees(err[:3]).round(4).tolist()} deg, prismatic '
          f'{(err[3:] * 1e6).round(1).tolist()} um\n', file=out)
    print('det A: squared-distance constraints f_i = |P_i - M_i|^2 - l_i2^2, SI units.\n'
          'gamma: eq. 6 with eq. 7 as printed, in mm. 3RRR: delta locked at 0, its error not '
          'counted.\n', file=out)
    print(f'## Workspace (grid {args.grid * 1e3:.0f} mm), areas in m^2\n', file=out)
    print(_table(('phi [deg]', 'delta [m]', 'reachable', 'abs det A >= 0.01',
                  'gamma <= 0.75 mm'),
                 workspace_rows(mech, (-40.0, 0.0, 40.0), (-0.25, 0.0, 0.25), args.grid)),
          file=out)
    print('\n## Sample poses: symmetric delta = 0 and the optimal delta (eq. 8)\n', file=out)
    print(_table(('pose (x m, y m, phi deg)', 'abs det A, d=0', 'gamma 3RRR [mm]',
                  'gamma d=0 [mm]', 'delta_opt [m]', 'abs det A, opt', 'gamma opt [mm]',
                  'eta vs 3RRR [%]'), pose_rows(mech)), file=out)
    print(f'\n(computed in {time.perf_counter() - t0:.2f} s)', file=out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
