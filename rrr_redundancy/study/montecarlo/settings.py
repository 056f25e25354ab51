"""The constants of the Monte Carlo check (SI; see the package docstring)."""

#: the strategies checked by default: the 3RRR, the discrete and the optimal continuous one
DEFAULT_STRATEGIES = ('none', 'discrete', 'continuous_optimal')
#: the sample distributions in the box |e_i| <= dtheta_i
DISTRIBUTIONS = ('corners', 'uniform')
#: the |det A| band of "near |det A| = 0.01" (SI, squared-distance convention)
BAND = (0.005, 0.02)
#: the |det A| values of the synthetic probe poses
PROBE_TARGETS = (0.05, 0.03, 0.02, 0.015, 0.0125, 0.01, 0.0075, 0.005)
#: the |det A| the band is centred on (the paper's lambda_1,min)
DET_TARGET = 0.01
#: Newton tolerance on max |f_i| (m^2) for the exact forward kinematics
FK_TOL = 1e-13
#: largest position change (m) still counted as the same configuration
MAX_DISTANCE = 0.01
#: largest orientation change (rad) still counted as the same configuration
MAX_ROTATION = 0.1
#: poses x samples per Newton batch (bounds the memory to some 100 MB)
CHUNK = 1 << 16

_OK, _NON_CONVERGED, _MODE_CHANGED, _FAR, _NO_SOLUTION = 0, 1, 2, 3, 4
#: failed samples per pose re-solved with every assembly mode (the polynomial FK, ~1 ms each)
VERIFY = 16
