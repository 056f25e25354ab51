"""
The layers of the package and which may import which, read from the source (no import runs).

core <- strategies <- study; core <- strategies <- design; core <- runtime <- nodes (the
runtime and the nodes also run the strategies); recording (bags written) <- nodes;
recording <- security (the interface table and the SROS2 policy made from it) <- nodes; core,
strategies, runtime, recording <- analysis (bags read and measured, offline); the testing
harness may use everything, and only the tests and the benchmarks use it. ROS is imported
by the nodes and the harness only; the runtime uses ROS message types, never rclpy. See
"Layout" in README.md and the package docstring.
"""

import ast
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / 'rrr_redundancy'

#: the layer of each top-level module or sub-package of rrr_redundancy
LAYER_OF = {
    '__init__': 'core', 'config': 'core', 'mechanism': 'core', 'optimize': 'core',
    'actuator': 'core', 'trajectories': 'core',
    'strategies': 'strategies',
    'study': 'study',
    'design': 'design',
    'runtime': 'runtime',
    'recording': 'recording',
    'security': 'security',
    'analysis': 'analysis',
    'nodes': 'nodes', 'launch_support': 'nodes',
    'testing': 'testing',
}
#: the layers each layer may import (besides itself)
ALLOWED = {
    'core': set(),
    'strategies': {'core'},
    'study': {'core', 'strategies'},
    'design': {'core', 'strategies'},
    'runtime': {'core', 'strategies'},
    'recording': set(),
    'security': {'recording'},
    'analysis': {'core', 'strategies', 'runtime', 'recording'},
    'nodes': {'core', 'strategies', 'runtime', 'recording', 'security'},
    'testing': {'core', 'strategies', 'runtime', 'recording', 'security', 'nodes'},
}
#: third-party packages each layer may import (the standard library is always allowed);
#: ament_index_python (pure Python, no ROS client) finds the installed config files
NUMERIC = {'numpy', 'scipy', 'yaml', 'ament_index_python'}
ROS_MESSAGES = {'builtin_interfaces', 'diagnostic_msgs', 'geometry_msgs', 'nav_msgs',
                'sensor_msgs', 'std_msgs', 'std_srvs', 'trajectory_msgs', 'visualization_msgs',
                'rcl_interfaces', 'lifecycle_msgs'}
ROS_CLIENT = {'rclpy', 'launch', 'launch_ros'}
THIRD_PARTY = {
    'core': NUMERIC,
    'strategies': NUMERIC,
    'study': NUMERIC | {'matplotlib'},
    'design': NUMERIC | {'matplotlib', 'dask', 'distributed'},
    'runtime': NUMERIC | ROS_MESSAGES,
    'recording': {'rosbags'},
    'security': set(),
    'analysis': NUMERIC | {'matplotlib', 'mcap', 'mcap_ros2', 'rosbags'},
    'nodes': NUMERIC | ROS_MESSAGES | ROS_CLIENT,
    'testing': NUMERIC | ROS_MESSAGES | ROS_CLIENT,
}


def module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def imports_of(path: pathlib.Path):
    """Return (absolute name, line) of everything a module imports, function-local ones too."""
    return parse_imports(path.read_text(encoding='utf-8'), module_name(path),
                         path.name == '__init__.py')


def parse_imports(source: str, module: str, is_package: bool):
    package = module if is_package else module.rpartition('.')[0]
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = node.module
            if node.level:
                base = package.split('.')
                base = base[:len(base) - (node.level - 1)]
                mod = '.'.join(base + ([node.module] if node.module else []))
            if node.module is None:           # from . import a, b: the modules a and b
                out += [(f'{mod}.{a.name}', node.lineno) for a in node.names]
            else:
                out.append((mod, node.lineno))
    return out


def layer(name: str):
    parts = name.split('.')
    if parts[0] != 'rrr_redundancy':
        return None
    return LAYER_OF['__init__' if len(parts) == 1 else parts[1]]


MODULES = sorted(PACKAGE.rglob('*.py'))


def test_every_module_has_a_layer():
    tops = {p.relative_to(PACKAGE).parts[0].removesuffix('.py') for p in MODULES}
    assert tops <= set(LAYER_OF), f'modules without a layer: {sorted(tops - set(LAYER_OF))}'


def violations(own: str, imports):
    """Return the imports a module of layer ``own`` may not have, as text."""
    bad = []
    for name, line in imports:
        top = name.split('.')[0]
        other = layer(name)
        if other is not None:
            if other != own and other not in ALLOWED[own]:
                bad.append(f'line {line}: {name} ({other} layer)')
        elif top not in sys.stdlib_module_names and top != '__future__' \
                and top not in THIRD_PARTY[own]:
            bad.append(f'line {line}: {name} (third party, not for the {own} layer)')
    return bad


@pytest.mark.parametrize('path', MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_follow_the_layers(path):
    own = layer(module_name(path))
    bad = violations(own, imports_of(path))
    assert not bad, f'{path.relative_to(ROOT)} ({own} layer) imports ' + '; '.join(bad)


def test_the_harness_is_used_only_by_tests_and_benchmarks():
    users = [p for p in MODULES if layer(module_name(p)) != 'testing'
             and any(layer(n) == 'testing' for n, _ in imports_of(p))]
    assert not users


def test_no_import_cycle_between_modules():
    """The imports inside the package form no cycle (function-local ones count too)."""
    names = {module_name(p): p for p in MODULES}

    def resolve(name):
        while name and name not in names:
            name = name.rpartition('.')[0]
        return name or None
    graph = {}
    for mod, path in names.items():
        deps = {resolve(n) for n, _ in imports_of(path) if n.startswith('rrr_redundancy')}
        graph[mod] = {d for d in deps if d and d != mod}
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 'open'
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 'open':
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 'done'
    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, 'import cycles: ' + '; '.join(' -> '.join(c) for c in cycles)


def test_the_checker_refuses_what_the_rule_forbids():
    """A core module importing rclpy, the study or the harness is refused; numpy is not."""
    source = ('import math\nimport numpy as np\nimport rclpy\nfrom ..study import table\n'
              'def f():\n    from ..testing.monitor import Monitor\n')
    imports = parse_imports(source, 'rrr_redundancy.mechanism.model', False)
    assert [n for n, _ in imports] == ['math', 'numpy', 'rclpy', 'rrr_redundancy.study',
                                       'rrr_redundancy.testing.monitor']
    bad = violations('core', imports)
    assert len(bad) == 3 and 'rclpy' in bad[0] and 'study layer' in bad[1] \
        and 'testing layer' in bad[2]
    assert violations('nodes', imports)[0].endswith('(study layer)')
