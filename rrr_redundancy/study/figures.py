"""
Figures of the study (matplotlib, headless): analogues of the paper's Figs. 3, 4 and 5.

Fig. 3: workspace, type-2 singularity loci and trajectories per orientation, for the symmetric
and the optimized delta. Fig. 4: delta and the maximal errors over time on t_I at phi = 0 for the
3RRR and each strategy, reconfigurations shaded. Fig. 5: delta and phi optimized together.
Plots are in mm and degrees, as in the paper.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from ..trajectories import load_trajectories

__all__ = ['fig3_workspace', 'fig4_timelines', 'fig5_orientation', 'make_all']

COLORS = {'single': 'tab:blue', 'discrete': 'tab:red', 'discrete_on_demand': 'tab:orange',
          'continuous': 'tab:green', 'semi_continuous': 'tab:purple',
          'continuous_optimal': 'tab:olive', 'semi_continuous_optimal': 'tab:cyan'}


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _shade(ax, tl):
    rec = tl.phase == 'reconfiguring'
    if not rec.any():
        return
    edges = np.flatnonzero(np.diff(np.concatenate([[0], rec.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(tl.t[a], tl.t[min(b, len(tl.t) - 1)], color='0.85', lw=0)


def fig3_workspace(mech, trajectories, results, path, phis_deg=(-40.0, 0.0, 40.0), step=0.005):
    """Workspace (gray), type-2 loci (red) and the triangles: delta = 0 and single-optimal."""
    plt = _pyplot()
    names = list(trajectories)
    cols = 1 + len(names)
    fig, axes = plt.subplots(len(phis_deg), cols, figsize=(3.2 * cols, 3.0 * len(phis_deg)),
                             squeeze=False, sharex=True, sharey=True)
    x = np.arange(-0.1, 1.3 + step / 2, step)
    y = np.arange(-0.2, 1.1 + step / 2, step)
    for r, phi in enumerate(phis_deg):
        for c in range(cols):
            ax = axes[r, c]
            if c == 0:
                delta, title = 0.0, f'phi = {phi:+.0f} deg, delta = 0 (3RRR)'
            else:
                res = results.get((names[c - 1], phi, 'single'))
                delta = res.deltas[0] if res is not None and res.deltas else 0.0
                title = f'{names[c - 1]}: single delta = {delta:+.3f} m'
            wm = mech.workspace_map(x, y, math.radians(phi), delta)
            ax.contourf(x, y, wm.reachable.astype(float), levels=[0.5, 1.5], colors=['0.88'])
            det = np.where(wm.reachable, wm.det_a, np.nan)
            if np.nanmin(det) < 0 < np.nanmax(det):
                ax.contour(x, y, det, levels=[0.0], colors='red', linewidths=1.2)
            ax.contour(x, y, np.abs(det), levels=[0.01], colors='orange', linewidths=0.6,
                       linestyles='dotted')
            for n, name in enumerate(names):
                v = trajectories[name].vertices
                bold = c == 0 or c - 1 == n
                ax.plot(v[:, 0], v[:, 1], '-', color='k' if bold else '0.6',
                        lw=1.6 if bold else 0.8)
                if bold:
                    ax.plot(*v[0], 'ko', ms=3)
                    ax.annotate(name, v[:-1].mean(axis=0), fontsize=7, ha='center')
            g1 = mech.base_joints[0] + [delta, 0.0]
            ax.plot(*np.array([mech.base_joints[1], mech.base_joints[2], g1]).T, 'b^', ms=5)
            ax.set_title(title, fontsize=8)
            ax.set_aspect('equal')
    for ax in axes[-1]:
        ax.set_xlabel('x [m]')
    for ax in axes[:, 0]:
        ax.set_ylabel('y [m]')
    fig.suptitle('Workspace (gray), type-2 singularity loci (red), |det A| = 0.01 (orange), '
                 'trajectories (black, start dot)', fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig4_timelines(results, path, name='t_I', phi=0.0,
                   strategies=('single', 'discrete', 'discrete_on_demand', 'continuous',
                               'semi_continuous', 'continuous_optimal',
                               'semi_continuous_optimal')):
    """Per strategy: delta(t); dxy(t) and dphi(t) against the 3RRR (held while reconfiguring)."""
    plt = _pyplot()
    base = results.get((name, phi, 'none'))
    rows = [s for s in strategies if (name, phi, s) in results]
    fig, axes = plt.subplots(len(rows), 2, figsize=(10, 1.9 * len(rows)), squeeze=False)
    for r, strat in enumerate(rows):
        tl = results[(name, phi, strat)].timeline
        ax_d, ax_e = axes[r]
        _shade(ax_d, tl)
        _shade(ax_e, tl)
        ax_d.plot(tl.t, tl.delta * 1e3, color=COLORS.get(strat, 'k'))
        ax_d.set_ylabel('delta [mm]', fontsize=8)
        ax_d.set_title(strat, fontsize=8, loc='left')
        if base is not None:
            bt = base.timeline
            b_dxy = np.interp(tl.t_motion, bt.t_motion, bt.dxy)
            b_dphi = np.interp(tl.t_motion, bt.t_motion, bt.dphi)
            ax_e.plot(tl.t, b_dxy * 1e3, 'k-', lw=1.6, label='dxy 3RRR')
        ax_e.plot(tl.t, tl.dxy * 1e3, '-', color='red', lw=1.6, label='dxy 3(P)RRR')
        ax_e.set_ylabel('dxy [mm]', fontsize=8)
        ax2 = ax_e.twinx()
        if base is not None:
            ax2.plot(tl.t, np.degrees(b_dphi), '-', color='0.55', lw=0.8, label='dphi 3RRR')
        ax2.plot(tl.t, np.degrees(tl.dphi), '-', color='salmon', lw=0.8, label='dphi 3(P)RRR')
        ax2.set_ylabel('dphi [deg]', fontsize=8)
        if r == 0:
            h1, l1 = ax_e.get_legend_handles_labels()
            h2, l2 = ax2.get_legend_handles_labels()
            ax_e.legend(h1 + h2, l1 + l2, fontsize=6, loc='upper left', ncol=2)
    for ax in axes[-1]:
        ax.set_xlabel('t [s] (reconfigurations shaded)')
    fig.suptitle(f'{name} at phi = {phi:+.0f} deg: delta (left), maximal errors (right)',
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig5_orientation(results, path, name='t_I'):
    """Orientation variant: delta and phi over time; errors against the 3RRR at phi = 0."""
    plt = _pyplot()
    res = results.get((name, None, 'discrete_orientation'))
    base = results.get((name, 0.0, 'none'))
    if res is None:
        return
    tl = res.timeline
    fig, (ax_d, ax_e) = plt.subplots(1, 2, figsize=(10, 3.2))
    for ax in (ax_d, ax_e):
        _shade(ax, tl)
    ax_d.plot(tl.t, tl.delta * 1e3, 'r-', lw=1.6, label='delta_opt [mm]')
    ax_d.set_ylabel('delta [mm]')
    ax_p = ax_d.twinx()
    ax_p.plot(tl.t, np.degrees(tl.pose[:, 2]), '-', color='salmon', lw=0.9, label='phi_opt')
    ax_p.set_ylabel('phi [deg]')
    ax_d.legend(loc='upper left', fontsize=7)
    ax_p.legend(loc='upper right', fontsize=7)
    if base is not None:
        bt = base.timeline
        ax_e.plot(tl.t, np.interp(tl.t_motion, bt.t_motion, bt.dxy) * 1e3, 'k-', lw=1.6,
                  label='dxy 3RRR (phi = 0)')
    ax_e.plot(tl.t, tl.dxy * 1e3, 'r-', lw=1.6, label='dxy 3(P)RRR')
    ax_e.set_ylabel('dxy [mm]')
    ax2 = ax_e.twinx()
    if base is not None:
        ax2.plot(tl.t, np.degrees(np.interp(tl.t_motion, base.timeline.t_motion,
                                            base.timeline.dphi)), color='0.55', lw=0.8,
                 label='dphi 3RRR (phi = 0)')
    ax2.plot(tl.t, np.degrees(tl.dphi), color='salmon', lw=0.8, label='dphi 3(P)RRR')
    ax2.set_ylabel('dphi [deg]')
    h1, l1 = ax_e.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax_e.legend(h1 + h2, l1 + l2, fontsize=6, loc='upper left')
    for ax in (ax_d, ax_e):
        ax.set_xlabel('t [s] (reconfigurations shaded)')
    fig.suptitle(f'{name}: delta and phi optimized per segment (discrete)', fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def make_all(mech, trajectories_path, results, out, names=('t_I', 't_II', 't_III')):
    """Write fig3_workspace.png, fig4_t_I_phi0.png and fig5_orientation.png into ``out``."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    trajs = load_trajectories(trajectories_path, names=list(names))
    fig3_workspace(mech, trajs, results, out / 'fig3_workspace.png')
    if 't_I' in names:
        fig4_timelines(results, out / 'fig4_t_I_phi0.png')
        fig5_orientation(results, out / 'fig5_orientation.png')
