"""
Recording runs as rosbag2 bags (MCAP storage, CDR messages).

:data:`TOPICS` lists what a run publishes; :class:`BagWriter` writes a bag of serialized
messages with rosbags. The recorder node is :mod:`rrr_redundancy.nodes.bag_recorder`; the
analysis of a bag, from the test bed or the mock, is :mod:`rrr_redundancy.analysis`.
"""

from .topics import (BY_NAME, DATA_PLANE, GLOBAL, in_namespace, record_command, root_name,
                     Topic, TOPICS)
from .writer import BagError, BagWriter

__all__ = ['BagError', 'BagWriter', 'BY_NAME', 'DATA_PLANE', 'GLOBAL', 'in_namespace',
           'record_command', 'root_name', 'Topic', 'TOPICS']
