"""
Check the ``--params-file`` arguments of a node process before rclpy reads them.

rcl parses a params file inside ``rclpy.init`` and reports a bad one as a multi-line
``RCLError``; it silently ignores a section whose node name matches no node, so a typo in
a name (``kinematic:``) leaves that node on its defaults without a word. A node of this
package refuses to start instead, with one line naming the file and the fault:

* a file that does not exist or cannot be read;
* a file that is not YAML, or whose top level is not a mapping of node names to sections
  with ``ros__parameters``;
* a section for a node that is not one of this package's (the last component of the name,
  after any namespace), unless it is a wildcard (``/**``, ``ns/*``) or the name given to
  this process with ``-r __node:=<name>``.

Nothing here imports ROS: the argument list is plain strings.
"""

from __future__ import annotations

from typing import Iterable, List, Sequence

import yaml

#: the nodes of this package (the default node names, and their modules' names)
NODE_NAMES = ('trajectory_planner', 'redundancy_manager', 'kinematics', 'mock_driver',
              'hardware_interface', 'bag_recorder', 'visualizer')


def ros_arguments(argv: Sequence[str]) -> List[str]:
    """Return the tokens of every ``--ros-args`` section of ``argv`` (up to ``--``)."""
    out, inside = [], False
    for tok in argv:
        if tok == '--ros-args':
            inside = True
        elif tok == '--':
            inside = False
        elif inside:
            out.append(tok)
    return out


def params_files(argv: Sequence[str]) -> List[str]:
    """Return the paths given with ``--params-file`` in the ROS arguments of ``argv``."""
    ros = ros_arguments(argv)
    return [ros[i + 1] for i, tok in enumerate(ros[:-1]) if tok == '--params-file']


def node_renames(argv: Sequence[str]) -> List[str]:
    """Return the node names given with ``-r/--remap __node:=<name>`` (any node prefix)."""
    ros = ros_arguments(argv)
    names = []
    for i, tok in enumerate(ros[:-1]):
        if tok in ('-r', '--remap'):
            lhs, _, rhs = ros[i + 1].partition(':=')
            if lhs.split(':')[-1] == '__node' and rhs:     # (node:__node:= for one node)
                names.append(rhs)
    return names


def check_params_file(path: str, known: Iterable[str] = NODE_NAMES) -> None:
    """Raise ValueError (one line, naming ``path``) unless the file is a valid params file."""
    try:
        with open(path, encoding='utf-8') as fh:
            text = fh.read()
    except OSError as exc:
        raise ValueError(f'--params-file {path}: {exc.strerror or exc}') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        problem = getattr(exc, 'problem', None) or type(exc).__name__
        raise ValueError(f'--params-file {path}: not valid YAML: {problem}{where}') from None
    if not isinstance(data, dict) or not data:
        raise ValueError(f'--params-file {path}: the top level must map node names to '
                         f'their sections, got {type(data).__name__}')
    known = set(known)
    for name, section in data.items():
        if not isinstance(section, dict) or 'ros__parameters' not in section:
            raise ValueError(f'--params-file {path}: the section {name!r} has no '
                             f'ros__parameters')
        node = str(name).strip('/').split('/')[-1]
        if '*' in node:
            continue                          # a wildcard: for any node it matches
        if node not in known:                 # after any namespace (``/**/kinematics``)
            raise ValueError(f'--params-file {path}: unknown node name {name!r} (the nodes '
                             f'are {", ".join(sorted(known))})')


def check_params_files(argv: Sequence[str]) -> None:
    """Check every ``--params-file`` of ``argv`` (see the module docstring)."""
    known = set(NODE_NAMES) | set(node_renames(argv))
    for path in params_files(argv):
        check_params_file(path, known)
