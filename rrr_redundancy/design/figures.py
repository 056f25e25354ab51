"""
The figures of ``rrr-design`` (matplotlib, headless): the Pareto front and coverage maps.

Lengths in m, gamma in mm, angles in degrees.
"""

from __future__ import annotations

import math
import pathlib
from typing import List, Sequence, Tuple

import numpy as np

from .criteria import CoverageCriterion
from .space import Design

__all__ = ['coverage_maps', 'front_figure', 'write_figures']


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def front_figure(result, path) -> pathlib.Path:
    """Every evaluated design, the Pareto front, the best and the paper's design."""
    plt = _pyplot()
    pts = np.array([(d.length, v) for d, v in result.archive if math.isfinite(v)])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    if len(pts):
        ax.scatter(pts[:, 0], pts[:, 1], s=4, color='0.7', label='evaluated designs')
    if result.pareto:
        front = np.array([(d.length, v) for d, v in result.pareto])
        ax.step(front[:, 0], front[:, 1], where='post', color='tab:red', lw=1.5,
                label='Pareto front')
        ax.plot(front[:, 0], front[:, 1], 'o', color='tab:red', ms=3)
    d, v = result.paper
    if math.isfinite(v):
        ax.plot(d.length, v, 's', color='k', ms=7, label=f'paper ({v:.3f})')
    d, v = result.best
    if math.isfinite(v):
        ax.plot(d.length, v, '*', color='tab:blue', ms=12,
                label=f'best ({v:.3f}: {d.alpha_deg:+.0f} deg, [{d.stroke[0]:+.2f}, '
                      f'{d.stroke[1]:+.2f}] m)')
    if len(pts):
        top = float(np.percentile(pts[:, 1], 90))
        if math.isfinite(result.paper[1]):
            top = max(top, result.paper[1])
        ax.set_ylim(float(pts[:, 1].min()) * 0.95, top * 1.05)
    ax.set_xlabel('stroke length [m]')
    ax.set_ylabel(result.criterion + ' (lower is better)')
    ax.set_title(f'{result.evaluated} designs: stroke length against the criterion', fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return pathlib.Path(path)


def coverage_maps(coverage: CoverageCriterion, designs: Sequence[Tuple[str, Design]],
                  path) -> pathlib.Path:
    """Per design, the share of the orientations served well at each position of the region."""
    plt = _pyplot()
    xy = coverage.poses[:, :2]
    keys, inverse = np.unique(np.round(xy, 9), axis=0, return_inverse=True)
    inverse = inverse.ravel()
    fig, axes = plt.subplots(1, len(designs), figsize=(4.6 * len(designs), 4.6), squeeze=False,
                             sharex=True, sharey=True)
    for ax, (label, design) in zip(axes[0], designs):
        share = np.bincount(inverse, weights=coverage.covered(design), minlength=len(keys))
        share /= np.bincount(inverse, minlength=len(keys))
        sc = ax.scatter(keys[:, 0], keys[:, 1], c=share, s=6, marker='s', cmap='viridis',
                        vmin=0.0, vmax=1.0)
        reg = np.vstack([coverage.region, coverage.region[:1]])
        ax.plot(reg[:, 0], reg[:, 1], 'k-', lw=0.8)
        for c in design.chains:
            g = coverage.base.base_joints[c - 1]
            u = np.array([math.cos(design.alpha), math.sin(design.alpha)])
            a, b = g + design.stroke[0] * u, g + design.stroke[1] * u
            ax.plot([a[0], b[0]], [a[1], b[1]], '-', color='tab:red', lw=2.5)
        ax.plot(*coverage.base.base_joints.T, 'k^', ms=6)
        ax.set_aspect('equal')
        ax.set_title(f'{label}: {100 * float(np.mean(coverage.covered(design))):.1f} % served\n'
                     f'alpha {design.alpha_deg:+.1f} deg, stroke [{design.stroke[0]:+.3f}, '
                     f'{design.stroke[1]:+.3f}] m\non chain(s) {list(design.chains)}',
                     fontsize=7)
        ax.tick_params(labelsize=7)
    fig.colorbar(sc, ax=axes[0].tolist(), shrink=0.8, label='share of orientations served')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return pathlib.Path(path)


def write_figures(result, coverage: CoverageCriterion, out) -> List[pathlib.Path]:
    """Write ``design_front.png`` and ``design_coverage.png`` into ``out``; return the paths."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = [front_figure(result, out / 'design_front.png')]
    designs = [('paper', result.paper[0])]
    if math.isfinite(result.best[1]):
        designs.append(('best', result.best[0]))
        short = [d for d, v in result.pareto if v <= result.paper[1]]
        if short and short[0] != result.best[0]:
            designs.append(('shortest as good as the paper', short[0]))
    written.append(coverage_maps(coverage, designs, out / 'design_coverage.png'))
    return written
