# Geometry of the 3(P)RRR test bed: Table I of Kotlarski et al., "Optimization strategies for
# additional actuators of kinematically redundant parallel kinematic machines", ICRA 2010
# (see ../shared/reference/READING-NOTES.md for the cells the text extraction lost).
#
# SI units throughout: m and rad. Chains are numbered 1, 2, 3 as in the paper. Read with
# rrr_redundancy.mechanism.Mechanism.from_yaml(); unknown keys are refused.
mechanism:
  # nominal base joints G_i at delta = 0: G1 = (0.6, sqrt(27)/5), G2 = (0, 0), G3 = (1.2, 0)
  base_joints:
    - [0.6, 1.0392304845413265]
    - [0.0, 0.0]
    - [1.2, 0.0]
  # platform points P'_i in the platform frame (centroid of the 0.2 m equilateral triangle):
  # (0, sqrt(0.12)/3), (-0.1, -sqrt(0.03)/3), (0.1, -sqrt(0.03)/3)
  platform_points:
    - [0.0, 0.11547005383792515]
    - [-0.1, -0.057735026918962574]
    - [0.1, -0.057735026918962574]
  base_link_lengths: [0.6, 0.6, 0.6]      # l_i1, G_i -> M_i
  coupler_link_lengths: [0.6, 0.6, 0.6]   # l_i2, M_i -> P_i
  # side of the directed line G_i -> P_i on which the elbow M_i lies ("left" = counter-clockwise).
  # All-right, with the phi labels of Table II as printed: fitted in the all-left mode, the best
  # triangles miss the 3RRR column by 25 to 77 % (docs/study.md), but the mirror images of the
  # all-right triangles (x -> 1.2 - x) fit it exactly as well in the all-left mode with the
  # +-40 deg rows swapped. So the mode is a reading of the sign of phi, not a result of the
  # fit. Mechanism.paper() defaults to all-left, the API's documented default.
  working_mode: [right, right, right]
  # active revolute joint errors: 0.025 deg each
  revolute_errors: [4.363323129985824e-04, 4.363323129985824e-04, 4.363323129985824e-04]
  # prismatic actuators (0 to 3, at most one per chain); delta is positive along the rail
  prismatic:
    - chain: 1             # carries G1 (the top base joint)
      alpha: 0.0           # rail direction from the x axis (rad): horizontal
      stroke: [-0.5, 0.5]  # m
      error: 4.0e-05       # m (40 um)
  # eq. 7 homogenizes with the platform points of these two chains
  homogenization_points: [1, 2]
  # |det A| at or below this counts as type-2 singular (indices infinite there)
  type2_tol: 1.0e-09
