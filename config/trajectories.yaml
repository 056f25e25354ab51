# End-effector trajectories: closed polygons travelled side by side (one segment per side),
# resting at every vertex, quintic rest-to-rest time law per segment, motion time shared among
# the sides in proportion to their lengths (whole multiples of time_quantum, default 0.01 s),
# reconfigurations excluded. SI units: m, rad, s. Read with
# rrr_redundancy.trajectories.load_trajectories(). Keys: vertices (required), phi (one value or
# one per segment, default 0), duration (default 1.5), closed (default true), time_quantum,
# description. The study runs every trajectory at phi = -40, 0 and 40 deg.
#
# t_I, t_II, t_III are RECONSTRUCTIONS of the paper's Fig. 3 (lost in the text extraction),
# fitted to the 3RRR column of Table II in the all-right working mode with
# `rrr-study reconstruct` and chosen among the fitted family by the paper's other statements
# and the single/discrete columns (docs/study.md). Residuals of the 3RRR cells, ours against
# the paper, in percent (dxy / dphi) at -40, 0, +40 deg, from 400 samples per side:
trajectories:
  t_I:
    # residuals: -0.08/-0.33, -0.42/+1.24, -0.00/+0.00 (seed 4); the worst 3RRR error at
    # phi = 0 is at the left corner (0.18, 0.51) at t = 1.1 s (paper: lower left, ~1.2 s)
    description: reconstruction of the paper's t_I fitted to Table II (docs/study.md)
    vertices: [[0.39345, 0.66923], [0.45245, 0.30311], [0.18013, 0.51246]]
    phi: 0.0
    duration: 1.5
  t_II:
    # residuals: singular (as the paper), -0.01/-0.01, -0.00/+0.00 (seed 0); the 3RRR crosses
    # a type-2 singularity at -40 deg
    description: reconstruction of the paper's t_II fitted to Table II (docs/study.md)
    vertices: [[0.63123, 0.33715], [0.86898, 0.77419], [1.09044, 0.49274]]
    phi: 0.0
    duration: 1.5
  t_III:
    # residuals: +0.16/-0.04, +0.16/-0.38, +0.00/-0.00 (seed 10)
    description: reconstruction of the paper's t_III fitted to Table II (docs/study.md)
    vertices: [[0.75407, -0.05353], [0.45599, -0.04936], [0.56640, 0.17321]]
    phi: 0.0
    duration: 1.5
