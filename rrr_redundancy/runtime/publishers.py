"""
Exactly one node may publish a command topic: the check on the ROS graph's publishers.

Two nodes sending trajectories to one controller interleave their commands (the JTC
replaces one by the other at every message), which no gate downstream can tell from a
valid stream. :class:`SinglePublisher` judges the publishers of one input topic, as the node
reads them from the graph (``get_publishers_info_by_topic``), by their node's fully
qualified name:

* no publisher, or endpoints of one node only: sound. The one node becomes the topic's
  owner. Several endpoints of one node name are one publisher: a process killed without
  leaving the graph (SIGKILL, a power cut) keeps its endpoints there until its
  participant's lease ends (3 s in the suite's profile, ``config/fastdds_profile.xml``; 20 s
  by Fast DDS's default), so a restarted node is seen twice meanwhile
  (:attr:`SinglePublisher.duplicates` counts them; the diagnostics show it);
* endpoints of two or more nodes: a fault, naming every node but the owner (all of them
  when the owner is gone), with the message types they publish, whatever the type: a
  publisher of another type on the name is a stray too, though DDS never delivers it;
* an endpoint of no known node (``_NODE_NAME_UNKNOWN_``): the graph learns a process's
  endpoints from DDS discovery and its node names from its ``ros_discovery_info`` a moment
  later, so every new publisher, a restarted owner too, is unknown at first. Such an
  endpoint is judged once it has a name; one that stays nameless for
  ``unknown_grace`` (a DDS program that is no ROS node) is a fault. The grace counts only
  time the node checked through: after a gap of ``stale`` between two checks (the node's
  process stalled) it starts anew.
* an endpoint keeps its GID for its whole life, and the owner's endpoints are remembered
  by GID: a nameless endpoint with one of them is the owner. After this node's process
  stalled beyond the lease (SIGSTOP 5 s), the participants drop each other and find each
  other again, and the graph may then show the owner's endpoint nameless for longer than
  the grace (seen for 5 s, in a loaded run); it is the same endpoint.

Plain Python, no ROS import: the node converts the graph's endpoint infos to
:class:`Endpoint`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Optional

#: the node name rmw gives an endpoint whose node it does not know (yet)
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'


@dataclass(frozen=True)
class Endpoint:
    """One publisher on the graph: its node (fully qualified name) and message type."""

    node: str
    topic_type: str
    gid: bytes = b''    #: the endpoint's GID (empty: unknown)


def fully_qualified(namespace: str, name: str) -> str:
    """Return a node's fully qualified name from its namespace and name ('/ns/name')."""
    return namespace.rstrip('/') + '/' + name


class SinglePublisher:
    """The rule above for one topic (its resolved name, for the reasons)."""

    def __init__(self, topic: str, unknown_grace: float = 5.0, stale: float = 1.0):
        self.topic = topic
        self.unknown_grace_ns = int(round(unknown_grace * 1e9))
        self.stale_ns = int(round(stale * 1e9))
        self.last_check_ns: Optional[int] = None
        self.owner: Optional[str] = None   # the one node seen alone on the topic last
        self.duplicates = 0                # its endpoints beyond the first, last seen
        self.unknown_since: Optional[int] = None   # endpoints of no known node since (ns)
        self.owner_gids: frozenset = frozenset()   # the GIDs of the owner's endpoints

    def check(self, endpoints: Iterable[Endpoint], now_ns: int) -> str:
        """Return why the topic's publishers at ``now_ns`` are a fault, or '' if sound."""
        endpoints = [Endpoint(self.owner, e.topic_type, e.gid)
                     if e.node.endswith(UNKNOWN_NODE) and e.gid and e.gid in self.owner_gids
                     else e for e in endpoints]
        known = [e for e in endpoints if not e.node.endswith(UNKNOWN_NODE)]
        unknown = len(endpoints) - len(known)
        if self.last_check_ns is not None and now_ns - self.last_check_ns > self.stale_ns:
            self.unknown_since = None           # a stalled view: the grace starts anew
        self.last_check_ns = now_ns
        if not unknown:
            self.unknown_since = None
        elif self.unknown_since is None:
            self.unknown_since = now_ns
        nodes = sorted({e.node for e in known})
        if len(nodes) >= 2:
            strays = [n for n in nodes if n != self.owner]
            types = {n: sorted({e.topic_type for e in known if e.node == n}) for n in strays}
            named = ', '.join(f'{n} ({", ".join(types[n])})' for n in strays)
            if self.owner in nodes:
                return (f'a second publisher on {self.topic}: {named}, besides {self.owner}; '
                        f'exactly one node may command it')
            return (f'{len(nodes)} nodes publish {self.topic}: {named}; exactly one may '
                    f'command it')
        if nodes:
            if nodes[0] != self.owner:
                self.owner_gids = frozenset()
            self.owner = nodes[0]
            self.owner_gids |= {e.gid for e in known if e.gid}
        self.duplicates = max(len(known) - 1, 0)
        if unknown and now_ns - self.unknown_since > self.unknown_grace_ns:
            return (f'{unknown} publisher(s) on {self.topic} of no known node for '
                    f'{(now_ns - self.unknown_since) * 1e-9:.1f} s (a DDS program that is no '
                    f'ROS node?); exactly one node may command it')
        return ''
