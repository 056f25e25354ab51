"""The one-publisher rule of the command topics (runtime.publishers), without ROS."""

from rrr_redundancy.runtime.publishers import (Endpoint, fully_qualified, SinglePublisher,
                                               UNKNOWN_NODE)

TYPE = 'trajectory_msgs/msg/JointTrajectory'


def _pubs(*nodes, topic_type=TYPE):
    return [Endpoint(n, topic_type) for n in nodes]


def test_fully_qualified_names():
    assert fully_qualified('/', 'kinematics') == '/kinematics'
    assert fully_qualified('/bed_a', 'kinematics') == '/bed_a/kinematics'
    assert fully_qualified('/bed_a/', 'kinematics') == '/bed_a/kinematics'


def test_one_node_is_the_owner_and_a_second_one_is_named():
    p = SinglePublisher('/task_trajectory')
    assert p.check([], 0) == '' and p.owner is None
    assert p.check(_pubs('/redundancy_manager'), 0) == '' and p.owner == '/redundancy_manager'
    why = p.check(_pubs('/redundancy_manager', '/stray'), 0)
    assert why == ('a second publisher on /task_trajectory: /stray '
                   '(trajectory_msgs/msg/JointTrajectory), besides /redundancy_manager; '
                   'exactly one node may command it')
    assert p.owner == '/redundancy_manager'          # the owner stays while it is there


def test_endpoints_of_one_node_name_are_one_publisher():
    """A killed process's endpoints linger until its lease ends: its restart is no fault."""
    p = SinglePublisher('/task_trajectory')
    assert p.check(_pubs('/redundancy_manager'), 0) == ''
    assert p.check(_pubs('/redundancy_manager', '/redundancy_manager'), 0) == ''
    assert p.duplicates == 1
    assert p.check(_pubs('/redundancy_manager'), 0) == '' and p.duplicates == 0


def test_without_the_owner_every_node_is_named_and_a_lone_one_takes_over():
    p = SinglePublisher('/actuator_trajectory')
    p.check(_pubs('/kinematics'), 0)
    why = p.check(_pubs('/a', '/b'), 0)
    assert why.startswith('2 nodes publish /actuator_trajectory: /a (') and '/b (' in why
    assert p.check(_pubs('/b'), 0) == '' and p.owner == '/b'


def test_a_publisher_of_another_type_is_a_stray_too():
    p = SinglePublisher('/task_trajectory')
    p.check(_pubs('/redundancy_manager'), 0)
    stray = _pubs('/typo', topic_type='std_msgs/msg/String')
    why = p.check(_pubs('/redundancy_manager') + stray, 0)
    assert '/typo (std_msgs/msg/String)' in why


def test_a_nameless_endpoint_is_judged_once_named_or_after_its_grace():
    """The graph names a new endpoint's node a moment after DDS discovered it."""
    s = 1_000_000_000
    unknown = _pubs(f'_NODE_NAMESPACE_UNKNOWN_/{UNKNOWN_NODE}')
    p = SinglePublisher('/task_trajectory', unknown_grace=5.0)
    assert p.check(_pubs('/redundancy_manager'), 0) == ''
    # a restarted owner: nameless at first, then the same name as the lingering endpoint
    assert p.check(_pubs('/redundancy_manager') + unknown, 1 * s) == ''
    assert p.check(_pubs('/redundancy_manager') * 2, 2 * s) == '' and p.duplicates == 1
    # a stray: nameless, then named, and so a fault
    assert p.check(_pubs('/redundancy_manager') + unknown, 3 * s) == ''
    assert p.check(_pubs('/redundancy_manager', '/stray'), 4 * s).startswith(
        'a second publisher on /task_trajectory: /stray ')
    # a DDS program that never gets a name: a fault after the grace (checked every 0.2 s)
    for k in range(26):
        assert p.check(_pubs('/redundancy_manager') + unknown, 10 * s + k * s // 5) == ''
    why = p.check(_pubs('/redundancy_manager') + unknown, 15 * s + 1)
    assert why.startswith('1 publisher(s) on /task_trajectory of no known node for 5.0 s')


def test_the_grace_of_a_nameless_endpoint_starts_anew_after_a_stall():
    # the node's process stopped 5 s (SIGSTOP): the others dropped it from the graph and
    # found it again, and it sees the owner nameless for a moment; the stall is no grace
    s = 1_000_000_000
    unknown = _pubs(f'_NODE_NAMESPACE_UNKNOWN_/{UNKNOWN_NODE}')
    p = SinglePublisher('/task_trajectory', unknown_grace=5.0)
    assert p.check(unknown, 0) == ''
    assert p.check(unknown, s // 5) == ''
    assert p.check(unknown, 5 * s + s // 5) == ''          # after the stall: anew
    assert p.check(unknown, 6 * s) == ''
    assert p.check(_pubs('/redundancy_manager'), 6 * s + s // 5) == ''


def test_a_nameless_endpoint_with_the_owners_gid_is_the_owner():
    # after a stall beyond the lease the graph showed the owner's endpoint nameless for
    # longer than the grace; its GID is the one it had
    s = 1_000_000_000
    owner = [Endpoint('/redundancy_manager', TYPE, b'\x01' * 16)]
    nameless = [Endpoint(f'_NODE_NAMESPACE_UNKNOWN_/{UNKNOWN_NODE}', TYPE, b'\x01' * 16)]
    other = [Endpoint(f'_NODE_NAMESPACE_UNKNOWN_/{UNKNOWN_NODE}', TYPE, b'\x02' * 16)]
    p = SinglePublisher('/task_trajectory', unknown_grace=5.0)
    assert p.check(owner, 0) == ''
    for k in range(1, 51):                       # 10 s nameless, checked every 0.2 s
        assert p.check(nameless, k * s // 5) == '', k
    assert p.owner == '/redundancy_manager'
    for k in range(51, 78):                      # an endpoint of another GID: judged
        why = p.check(nameless + other, k * s // 5)
    assert why.startswith('1 publisher(s) on /task_trajectory of no known node'), why
