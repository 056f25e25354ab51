"""
rrr_redundancy: control software of a kinematically redundant planar 3(P)RRR test bed.

Layers, each depending only on the ones before it:

* :mod:`rrr_redundancy.mechanism` -- geometry, kinematics, Jacobians and accuracy indices
  (numpy/scipy, no ROS);
* :mod:`rrr_redundancy.optimize` -- the optimal prismatic position delta (eq. 8 of the paper).
"""

__version__ = '0.1.0'
