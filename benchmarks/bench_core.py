#!/usr/bin/env python3
"""
Speed of the numerical core; prints a Markdown table.

    python benchmarks/bench_core.py [--poses 100000] [--repeat 7]

1. gamma over a batch of random reachable poses: ``Mechanism.gain`` against a straightforward
   numpy version (trigonometric inverse kinematics, stacked A and B, ``np.linalg.solve`` on the
   stacked 3x3 systems, eq. 7 as a stacked matrix product) measured in the same run; both give
   the same numbers (checked here).
2. One pose: inverse kinematics, J and gamma (``Mechanism.evaluate``, the path the kinematics
   node uses), the three separate calls, ``gain`` alone and one local forward kinematics step.

Runs on one core: BLAS threads are pinned to 1 before numpy is imported.
"""

import os

for _var in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')

import argparse  # noqa: E402, I100
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from rrr_redundancy.mechanism import Mechanism  # noqa: E402


def straightforward_gamma(mech, poses, delta):
    """Compute gamma the textbook way, one stacked 3x3 solve per pose (the reference)."""
    phi = poses[:, 2]
    c, s = np.cos(phi), np.sin(phi)
    rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)          # (n, 2, 2)
    pts = np.einsum('nij,kj->nki', rot, mech.platform_points)                  # (n, 3, 2)
    plat = poses[:, None, :2] + pts
    base = np.broadcast_to(mech.base_joints, plat.shape).copy()
    base[:, 0, 0] += delta                                                     # G1 on alpha=0
    d = plat - base
    r = np.linalg.norm(d, axis=-1)
    l1, l2 = mech.base_link_lengths, mech.coupler_link_lengths
    sigma = np.array([1.0 if m == 'left' else -1.0 for m in mech.working_mode])
    ang = np.arctan2(d[..., 1], d[..., 0])
    elbow = np.arccos((l1 ** 2 + r ** 2 - l2 ** 2) / (2 * l1 * r))
    theta = ang + sigma * elbow
    link = l1[:, None] * np.stack([np.cos(theta), np.sin(theta)], -1)
    e = plat - base - link
    a = 2 * np.concatenate([e, (pts[..., 0] * e[..., 1] - pts[..., 1] * e[..., 0])[..., None]],
                           -1)
    b = np.zeros((len(poses), 3, 4))
    b[:, np.arange(3), np.arange(3)] = -2 * (link[..., 0] * e[..., 1] - link[..., 1] * e[..., 0])
    b[:, 0, 3] = -2 * e[:, 0, 0]
    jac = -np.linalg.solve(a, b)
    v = pts[:, 1] - pts[:, 0]
    beta = np.arctan2(v[:, 1], v[:, 0])
    cb, sb = np.cos(beta), np.sin(beta)
    h = np.zeros((len(poses), 3, 3))
    h[:, 0, 0], h[:, 0, 1] = cb, sb
    h[:, 1, 0], h[:, 1, 1] = -sb, cb
    h[:, 2, 0], h[:, 2, 1], h[:, 2, 2] = -sb, cb, np.linalg.norm(v, axis=-1)
    return np.linalg.norm(np.abs(h @ jac) @ mech.joint_errors, axis=-1)


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def per_call(fn, n):
    times = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        fn()
        times[i] = time.perf_counter() - t0
    return np.median(times) * 1e6, np.percentile(times, 99) * 1e6


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--poses', type=int, default=100_000)
    parser.add_argument('--repeat', type=int, default=7)
    parser.add_argument('--calls', type=int, default=20_000)
    args = parser.parse_args(argv)
    mech = Mechanism.paper()
    rng = np.random.default_rng(0)
    m = 3 * args.poses
    cand = np.column_stack([rng.uniform(0.2, 1.0, m), rng.uniform(0.0, 0.9, m),
                            rng.uniform(-0.8, 0.8, m)])
    cdelta = rng.uniform(-0.5, 0.5, m)
    keep = np.isfinite(mech.gain(cand, cdelta))
    poses, delta = cand[keep][:args.poses], cdelta[keep][:args.poses]
    assert len(poses) == args.poses, 'not enough reachable poses drawn'

    ours = mech.gain(poses, delta)
    ref = straightforward_gamma(mech, poses, delta)
    err = float(np.max(np.abs(ours - ref) / ref))
    t_ours, med_ours = best_of(lambda: mech.gain(poses, delta), args.repeat)
    t_ref, med_ref = best_of(lambda: straightforward_gamma(mech, poses, delta), args.repeat)

    pose = tuple(poses[0])
    d0 = float(delta[0])
    theta = mech.inverse_kinematics(pose, d0)[0]
    guess = (pose[0] + 1e-4, pose[1] - 1e-4, pose[2] + 1e-4)
    single = [
        ('evaluate (IK, J, gamma, errors, det A)', lambda: mech.evaluate(pose, d0)),
        ('inverse_kinematics + jacobian + gain',
         lambda: (mech.inverse_kinematics(pose, d0), mech.jacobian(pose, d0),
                  mech.gain(pose, d0))),
        ('gain', lambda: mech.gain(pose, d0)),
        ('forward_kinematics, local (guess)',
         lambda: mech.forward_kinematics(theta, d0, guess=guess)),
        ('forward_kinematics, all assembly modes', lambda: mech.forward_kinematics(theta, d0)),
    ]
    print('## Core benchmark (one core)\n')
    print(f'numpy {np.__version__}, python {sys.version.split()[0]}\n')
    print(f'### gamma over {args.poses} random reachable poses (best and median of '
          f'{args.repeat})\n')
    print('| implementation | best [ms] | median [ms] | poses/s (best) |')
    print('|---|---:|---:|---:|')
    print(f'| Mechanism.gain | {t_ours * 1e3:.1f} | {med_ours * 1e3:.1f} | '
          f'{args.poses / t_ours / 1e6:.2f} M |')
    print(f'| straightforward numpy (np.linalg.solve) | {t_ref * 1e3:.1f} | {med_ref * 1e3:.1f} | '
          f'{args.poses / t_ref / 1e6:.2f} M |')
    print(f'\nspeed-up {t_ref / t_ours:.1f}x (target >= 5x, >= 2 M poses/s); max relative '
          f'difference between the two: {err:.1e}\n')
    print(f'### one pose ({args.calls} calls each)\n')
    print('| call | median [us] | p99 [us] |')
    print('|---|---:|---:|')
    for name, fn in single:
        n = args.calls if 'all assembly' not in name else max(args.calls // 20, 100)
        med, p99 = per_call(fn, n)
        print(f'| {name} | {med:.1f} | {p99:.1f} |')
    met = args.poses / t_ours >= 2e6 and t_ref / t_ours >= 5
    print(f'\nbatch targets met: {"yes" if met else "NO"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
