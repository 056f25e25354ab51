"""
Functions for test/test_design_executors.py, importable by the worker processes.

The worker processes (forkserver or spawn, local or Dask) unpickle these functions by name:
pytest puts ``test/`` on ``sys.path`` (``test/conftest.py``, rootdir-relative), and the
workers start with this process's ``sys.path``.
"""

import math
import os


def value(x):
    """Return a deterministic float of ``x`` (the same bits in every process)."""
    return math.sin(x) * x + math.sqrt(abs(x) + 1.0)


def fail_on(bad, x):
    """Return :func:`value` of ``x``, or raise ValueError if ``x == bad``."""
    if x == bad:
        raise ValueError(f'infeasible design {x}')
    return value(x)


def exit_on(bad, x):
    """Return :func:`value` of ``x``; the worker process dies (``os._exit(1)``) if ``x == bad``."""
    if x == bad:
        os._exit(1)
    return value(x)


def exit_once(marker, bad, x):
    """
    Return :func:`value` of ``x``; the first evaluation of ``bad`` kills its worker process.

    That first evaluation creates the file ``marker`` and exits (``os._exit(1)``); once the file
    exists, ``bad`` is evaluated like the others.
    """
    if x == bad:
        try:
            with open(marker, 'x'):
                pass
        except FileExistsError:
            pass
        else:
            os._exit(1)
    return value(x)


def pid(x):
    """Return the id of the process that evaluates ``x``."""
    return os.getpid()
