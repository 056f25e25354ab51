"""Build the package with colcon, as the test bed does, and check what it installs."""

import os
from pathlib import Path
import shutil
import subprocess
import sys

PACKAGE = 'rrr_redundancy'
PACKAGE_ROOT = Path(__file__).resolve().parent.parent
TIMEOUT_S = 300

# Console scripts (setup.py entry_points) that `ros2 run rrr_redundancy <name>` must find.
EXECUTABLES = ('rrr-accuracy-report', 'rrr-mock-run', 'rrr-analyze', 'rrr-security-policy',
               'rrr_bringup',
               'trajectory_planner', 'redundancy_manager', 'kinematics', 'mock_driver',
               'hardware_interface', 'bag_recorder', 'visualizer')
CONFIG_FILES = ('mechanism.yaml', 'trajectories.yaml', 'mock.yaml', 'testbed.yaml',
                'ros2_control/controllers.yaml', 'ros2_control/rrr_testbed.ros2_control.xml',
                'security/policy.xml')
LAUNCH_FILES = ('mock.launch.py', 'testbed.launch.py')

# Build artifacts that must not appear in the source tree.
ARTIFACT_NAMES = ('build', 'install', 'log', 'dist')


def _find_colcon():
    # The venv's own colcon first: sys.executable's bin dir, not resolved, since
    # .venv/bin/python is a symlink to the base interpreter.
    candidate = Path(sys.executable).parent / 'colcon'
    if candidate.is_file() and os.access(candidate, os.X_OK):
        return str(candidate)
    return shutil.which('colcon')


def _artifacts(root):
    found = {p.name for p in root.iterdir() if p.name in ARTIFACT_NAMES}
    for pattern in ('*.egg-info', '*/*.egg-info'):
        found |= {str(p.relative_to(root)) for p in root.glob(pattern)
                  if not p.parts[len(root.parts)].startswith('.')}
    return found


def test_colcon_build_installs_package(tmp_path):
    colcon = _find_colcon()
    assert colcon, (
        'colcon not found next to %s nor on PATH: run scripts/setup-venv.sh '
        '(it installs colcon-core, colcon-ros and colcon-python-setup-py)' % sys.executable)

    artifacts_before = _artifacts(PACKAGE_ROOT)
    env = dict(os.environ)
    env['COLCON_HOME'] = str(tmp_path / 'colcon_home')  # no user defaults/mixins
    cmd = [
        colcon, '--log-base', str(tmp_path / 'log'),
        'build',
        '--base-paths', str(PACKAGE_ROOT),
        '--build-base', str(tmp_path / 'build'),
        '--install-base', str(tmp_path / 'install'),
        '--event-handlers', 'console_direct+',
    ]
    proc = subprocess.run(
        cmd, cwd=tmp_path, env=env, stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        timeout=TIMEOUT_S)
    assert proc.returncode == 0, (
        'colcon build failed (exit %d):\n%s' % (proc.returncode, proc.stdout[-20000:]))
    assert 'Finished <<< %s' % PACKAGE in proc.stdout, proc.stdout[-5000:]

    prefix = tmp_path / 'install' / PACKAGE
    for name in EXECUTABLES:
        script = prefix / 'lib' / PACKAGE / name
        assert script.is_file(), 'console script missing: %s' % script
        assert os.access(script, os.X_OK), 'console script not executable: %s' % script
    share = prefix / 'share' / PACKAGE
    assert (share / 'package.xml').is_file()
    for name in CONFIG_FILES:
        assert (share / 'config' / name).is_file(), 'config file missing: %s' % name
    for name in LAUNCH_FILES:
        assert (share / 'launch' / name).is_file(), 'launch file missing: %s' % name
    marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
    assert marker.is_file(), 'ament index marker missing: %s' % marker

    new_artifacts = _artifacts(PACKAGE_ROOT) - artifacts_before
    assert not new_artifacts, 'colcon build wrote into the source tree: %s' % sorted(
        new_artifacts)
