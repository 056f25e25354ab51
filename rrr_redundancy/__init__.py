"""
rrr_redundancy: control software of a kinematically redundant planar 3(P)RRR test bed.

After Kotlarski et al., ICRA 2010. The layers, each importing only those before it
(``test/test_layers.py`` reads every import and enforces this):

core (numpy, scipy, PyYAML; never ROS)
    :mod:`~rrr_redundancy.mechanism` -- geometry, kinematics, Jacobians, accuracy indices;
    :mod:`~rrr_redundancy.optimize` -- the optimal delta of eq. 8;
    :mod:`~rrr_redundancy.actuator` -- the delta actuator and its time-optimal moves;
    :mod:`~rrr_redundancy.trajectories` -- polygonal paths with a rest-to-rest time law;
    :mod:`~rrr_redundancy.config` -- the configuration files.
strategies (on the core)
    :mod:`~rrr_redundancy.strategies` -- when and where delta moves: the paper's five
    strategies and their variants, the simulation and the Table II metrics.
study (on the core and the strategies)
    :mod:`~rrr_redundancy.study` -- Table II, Figs. 3 to 5, the reconstruction of the paper's
    trajectories, ``rrr-study`` and ``rrr-accuracy-report``.
design (on the core and the strategies)
    :mod:`~rrr_redundancy.design` -- the design optimization of the redundant actuators,
    ``rrr-design``.
runtime (on the core and the strategies; ROS message types, never rclpy)
    :mod:`~rrr_redundancy.runtime` -- every decision of the nodes as plain Python.
security (on recording)
    :mod:`~rrr_redundancy.security` -- every node's interfaces and the SROS2 policy.
nodes (on everything above; rclpy)
    :mod:`~rrr_redundancy.nodes` -- the thin rclpy adapters, one small file per node.
testing (on everything; used by the tests, the benchmarks and ``rrr-mock-run`` only)
    :mod:`~rrr_redundancy.testing` -- node processes, the monitor, the main job.
"""

__version__ = '0.1.0'
