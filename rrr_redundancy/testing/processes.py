"""
Start node processes and clean up after them (the main job and the tests use it).

Every node runs as ``sys.executable -m rrr_redundancy.nodes.<module>`` with ROS arguments;
:class:`ProcessGroup` stops them with SIGINT, then SIGTERM, then SIGKILL (bounded waits) and
removes the Fast DDS shared-memory segments in /dev/shm that appeared while they ran and that
no live process still maps.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import time
from typing import Dict, List, Optional
import weakref

from ..nodes.dds_profile import use_suite_profile
from ..nodes.params_file import NODE_NAMES

SHM = Path('/dev/shm')

#: every node of the package, by name: its module (each runs with ``python -m``)
NODE_MODULES = {name: f'rrr_redundancy.nodes.{name}' for name in NODE_NAMES}


def fastdds_segments():
    """Return the names of the Fast DDS segments in /dev/shm now."""
    try:
        return {p.name for p in SHM.iterdir() if 'fastrtps' in p.name or 'fastdds' in p.name}
    except OSError:
        return set()


def node_shm_files():
    """
    Return the /dev/shm files a node process may leave when it is killed.

    Fast DDS's segments, and the named semaphores (``sem.mp-*``) of the manager's planning
    pool: multiprocessing's resource tracker unlinks those, but a node killed with its
    process group takes its tracker with it.
    """
    try:
        sems = {p.name for p in SHM.iterdir() if p.name.startswith('sem.mp-')}
    except OSError:
        sems = set()
    return fastdds_segments() | sems


def _mapped_segments():
    """
    Return (names, inodes) of the /dev/shm files mapped or open by any live process.

    The inodes count too: glibc's sem_open maps a temporary file and then links it to the
    semaphore's name, so a live named semaphore (the planning pool's ``sem.mp-*``) shows in
    /proc/<pid>/maps only under its temporary name, as deleted, with the inode of its name.
    """
    used, inodes = set(), set()
    for proc in Path('/proc').iterdir():
        if not proc.name.isdigit():
            continue
        try:
            with open(proc / 'maps', encoding='utf-8', errors='replace') as fh:
                for line in fh:
                    if '/dev/shm/' in line:
                        used.add(line.rsplit('/dev/shm/', 1)[1].split()[0].strip())
                        fields = line.split()
                        if len(fields) > 4 and fields[4].isdigit():
                            inodes.add(int(fields[4]))
            for fd in (proc / 'fd').iterdir():
                try:
                    target = os.readlink(fd)
                except OSError:
                    continue
                if target.startswith('/dev/shm/'):
                    used.add(target[len('/dev/shm/'):].split()[0])
        except OSError:
            continue
    return used, inodes


def _stat(pid) -> List[str]:
    """Return the fields of /proc/<pid>/stat after the command name: state, ppid, ..."""
    return Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()


def _ancestors() -> set:
    """Return the pids of this process and of its ancestors."""
    pids, pid = set(), os.getpid()
    while pid > 1 and pid not in pids:
        pids.add(pid)
        try:
            pid = int(_stat(pid)[1])
        except (OSError, ValueError, IndexError):
            break
    return pids


def node_processes(domain_id: str) -> List[tuple]:
    """
    Return [(pid, command line)] of the live processes of this package on ``domain_id``.

    Any process but this one and its ancestors whose command line runs a module of this
    package (a node), a benchmark or ``rrr-mock-run``, and whose environment has
    ``ROS_DOMAIN_ID=domain_id``: they would talk to the next test's nodes. Zombies are left
    out (they cannot talk).
    """
    found = []
    want = f'ROS_DOMAIN_ID={domain_id}'.encode()
    mine = _ancestors()
    for proc in Path('/proc').iterdir():
        if not proc.name.isdigit() or int(proc.name) in mine:
            continue
        try:
            cmd = (proc / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
            if not any(k in cmd for k in ('rrr_redundancy.', 'rrr-mock-run', 'bench_')):
                continue
            if _stat(proc.name)[0] == 'Z':
                continue
            if want not in (proc / 'environ').read_bytes().split(b'\0'):
                continue
        except OSError:
            continue
        found.append((int(proc.name), cmd.strip()))
    return found


def local_ros_environment(log_prefix: str, domain_id: Optional[int] = None):
    """
    Set the environment of a local ROS session unless already set (os.environ).

    LOCALHOST discovery, ``domain_id`` (or a random domain 1..101 when ROS_DOMAIN_ID is
    unset), a fresh ROS_LOG_DIR named after ``log_prefix``, and the suite's Fast DDS
    profile (:func:`rrr_redundancy.nodes.dds_profile.use_suite_profile`).
    """
    use_suite_profile()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if domain_id is not None:
        os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 101)))
    if 'ROS_LOG_DIR' not in os.environ:
        os.environ['ROS_LOG_DIR'] = tempfile.mkdtemp(prefix=log_prefix)


def cpu_seconds(pid: int) -> float:
    """Return user + system CPU seconds of a process (Linux /proc)."""
    fields = _stat(pid)
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def rss_mb(pid: int) -> float:
    """Return the resident set size of a process in MB (Linux /proc; NaN if not found)."""
    with open(f'/proc/{pid}/status', encoding='utf-8') as fh:
        for line in fh:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return math.nan


def ros_args(params: Optional[Dict[str, object]] = None, params_file: Optional[str] = None):
    """Return ``--ros-args`` arguments for parameter overrides and a params file."""
    out = ['--ros-args']
    if params_file:
        out += ['--params-file', str(params_file)]
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            v = 'true' if v else 'false'
        elif isinstance(v, (list, tuple)):
            v = '[' + ','.join(repr(float(x)) if isinstance(x, (int, float)) else
                               repr(str(x)) for x in v) + ']'
        elif isinstance(v, str):
            v = v if v else "''"
        out += ['-p', f'{k}:={v}']
    return out


def remove_unused_segments(before):
    """
    Remove the node files not in ``before`` that no live process uses; return them.

    A Fast DDS segment ``X`` and its lock file ``X_el`` go together: while ``X`` is still
    mapped (a participant being torn down, or one that has not yet dropped a killed
    node's), ``X_el`` stays too. Fast DDS finds a dead owner's segment by that lock file;
    without it, nobody would ever remove the segment.
    """
    new = node_shm_files() - set(before)
    if not new:
        return []
    used, inodes = _mapped_segments()
    used |= {n + '_el' for n in used}
    removed = []
    for name in sorted(new - used):
        try:
            if (SHM / name).stat().st_ino in inodes:
                continue                         # a live semaphore (see _mapped_segments)
            (SHM / name).unlink()
            removed.append(name)
        except OSError:
            pass
    return removed


#: the mock driver, standing in for controller_manager, takes kinematics' trajectories on
#: its JTC topic when no hardware_interface sits between them
MOCK_DIRECT = ('-r', 'joint_trajectory_controller/joint_trajectory:=actuator_trajectory')


def _kill_group(pgid: int):
    """SIGKILL what is left of a node's process group (it runs in its own session)."""
    try:
        os.killpg(pgid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


#: the groups of this process not stopped yet (a failed test reports their logs)
LIVE_GROUPS: 'weakref.WeakSet[ProcessGroup]' = weakref.WeakSet()


class ProcessGroup:
    """Node processes started together, stopped and cleaned up together."""

    def __init__(self, log_dir: Optional[str] = None, env: Optional[Dict[str, str]] = None,
                 namespace: Optional[str] = None):
        if namespace is not None and not namespace.startswith('/'):
            raise ValueError(f'namespace must start with /, got {namespace!r}')
        self.namespace = namespace               # every node's, when given (``/bed_a``)
        self.procs: List[subprocess.Popen] = []
        self.names: List[str] = []
        self.log_dir = Path(log_dir) if log_dir else None
        self.env = dict(os.environ if env is None else env)
        self.env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        self.env.setdefault('PYTHONUNBUFFERED', '1')
        self.shm_before = node_shm_files()
        self.logs = {}
        self.killed: List[subprocess.Popen] = []
        LIVE_GROUPS.add(self)

    def start(self, node: str, params=None, params_file=None, extra=None, name=None):
        """
        Start one node (a key of NODE_MODULES) as its own process.

        ``extra``: more ``--ros-args`` arguments; by default :data:`MOCK_DIRECT` for the
        mock driver, nothing for the others. ``name``: of the process here (its log file),
        when two run the same node (default ``node``).
        """
        name = name or node
        if extra is None:
            extra = MOCK_DIRECT if node == 'mock_driver' else ()
        ns = ('-r', f'__ns:={self.namespace}') if self.namespace else ()
        cmd = [sys.executable, '-m', NODE_MODULES[node], *ros_args(params, params_file),
               *extra, *ns]
        out = subprocess.DEVNULL
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            path = self.log_dir / f'{name}.log'
            out = open(path, 'a', encoding='utf-8')      # a restarted node appends
            self.logs[name] = path
        proc = subprocess.Popen(cmd, env=self.env, stdin=subprocess.DEVNULL, stdout=out,
                                stderr=subprocess.STDOUT, start_new_session=True)
        if out is not subprocess.DEVNULL:
            out.close()
        self.procs.append(proc)
        self.names.append(name)
        return proc

    def kill(self, node: str, sig: int = signal.SIGKILL, timeout: float = 5.0) -> int:
        """Kill the live process of ``node`` (default SIGKILL) and wait; return its exit code."""
        for i, (n, p) in enumerate(zip(self.names, self.procs)):
            if n == node and p.poll() is None:
                os.kill(p.pid, sig)
                code = p.wait(timeout)
                if sig == signal.SIGKILL:
                    _kill_group(p.pid)             # its children (a planning worker) too
                del self.names[i], self.procs[i]      # no longer expected alive
                self.killed.append(p)
                return code
        raise KeyError(f'no live process of {node!r}')

    def check_alive(self):
        """Raise RuntimeError naming any process that exited."""
        dead = [(n, p.returncode) for n, p in zip(self.names, self.procs)
                if p.poll() is not None]
        if dead:
            raise RuntimeError(f'node process(es) exited: {dead}\n{self.tail()}')

    def tail(self, lines=30) -> str:
        """Return the last lines of every log."""
        out = []
        for name, path in self.logs.items():
            try:
                text = path.read_text(encoding='utf-8', errors='replace').splitlines()
            except OSError:
                continue
            out.append(f'--- {name} ---')
            out += text[-lines:]
        return '\n'.join(out)

    def stop(self, timeout=5.0):
        """Stop every process (SIGINT, SIGTERM, SIGKILL) and remove their shm segments."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 2.0),
                          (signal.SIGKILL, 2.0)):
            alive = [p for p in self.procs if p.poll() is None]
            if not alive:
                break
            for p in alive:
                try:
                    os.kill(p.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            for p in alive:
                try:
                    p.wait(max(deadline - time.monotonic(), 0.01))
                except subprocess.TimeoutExpired:
                    pass
        for p in self.procs + self.killed:       # whatever they started (own sessions)
            _kill_group(p.pid)
        self.cleanup_shm()
        LIVE_GROUPS.discard(self)

    def cleanup_shm(self):
        """Remove the node files created since start that no live process uses."""
        return remove_unused_segments(self.shm_before)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False
