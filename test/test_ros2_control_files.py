"""
The test bed's ros2_control bring-up files, checked against ros2_control's own Jazzy sources.

Neither file can run here (ros2_control is not installable from pip), so each is checked
against what ros2_control reads it with, copied in test/data/ros2_control_jazzy (README):

* ``config/ros2_control/controllers.yaml``: every key of controller_manager,
  joint_state_broadcaster and joint_trajectory_controller is a parameter of its
  generate_parameter_library definition (``__map_joints`` expanded with ``joints``), of its
  type, within its validation rules; every controller's ``type`` is a class of its plugin
  description;
* ``config/ros2_control/rrr_testbed.ros2_control.xml``: only the tags and attributes of the
  component parser, a plugin of mock_components, GenericSystem's hardware parameters, the
  JTC's joints with its command and state interfaces;
* both agree with ``config/testbed.yaml`` and with where the mock starts.
"""

from pathlib import Path
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / 'test' / 'data' / 'ros2_control_jazzy'
CONFIG = ROOT / 'config'
DEFINITIONS = {'controller_manager': 'controller_manager_parameters.yaml',
               'joint_state_broadcaster': 'joint_state_broadcaster_parameters.yaml',
               'joint_trajectory_controller': 'joint_trajectory_controller_parameters.yaml'}
PLUGINS = ('joint_trajectory_plugin.xml', 'joint_state_plugin.xml')
#: validators written in C++ for one controller, not checked here (by name, so that a new
#: rule in the definitions fails the test until it is looked at)
CUSTOM = {'joint_trajectory_controller::command_interface_type_combinations',
          'joint_trajectory_controller::state_interface_type_combinations'}


def _definitions(name):
    """Return {dotted name: definition} of a generate_parameter_library file."""
    data = yaml.safe_load((DATA / DEFINITIONS[name]).read_text())[name]
    out = {}

    def walk(node, prefix):
        for key, val in node.items():
            path = f'{prefix}{key}'
            if isinstance(val, dict) and 'type' in val:
                out[path] = val
            elif isinstance(val, dict):
                walk(val, path + '.')
    walk(data, '')
    return out


def _flat(section, prefix=''):
    """Return {dotted name: value} of a ros__parameters section."""
    out = {}
    for key, val in section.items():
        if isinstance(val, dict):
            out.update(_flat(val, f'{prefix}{key}.'))
        else:
            out[f'{prefix}{key}'] = val
    return out


TYPES = {'bool': lambda v: isinstance(v, bool),
         'int': lambda v: isinstance(v, int) and not isinstance(v, bool),
         'double': lambda v: isinstance(v, float),          # rclpy refuses an int there
         'string': lambda v: isinstance(v, str),
         'string_array': lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
         'double_array': lambda v: isinstance(v, list) and all(isinstance(x, float)
                                                               for x in v)}


def _violations(value, rules):
    """Return the rules ``value`` breaks (the generate_parameter_library built-ins)."""
    bad = []
    for rule, arg in (rules or {}).items():
        name = rule.replace('<>', '')
        arg = arg[0] if isinstance(arg, list) and len(arg) == 1 else arg
        if rule in CUSTOM:
            continue
        ok = {'one_of': lambda: value in arg,
              'subset_of': lambda: set(value) <= set(arg),
              'size_gt': lambda: len(value) > arg,
              'unique': lambda: len(set(value)) == len(value),
              'not_empty': lambda: len(value) > 0,
              'gt_eq': lambda: value >= arg,
              'gt': lambda: value > arg}.get(name)
        if ok is None:
            bad.append(f'unknown rule {rule!r}')
        elif not ok():
            bad.append(f'{rule} {arg!r}')
    return bad


@pytest.fixture(scope='module')
def controllers():
    """Return the sections of controllers.yaml by node name (its keys are ``/**/<node>``)."""
    data = yaml.safe_load((CONFIG / 'ros2_control' / 'controllers.yaml').read_text())
    assert all(k.startswith('/**/') for k in data), list(data)   # (in any namespace)
    return {k[len('/**/'):]: v for k, v in data.items()}


@pytest.mark.parametrize('name', list(DEFINITIONS))
def test_every_key_is_a_parameter_of_its_type_within_its_rules(controllers, name):
    defs = _definitions(name)
    params = controllers[name]['ros__parameters']
    joints = set(params.get('joints', ()))
    flat = _flat(params)
    if name == 'controller_manager':                 # <controller>.type: plugins, below
        flat = {k: v for k, v in flat.items() if not k.endswith('.type')}
    assert flat, name
    for key, value in flat.items():
        parts = key.split('.')
        generic = '.'.join('__map_joints' if p in joints else p for p in parts)
        assert generic in defs, f'{name}: {key} is not a parameter (known: {sorted(defs)})'
        d = defs[generic]
        assert TYPES[d['type']](value), f'{name}: {key} = {value!r} is not a {d["type"]}'
        assert not _violations(value, d.get('validation')), (key, value, d['validation'])


def test_every_controller_is_a_class_of_its_plugin_description(controllers):
    classes = {c.get('name') for f in PLUGINS
               for c in ET.parse(DATA / f).getroot().iter('class')}
    cm = controllers['controller_manager']['ros__parameters']
    kinds = {k: v['type'] for k, v in cm.items() if isinstance(v, dict) and 'type' in v}
    assert kinds == {'joint_state_broadcaster': 'joint_state_broadcaster/JointStateBroadcaster',
                     'joint_trajectory_controller':
                         'joint_trajectory_controller/JointTrajectoryController'}
    for controller, kind in kinds.items():
        assert kind in classes, kind
        assert controller in controllers, f'{controller} has no section of its own'


def test_the_rules_of_the_definitions_are_all_known():
    # the checks above skip only the two C++ validators named in CUSTOM
    for name in DEFINITIONS:
        for key, d in _definitions(name).items():
            for rule in (d.get('validation') or {}):
                assert rule in CUSTOM or rule.replace('<>', '') in (
                    'one_of', 'subset_of', 'size_gt', 'unique', 'not_empty', 'gt_eq', 'gt'), \
                    (name, key, rule)


@pytest.fixture(scope='module')
def description():
    return ET.parse(CONFIG / 'ros2_control' / 'rrr_testbed.ros2_control.xml').getroot()


def test_the_description_uses_only_what_the_component_parser_reads(description):
    parser = (DATA / 'component_parser.cpp').read_text()
    known = set(re.findall(r'constexpr const auto k\w+ = "(\w+)";', parser))
    assert {'ros2_control', 'hardware', 'plugin', 'joint', 'state_interface'} <= known
    for el in description.iter():
        assert el.tag in known, el.tag
        assert set(el.attrib) <= known, (el.tag, el.attrib)
    (system,) = description.findall('ros2_control')
    assert system.get('type') == 'system'
    plugins = {c.get('name') for c in ET.parse(
        DATA / 'mock_components_plugin_description.xml').getroot().iter('class')}
    assert system.find('hardware/plugin').text in plugins
    generic = set(re.findall(r'hardware_parameters\.find\("(\w+)"\)',
                             (DATA / 'generic_system.cpp').read_text()))
    assert 'calculate_dynamics' in generic
    for p in system.findall('hardware/param'):
        assert p.get('name') in generic, p.get('name')


def test_the_description_the_controllers_and_the_suite_agree(controllers, description):
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    jtc = controllers['joint_trajectory_controller']['ros__parameters']
    jsb = controllers['joint_state_broadcaster']['ros__parameters']
    bed = yaml.safe_load((CONFIG / 'testbed.yaml').read_text())
    hw = bed['/**/hardware_interface']['ros__parameters']
    names = bed['/**']['ros__parameters']['joint_names']
    joints = description.findall('ros2_control/joint')
    assert [j.get('name') for j in joints] == jtc['joints'] == jsb['joints'] == names
    assert hw['controller'] == 'joint_trajectory_controller' and hw['controller'] in \
        controllers['controller_manager']['ros__parameters']
    assert sorted(hw['joints']) == sorted(jtc['joints'])
    # the JTC settings the suite needs (docs/nodes.md)
    assert jtc['interpolate_from_desired_state'] and \
        jtc['allow_nonzero_velocity_at_trajectory_end']
    for j, lo, hi in zip(joints, hw['lower'], hw['upper']):
        assert [c.get('name') for c in j.findall('command_interface')] == \
            jtc['command_interfaces']
        assert [s.get('name') for s in j.findall('state_interface')] == jtc['state_interfaces']
        limits = {p.get('name'): float(p.text) for p in j.findall('command_interface/param')}
        assert (limits['min'], limits['max']) == (lo, hi), j.get('name')
    # the initial positions: where the mock starts (t_I's first pose, delta 0)
    mock = yaml.safe_load((CONFIG / 'mock.yaml').read_text())['/**/mock_driver']['ros__parameters']
    mech = Mechanism.from_yaml(config_file('mechanism.yaml'))
    theta, _ = mech.inverse_kinematics(np.array(mock['initial_pose']), mock['initial_delta'])
    initial = [float(j.find("state_interface[@name='position']/param[@name='initial_value']")
                     .text) for j in joints]
    np.testing.assert_allclose(initial, [*theta, mock['initial_delta']], atol=1e-7)
