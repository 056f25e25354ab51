"""
Monte Carlo check of the first-order maximal pose error of eq. 5 against the exact kinematics.

The study reports, per run, the maximal pose error of the FIRST-ORDER model ``|J| dtheta``
(:meth:`Mechanism.max_pose_error`): ``dxy`` the hypot of its x and y rows (m), ``dphi`` its
rotational row (rad), with the joint errors ``dtheta`` of ``mech.joint_errors`` (0.025 deg on
each active revolute joint, 40 um on delta; for the 3RRR baseline ``none`` delta's error does
not count). This module checks that bound with the exact forward kinematics.

Method
------
* **Poses.** A run's timeline (every 1 ms) is subsampled to at most ``poses`` entries: evenly
  spaced indices plus, always, the pose of the largest first-order dxy, of the largest dphi, of
  the smallest |det A| and the one whose |det A| is nearest 0.01 (the paper's lambda_1,min).
  Each entry is a commanded pose with its commanded delta.
* **Joint errors** ``e`` in the box ``|e_i| <= dtheta_i`` (shape ``(3 + k,)``, rad then m;
  ``(3,)`` for the 3RRR, whose delta is exact): ``'corners'``, all ``2^(3 + k)`` corners of
  the box, at every pose; ``'uniform'``, ``ceil(samples / n_poses)`` independent uniform
  samples per pose from a seeded :class:`numpy.random.Generator` (so at least ``samples`` per
  run).
* **Exact error.** ``theta = mech.inverse_kinematics(pose, delta)`` (the nominal joints),
  then ``mech.forward_kinematics(theta + e_theta, delta + e_delta, guess=pose)`` (the
  vectorized local Newton, tolerance ``tol`` on ``max |f_i|`` in m^2) minus the pose, phi
  wrapped. All poses x samples of a chunk go through Newton as one array. The prismatic stroke
  is lifted for this (delta at a stroke end plus its error is a legal perturbed position).
* **Validity.** A sample counts only if Newton converged, the converged configuration has the
  nominal assembly mode (sign of det A, computed from the converged pose and the perturbed
  elbows, equal to the nominal one) and the pose moved less than ``max_distance`` (1 cm)
  and ``max_rotation`` (0.1 rad), small against the ~1 m workspace (a platform point then
  moves < 2.2 cm; the first-order errors reach 5 mm and 3 deg at |det A| = 0.01, so the
  limits are loose on purpose). A sample Newton fails on (no convergence in 30 iterations,
  other assembly mode, too far) is re-solved with every assembly mode
  (``forward_kinematics`` without guess: the degree-6 polynomial); the nearest solution in
  the nominal mode within the limits makes it valid (``rescued``), none makes it
  ``no_solution``: the perturbed joints cannot be assembled near the pose in its mode (past
  the fold of a type-2 singularity). Failures are counted (``no_solution``, and Newton
  failures left unchecked beyond ``verify`` per pose (16, so that every corner of a
  redundant run is checked): ``non_converged``, ``mode_changed``, ``far``),
  with the number of poses concerned and the largest nominal |det A| among them. A pose with
  a failed sample is *incomplete*: its exact maximum does not exist (the first-order model
  has broken down there), so it is left out of the ratios and reported with the failures,
  never dropped silently.
* **Ratios** (exact max / first-order bound), per distribution:

  - whole run: ``run_ratio`` = max over poses of the exact max error / max over poses of
    the bound, and ``max_pointwise_ratio`` = max over poses of (exact max / bound) at the
    pose, with where it is (pose, delta, |det A|, t) and ``excess_pct`` = 100 (ratio - 1);
  - ``dxy_linear``: the exact max of dxy over the linear max of the same samples,
    ``max |(J e)_xy|``. The paper's dxy is the hypot of the per-row maxima, which the linear
    model reaches only if one corner maximizes both rows; ``dxy_linear`` isolates the
    second-order effect. ``dphi``'s bound is exactly the linear max over the corners;
  - ``second_order_pct``: the largest ``|exact - J e|`` of a sample over the bound at its
    pose (100 x), the size of the terms the first-order model leaves out;
  - uniform only: the 99th percentile and the max of the per-sample ratio
    ``|error| / bound`` (how the errors distribute inside the box).

  For the linearized model the maximum over the box is reached at a corner (a convex
  function of e), so ``'corners'`` is the test of the bound; ``'uniform'`` shows the
  distribution.
* **Near |det A| = 0.01.** Subsampled run poses with |det A| in ``band`` (default
  [0.005, 0.02]). A run that never comes that close gets a synthetic **probe**: from its
  pose of smallest |det A| (its delta and phi held), 36 straight lines in the xy plane are
  marched in 1 mm steps; on the one that first reaches |det A| = 0.01 (assembly mode kept,
  reachable all along), the poses where |det A| equals each of ``probe_targets`` (0.05,
  0.03, 0.02, 0.015, 0.0125, 0.01, 0.0075, 0.005; those below the start) are found by
  bisection and checked like run poses (the ones above the band show where the model
  starts to fail).
  The band's ``source`` says which (``'run'``, ``'probe'`` or None). Reported: the ratios
  over the complete band poses, and at the pose nearest |det A| = 0.01 the ratios over its
  valid samples with the fraction of samples that failed.

Grid: :func:`run_montecarlo` plans every (trajectory, phi, strategy) with the strategies'
defaults, one process per (trajectory, phi) (:class:`concurrent.futures.ProcessPoolExecutor`,
each building its own :class:`~rrr_redundancy.strategies.Problem`); the random streams are
spawned from ``np.random.SeedSequence(seed)`` per task and per strategy, so the records do
not depend on the number of workers. Units: records in mm and deg (``*_mm``, ``*_deg``),
ratios dimensionless; function arguments SI (m, rad). No BLAS call is made here (einsum and
explicit 3 x 3 determinants); the Newton step of the core solves 3 x 3 systems.

Modules: :mod:`.exact` (the samples, the exact errors, per-pose statistics), :mod:`.poses`
(which poses of a run, the probe), :mod:`.run` (one run, the grid), :mod:`.report` (tables,
JSON, the ``rrr-study montecarlo`` command), :mod:`.settings` (the constants).
"""

from .exact import check_poses, corner_errors, exact_pose_errors, ExactErrors, PoseErrors, \
    uniform_errors
from .poses import probe_line, subsample_indices
from .report import add_arguments, command, headline, markdown_report, markdown_table, \
    markdown_where
from .run import check_run, run_montecarlo
from .settings import BAND, DEFAULT_STRATEGIES, DISTRIBUTIONS, PROBE_TARGETS

__all__ = ['BAND', 'DEFAULT_STRATEGIES', 'DISTRIBUTIONS', 'PROBE_TARGETS', 'ExactErrors',
           'PoseErrors', 'add_arguments', 'check_poses', 'check_run', 'command',
           'corner_errors', 'exact_pose_errors', 'headline', 'markdown_report',
           'markdown_table', 'markdown_where', 'probe_line', 'run_montecarlo',
           'subsample_indices', 'uniform_errors']
