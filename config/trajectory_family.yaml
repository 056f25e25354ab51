# The fitted families of the reconstructed trajectories: every triangle that
# `rrr-study reconstruct` found with every finite 3RRR cell of Table II within 2 % (and t_II
# singular at -40 deg), all-right working mode, 12 seeds per trajectory, maxiter 500.
# Near-identical fits (within 2 mm, up to the start vertex) are one member. `rrr-study
# sensitivity` reruns Table II on each member (docs/study.md). Regenerate with
# `rrr-study reconstruct --seeds 12 --family-out config/trajectory_family.yaml`.
family:
  t_I:
    - seeds: [7]
      max_residual_pct: 0.53
      configured: false
      vertices: [[0.80166, 0.0038], [0.64775, -0.11225], [0.43174, 0.02303]]
    - seeds: [1]
      max_residual_pct: 1.24
      configured: false
      vertices: [[0.45591, 0.30043], [0.18013, 0.51246], [0.38707, 0.67785]]
    - seeds: [4]
      max_residual_pct: 1.24
      configured: true
      vertices: [[0.18013, 0.51246], [0.39345, 0.66923], [0.45245, 0.30311]]
    - seeds: [9]
      max_residual_pct: 1.24
      configured: false
      vertices: [[0.59836, 0.28182], [0.18013, 0.51246], [0.39498, 0.66742]]
  t_II:
    - seeds: [0]
      max_residual_pct: 0.00
      configured: true
      vertices: [[0.63123, 0.33715], [0.86898, 0.77419], [1.09044, 0.49274]]
    - seeds: [7]
      max_residual_pct: 0.02
      configured: false
      vertices: [[0.63821, 0.35084], [0.86898, 0.77419], [0.95024, 0.42807]]
    - seeds: [4]
      max_residual_pct: 0.01
      configured: false
      vertices: [[0.09131, 0.37301], [0.35284, 0.64465], [0.55022, 0.34613]]
    - seeds: [5]
      max_residual_pct: 0.02
      configured: false
      vertices: [[0.28529, 0.81742], [0.4403, 0.35245], [0.09131, 0.37301]]
    - seeds: [1]
      max_residual_pct: 0.00
      configured: false
      vertices: [[0.58063, 0.34713], [0.09131, 0.37301], [0.3634, 0.63037]]
    - seeds: [3]
      max_residual_pct: 0.00
      configured: false
      vertices: [[0.57215, 0.3585], [0.09131, 0.37301], [0.29421, 0.72001]]
    - seeds: [11]
      max_residual_pct: 0.01
      configured: false
      vertices: [[0.3051, 0.79855], [0.34619, 0.35808], [0.09131, 0.37301]]
    - seeds: [2]
      max_residual_pct: 0.00
      configured: false
      vertices: [[0.39909, 0.60611], [0.52841, 0.34741], [0.09131, 0.37301]]
    - seeds: [6]
      max_residual_pct: 0.01
      configured: false
      vertices: [[1.04295, 0.45767], [0.63646, 0.34725], [0.86898, 0.77419]]
    - seeds: [8]
      max_residual_pct: 0.00
      configured: false
      vertices: [[0.09131, 0.37301], [0.29765, 0.71554], [0.57557, 0.35399]]
    - seeds: [9]
      max_residual_pct: 0.54
      configured: false
      vertices: [[1.0657, 0.61085], [0.64045, 0.38821], [0.87067, 0.77412]]
    - seeds: [10]
      max_residual_pct: 0.54
      configured: false
      vertices: [[0.99761, 0.67418], [0.64045, 0.38821], [0.87067, 0.77412]]
  t_III:
    - seeds: [10]
      max_residual_pct: 0.38
      configured: true
      vertices: [[0.75407, -0.05353], [0.45599, -0.04936], [0.5664, 0.17321]]
    - seeds: [7]
      max_residual_pct: 0.39
      configured: false
      vertices: [[0.75739, 0.02637], [0.75402, -0.05356], [0.57343, -0.06626]]
    - seeds: [5]
      max_residual_pct: 0.89
      configured: false
      vertices: [[0.96796, 0.42118], [0.70906, 0.40526], [0.87987, 0.67449]]
    - seeds: [6]
      max_residual_pct: 0.89
      configured: false
      vertices: [[0.9594, 0.4162], [0.67268, 0.40386], [0.87987, 0.67449]]
    - seeds: [2]
      max_residual_pct: 0.89
      configured: false
      vertices: [[0.87987, 0.67449], [0.97702, 0.42488], [0.67309, 0.40594]]
    - seeds: [0]
      max_residual_pct: 0.89
      configured: false
      vertices: [[1.18783, 0.44436], [0.732, 0.40602], [0.87987, 0.67449]]
