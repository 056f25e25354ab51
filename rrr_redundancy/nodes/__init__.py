"""
The ROS 2 node suite: thin rclpy adapters around :mod:`rrr_redundancy.runtime`.

One Node subclass per module, each with a ``main()`` (console scripts in setup.py); see
docs/nodes.md for the interface, the parameters and the vertex synchronization protocol.
"""
