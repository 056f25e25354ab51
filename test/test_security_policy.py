"""
The SROS2 policy of the suite: generated from the interface table, valid for sros2's schema.

The Fast DDS wheel here is built without security, so the policy is never enforced here: it
is checked against sros2's policy schema (test/data/sros2, from ros2/sros2) and against
what it must say. The interface table itself is checked against the graph of a running
suite in test_nodes_broadcaster.py.
"""

from pathlib import Path
import xml.etree.ElementTree as ET

from lxml import etree
import pytest

from rrr_redundancy.security import COMMAND_TOPICS, enclave_of, NODES, policy_xml, SUITE

ROOT = Path(__file__).resolve().parent.parent
SROS2 = ROOT / 'test' / 'data' / 'sros2'


def _schema():
    """Return sros2's policy schema, its xml.xsd import read from the local copy."""
    text = (SROS2 / 'policy.xsd').read_text()
    text = text.replace('http://www.w3.org/2001/03/xml.xsd', (SROS2 / 'xml.xsd').as_uri())
    return etree.XMLSchema(etree.fromstring(text.encode(), base_url=SROS2.as_uri() + '/'))


def _allowed(policy: str):
    """Return {enclave: {(kind, what): set of names}} of a policy's text."""
    out = {}
    for enclave in ET.fromstring(policy.encode()).iter('enclave'):
        rules = out.setdefault(enclave.get('path'), {})
        for profile in enclave.iter('profile'):
            node = profile.get('node')
            for group in profile:
                what = next(k for k in ('publish', 'subscribe', 'reply', 'request')
                            if group.get(k) == 'ALLOW')
                names = {e.text.replace('~', f'/{node}') for e in group}
                rules.setdefault((group.tag, what), set()).update(names)
    return out


def test_the_shipped_policy_is_the_generated_one():
    # rrr-security-policy -o config/security/policy.xml after a change of the table
    assert (ROOT / 'config' / 'security' / 'policy.xml').read_text() == policy_xml()


def test_the_policy_is_valid_for_the_sros2_schema():
    schema = _schema()
    doc = etree.fromstring(policy_xml().encode())
    assert schema.validate(doc), schema.error_log
    broken = etree.fromstring(policy_xml().replace('version="0.2.0"', 'version="0.1.0"')
                              .encode())
    assert not schema.validate(broken)                 # (the schema does check)


def test_only_the_suite_publishes_the_commands_each_only_its_own():
    allowed = _allowed(policy_xml())
    owner = {'/ee_trajectory': {'trajectory_planner'}, '/task_trajectory': {'redundancy_manager'},
             '/actuator_trajectory': {'kinematics'},
             '/joint_trajectory_controller/joint_trajectory': {'hardware_interface'},
             '/forward_position_controller/commands': {'hardware_interface'},
             '/joint_states': {'mock_driver'}}
    assert set(owner) == set(COMMAND_TOPICS)
    for topic, nodes in owner.items():
        publishers = {path for path, rules in allowed.items()
                      if topic in rules.get(('topics', 'publish'), set())}
        assert publishers == {enclave_of(n) for n in nodes}, (topic, publishers)


def test_only_the_operator_and_the_suite_call_services_and_set_parameters():
    allowed = _allowed(policy_xml())
    op = allowed[enclave_of('operator')]
    for node in SUITE:
        for service in NODES[node].serves:
            assert service.replace('~', f'/{node}') in op[('services', 'request')]
        assert f'/{node}/set_parameters' in op[('services', 'request')]
    assert not op.get(('topics', 'publish'), set()) & set(COMMAND_TOPICS)
    for path, rules in allowed.items():
        calls = rules.get(('services', 'request'), set())
        if path == enclave_of('operator'):
            continue
        assert not {c for c in calls if c.endswith('/set_parameters')}, path
        commands = {c for c in calls if c.split('/')[-1] in (
            'start', 'hold', 'continue', 'pass_next_vertex', 'reset', 'change_state')}
        if path == enclave_of('redundancy_manager'):     # the vertex handshake, the hold
            assert commands == {'/trajectory_planner/continue', '/trajectory_planner/hold',
                                '/trajectory_planner/pass_next_vertex'}
        elif path == enclave_of('launch'):               # configures the hardware interface
            assert commands == {'/hardware_interface/change_state'}
        else:                                            # the recorder only reads parameters
            assert not commands, path


@pytest.mark.parametrize('node', list(NODES))
def test_every_node_has_its_enclave(node):
    assert enclave_of(node) in _allowed(policy_xml())


def test_a_policy_for_a_namespace_has_the_suite_there():
    # rrr-security-policy --namespace /bed_a: the suite's names under /bed_a, what every
    # node has in the root (/rosout, /parameter_events) still there
    from lxml import etree
    text = policy_xml('/bed_a')
    assert _schema().validate(etree.fromstring(text.encode()))
    kin = _allowed(text)[enclave_of('kinematics')]
    assert {'/bed_a/task_trajectory', '/bed_a/joint_states'} <= kin[('topics', 'subscribe')]
    assert '/task_trajectory' not in kin[('topics', 'subscribe')]
    assert {'/bed_a/actuator_trajectory', '/rosout', '/parameter_events'} <= \
        kin[('topics', 'publish')]
    with pytest.raises(ValueError, match="namespace must start with /, got 'bed_a'"):
        policy_xml('bed_a')
