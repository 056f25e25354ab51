"""
Who may command the robot: the suite's ROS interfaces and the SROS2 policy made from them.

:mod:`.interfaces` is the table of every node's publishers, subscriptions, services and
clients; :func:`.policy.policy_xml` writes the SROS2 permissions policy of the suite's
enclaves from it (``rrr-security-policy``, ``config/security/policy.xml``; docs/security.md).
Nothing here imports ROS.
"""

from .interfaces import COMMAND_TOPICS, Interfaces, LAUNCH, NODES, OPERATOR, RCLPY, SUITE
from .policy import enclave_of, ENCLAVE_ROOT, policy_xml

__all__ = ['COMMAND_TOPICS', 'enclave_of', 'ENCLAVE_ROOT', 'Interfaces', 'LAUNCH', 'NODES',
           'OPERATOR', 'policy_xml', 'RCLPY', 'SUITE']
